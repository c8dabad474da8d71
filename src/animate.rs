//! `bendprop animate RUN_DIR... [--fps N] [--svg] [--out FILE]`: the arm moving through the
//! shape snapshots of a run (or of a `compare` pair, overlaid) as `arm.gif`, and with `--svg`
//! an animated SVG beside it.

use crate::error::{CliError, CliResult};
use clap::Args;
use scenario::animate::{default_output, Animation, DEFAULT_FPS};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `animate` arguments.
#[derive(Args, Debug, Clone)]
pub struct AnimateArgs {
    /// One run folder (as `simulate` writes it), or the two folders of a `compare` pair
    /// (`DIR/rom DIR/full`), overlaid.
    #[arg(required = true, num_args = 1..=2, value_name = "RUN_DIR")]
    pub dirs: Vec<PathBuf>,
    /// Playback rate [frames/s], in (0, 50]; one frame per shape snapshot.
    #[arg(long, default_value_t = DEFAULT_FPS, value_name = "N", allow_hyphen_values = true)]
    pub fps: f64,
    /// Also write an animated SVG (played by a browser) beside the GIF.
    #[arg(long)]
    pub svg: bool,
    /// The GIF to write (default RUN_DIR/arm.gif; the parent folder of a compare pair).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// The SVG beside `gif`: the same name with the extension `.svg`.
fn svg_beside(gif: &Path) -> PathBuf {
    gif.with_extension("svg")
}

/// A one-line progress bar on stderr when it is a terminal.
fn progress_bar(label: &'static str) -> impl FnMut(usize, usize) {
    let show = std::io::stderr().is_terminal();
    let t0 = Instant::now();
    move |d: usize, total: usize| {
        if show {
            let width = 30;
            let filled = (d * width).checked_div(total).unwrap_or(width);
            eprint!(
                "\r{label} [{}{}] {d}/{total} frames, {:.1} s",
                "#".repeat(filled),
                ".".repeat(width - filled),
                t0.elapsed().as_secs_f64()
            );
            if d == total {
                eprintln!();
            }
        }
    }
}

/// Writes the GIF (and the SVG) of `dirs` to `out`; returns the number of frames.
pub fn animate_into(dirs: &[PathBuf], out: &Path, fps: f64, svg: bool) -> CliResult<usize> {
    let a = Animation::from_dirs(dirs)?;
    a.write_gif(out, fps, &mut progress_bar("animate"))?;
    if svg {
        a.write_svg(&svg_beside(out), fps)?;
    }
    Ok(a.frames())
}

/// `bendprop animate`.
pub fn run(a: &AnimateArgs) -> CliResult<i32> {
    if !(a.fps.is_finite() && a.fps > 0.0 && a.fps <= scenario::animate::MAX_FPS) {
        return Err(CliError::usage(
            "--fps",
            format!(
                "the playback rate must be in (0, {}] frames/s, got {}",
                scenario::animate::MAX_FPS,
                a.fps
            ),
        ));
    }
    let out = match &a.out {
        Some(p) => p.clone(),
        None => default_output(&a.dirs).map_err(|e| CliError::usage("--out", e.to_string()))?,
    };
    if out.is_dir() {
        return Err(CliError::usage(
            "--out",
            format!(
                "`{}` is a folder: give the GIF file to write",
                out.display()
            ),
        ));
    }
    // The default lies in (or beside) the run folders, which are checked when read.
    if let Some(p) = a
        .out
        .as_ref()
        .and_then(|o| o.parent())
        .filter(|p| !p.as_os_str().is_empty())
    {
        if !p.is_dir() {
            return Err(CliError::usage(
                "--out",
                format!("the folder `{}` does not exist", p.display()),
            ));
        }
    }
    let t0 = Instant::now();
    let n = animate_into(&a.dirs, &out, a.fps, a.svg)?;
    let mut msg = format!(
        "bendprop: {} frames at {} frames/s -> {}",
        n,
        a.fps,
        out.display()
    );
    if a.svg {
        msg.push_str(&format!(", {}", svg_beside(&out).display()));
    }
    eprintln!("{msg} ({:.2} s)", t0.elapsed().as_secs_f64());
    Ok(0)
}
