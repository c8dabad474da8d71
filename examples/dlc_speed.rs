//! Timed reconstruction of a DeepLabCut file: 1,000 frames of 10 labelled points (a synthetic
//! arm whose bend travels and sharpens, 0.5 px noise, 4 % of the points below the likelihood
//! threshold) read by `scenario::dlc` and reconstructed by `fit::fit_points` on every core
//! (rayon), as `bendprop fit points --format dlc` does; the file and fit.csv, curvature.csv,
//! shape.csv are written to a scratch folder.
//!
//! `cargo run --release --example dlc_speed [FRAMES]` prints the time of each stage (best of
//! three runs). Target (issue 16): <= 1 s for reading and reconstructing 1,000 frames on 2
//! cores.

use bendprop::fit;
use bendprop::scenario::dlc::{read_dlc, DlcOptions, DlcWriter, PixelScale};
use bendprop::scenario::fit_io;
use std::error::Error;
use std::time::Instant;

/// Metres per pixel of the synthetic camera.
const SCALE: f64 = 2.5e-4;

/// Writes the synthetic file of `n` frames; returns its path.
fn synthetic_file(dir: &std::path::Path, n: usize) -> Result<std::path::PathBuf, Box<dyn Error>> {
    let parts = 10;
    let mut frames = Vec::with_capacity(n);
    for i in 0..n {
        let f = i as f64 / n.max(2) as f64;
        let (mu, eps) = (0.06 + 0.1 * f, 30.0 + 30.0 * f);
        let pts = fit::synthetic::labeled_points(mu, eps, 1.65, 0.1, 0.2, parts, 0.0, i as u64)?;
        let mut rng = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut uniform = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let row: Vec<[f64; 3]> = pts
            .iter()
            .enumerate()
            .map(|(j, &(x, y))| {
                let l = if j > 0 && uniform() < 0.04 { 0.2 } else { 0.98 };
                [
                    320.0 + x / SCALE + (uniform() - 0.5) * 1.7,
                    400.0 - y / SCALE + (uniform() - 0.5) * 1.7,
                    l,
                ]
            })
            .collect();
        frames.push(row);
    }
    let w = DlcWriter {
        scorer: "DLC_synthetic".into(),
        individuals: vec![],
        bodyparts: (0..parts).map(|j| format!("p{j}")).collect(),
    };
    let path = dir.join("arm_dlc.csv");
    std::fs::write(&path, w.csv(&frames))?;
    Ok(path)
}

/// CPU time of the process (all threads, user + system) [s] from /proc/self/stat (Linux; 100
/// ticks per second), so that the cost can be read on a loaded machine too.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() -> Result<(), Box<dyn Error>> {
    let n: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 1000,
    };
    let dir = std::env::temp_dir().join(format!("bendprop-dlc-speed-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = synthetic_file(&dir, n)?;
    let mut opts = DlcOptions::new(PixelScale::MetresPerPixel(SCALE));
    opts.min_points = 6;
    let popts = fit::PointsOptions {
        gain: fit::Gain::Fixed(1.65),
        ..fit::PointsOptions::default()
    };
    println!(
        "{n} frames of 10 points, {} cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let mut best = [f64::INFINITY; 3];
    let mut cpu_best = f64::INFINITY;
    for _ in 0..3 {
        let c0 = cpu_seconds();
        let t0 = Instant::now();
        let data = read_dlc(&path, &opts)?;
        let frames = data.to_fit_frames();
        let t1 = Instant::now();
        let results = fit_io::fit_frames(&frames, &popts);
        let t2 = Instant::now();
        if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
            cpu_best = cpu_best.min(b - a);
        }
        let out = dir.join("out");
        fit_io::write_points_dir(&out, &frames, &results, &path)?;
        let t3 = Instant::now();
        for (b, v) in best.iter_mut().zip([t1 - t0, t2 - t1, t3 - t2]) {
            *b = b.min(v.as_secs_f64());
        }
        let ok = results.iter().filter(|r| r.is_ok()).count();
        println!("  {}; {ok} reconstructed", data.report());
    }
    println!(
        "read {:.3} s, reconstruct {:.3} s (read + reconstruct {:.3} s), write {:.3} s",
        best[0],
        best[1],
        best[0] + best[1],
        best[2]
    );
    if cpu_best.is_finite() {
        println!("read + reconstruct: {cpu_best:.2} s of CPU (all threads; 10 ms resolution)");
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
