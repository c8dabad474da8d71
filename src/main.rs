//! `bendprop`: the command line of the bendprop workspace (see docs/cli.md and
//! /work/shared/design/interface.md for the binding contract).
//!
//! Exit codes: 0 success, 1 a simulation that could not run (or diverged), 2 bad usage or bad
//! input, 130 interrupted by Ctrl-C (what was computed is written).
//!
//! The command line is the thinnest user of the library: it parses arguments, calls the
//! `scenario` crate and prints.

mod animate;
mod control;
mod control_mpc;
mod demo;
mod error;
mod fit_cmd;
mod signals;
mod simulate;
mod sweep;
mod work_precision;

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Control-oriented modelling of bend propagation in an octopus arm: full Cosserat rod,
/// reduced-order model (ROM), curvature projection and control maps. All quantities SI.
#[derive(Parser, Debug)]
#[command(name = "bendprop", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// The paper's bend-propagation case with both models (embedded defaults, no files needed):
    /// writes what `compare` writes and prints a short table.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
        #[command(flatten)]
        fig: FigArgs,
    },
    /// One run of one model on a built-in scenario or a TOML scenario file.
    Simulate {
        /// Which model.
        #[arg(long, value_enum)]
        model: ModelArg,
        #[command(flatten)]
        src: ScenarioArgs,
        /// Override the scenario's horizon t_end [s].
        #[arg(long, value_name = "T", allow_hyphen_values = true)]
        t_end: Option<f64>,
        /// Output folder (default out/<model>-<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        fig: FigArgs,
    },
    /// Both models on one scenario: full/, rom/, comparison.json and figures.
    Compare {
        #[command(flatten)]
        src: ScenarioArgs,
        /// Override the scenario's horizon t_end [s].
        #[arg(long, value_name = "T", allow_hyphen_values = true)]
        t_end: Option<f64>,
        /// Output folder (default out/compare-<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        fig: FigArgs,
    },
    /// Control-parameter map of the ROM (paper Fig. 6): min eps over a grid of v0/L0 and beta0,
    /// with alpha(t) = v0 t, beta(t) = beta0.
    Sweep(sweep::SweepArgs),
    /// Joins shard outputs of `sweep --shard` into one map and its figure.
    SweepMerge {
        /// Shard output folders (each with phase.csv).
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Output folder of the merged map.
        #[arg(long)]
        out: PathBuf,
        /// Critical eps_bend [1/m] drawn as a contour.
        #[arg(long, default_value_t = 57.0, allow_hyphen_values = true)]
        eps_bend: f64,
        #[command(flatten)]
        fig: FigArgs,
    },
    /// The arm moving through a run's shape snapshots (or a compare pair's, overlaid):
    /// arm.gif, and an animated SVG with --svg.
    Animate(animate::AnimateArgs),
    /// Least-squares fits of the curvature ansatz phi(s; mu, eps) to user data.
    #[command(subcommand)]
    Fit(FitCmd),
    /// Built-in scenarios.
    #[command(subcommand)]
    Scenario(ScenarioCmd),
    /// Control of bend propagation with the ROM: `track` fits the activation to a target, `mpc`
    /// controls the full rod in closed loop.
    #[command(subcommand)]
    Control(control::ControlCmd),
    /// Integrator benchmark: error against cost for every stepper that suits the model.
    WorkPrecision {
        /// Test model.
        #[arg(long, value_parser = ["oscillator", "pendulum", "rom", "full", "full-octopus"])]
        model: String,
        /// Output folder.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Figure options.
#[derive(Args, Debug, Clone, Copy)]
pub struct FigArgs {
    /// Also write PNG figures beside the SVG ones (needs the cargo feature `png`).
    #[arg(long)]
    pub png: bool,
}

/// `--scenario NAME | --config FILE.toml`.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Built-in scenario (see `bendprop scenario list`).
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
    /// Scenario TOML file (schema: what `bendprop scenario show NAME` prints).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum ModelArg {
    /// The discretised Cosserat rod (projected onto (mu, eps) every sample).
    Full,
    /// The reduced-order Euler-Lagrange model in (mu, eps).
    Rom,
}

#[derive(Subcommand, Debug)]
enum FitCmd {
    /// Project measured curvature onto phi(s; mu, eps) (trapezoid weights from the s column).
    Curvature(fit_cmd::CurvatureArgs),
    /// Reconstruct the arm from labeled centreline points per frame (header t,x,y).
    Points(fit_cmd::PointsArgs),
}

#[derive(Subcommand, Debug)]
enum ScenarioCmd {
    /// Lists the built-in scenarios.
    List,
    /// Prints a built-in scenario as TOML, ready to edit and pass to --config.
    Show {
        /// Scenario name.
        name: String,
    },
}

/// Writes `text` to stdout; a closed pipe (e.g. `bendprop scenario show X | head`) is not an
/// error.
pub fn print_stdout(text: &str) -> error::CliResult<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(scenario::ScenarioError::io(std::path::Path::new("<stdout>"), e).into()),
    }
}

fn scenario_show(name: &str) -> error::CliResult<i32> {
    let sc = scenario::Scenario::builtin(name).map_err(|_| {
        error::CliError::usage(
            "scenario show",
            format!(
                "unknown scenario `{name}`; built-in scenarios: {}",
                scenario::BUILTIN_NAMES.join(", ")
            ),
        )
    })?;
    print_stdout(&sc.to_toml())?;
    Ok(0)
}

fn scenario_list() -> error::CliResult<i32> {
    let mut text = String::new();
    for n in scenario::BUILTIN_NAMES {
        if let Ok(sc) = scenario::Scenario::builtin(n) {
            text.push_str(&format!("{n:<20} {}\n", sc.description));
        }
    }
    print_stdout(&text)?;
    Ok(0)
}

fn dispatch(cli: Cli) -> error::CliResult<i32> {
    match cli.cmd {
        Cmd::Demo { out, fig } => demo::run(&out, &fig),
        Cmd::Simulate {
            model,
            src,
            t_end,
            out,
            fig,
        } => simulate::simulate(
            match model {
                ModelArg::Full => scenario::Model::Full,
                ModelArg::Rom => scenario::Model::Rom,
            },
            &src,
            t_end,
            out,
            &fig,
        ),
        Cmd::Compare {
            src,
            t_end,
            out,
            fig,
        } => simulate::compare(&src, t_end, out, &fig),
        Cmd::Sweep(a) => sweep::run(&a),
        Cmd::SweepMerge {
            dirs,
            out,
            eps_bend,
            fig,
        } => sweep::merge(&dirs, &out, eps_bend, fig.png),
        Cmd::Animate(a) => animate::run(&a),
        Cmd::Fit(FitCmd::Curvature(a)) => fit_cmd::curvature(&a),
        Cmd::Fit(FitCmd::Points(a)) => fit_cmd::points(&a),
        Cmd::Scenario(ScenarioCmd::List) => scenario_list(),
        Cmd::Scenario(ScenarioCmd::Show { name }) => scenario_show(&name),
        Cmd::Control(c) => control::run(&c),
        Cmd::WorkPrecision { model, out } => work_precision::run(&model, out.as_deref()),
    }
}

fn main() {
    let cli = Cli::parse();
    // Checks a command line without running it (the documented commands are tested this way).
    if std::env::var_os("BENDPROP_PARSE_ONLY").is_some() {
        std::process::exit(0);
    }
    let code = match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("bendprop: error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}
