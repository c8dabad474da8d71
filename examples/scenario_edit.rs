//! A scenario loaded from TOML, edited in code, run with both models and compared; its run
//! folders written as `bendprop compare` writes them.
//!
//! `cargo run --release --example scenario_edit [OUT_DIR]`

use bendprop::scenario::schema::{DampingPreset, DampingSpec};
use bendprop::scenario::write::{write_run_dir, WriteOptions};
use bendprop::scenario::{compare, RunOptions, Scenario};
use std::error::Error;

fn run(t_end: f64, out: Option<&std::path::Path>) -> Result<(), Box<dyn Error>> {
    // The TOML `bendprop scenario show bend-propagation` prints (a file would do the same
    // through Scenario::load).
    let text = Scenario::builtin("bend-propagation")?.to_toml();
    let mut sc = Scenario::from_toml(&text)?;
    // Edit in code: the Elastica octopus damping, a slower and stronger wave, a shorter run.
    sc.name = "slow-strong-wave".into();
    sc.damping = DampingSpec::preset(DampingPreset::ElasticaOctopus);
    if let Some(w) = sc.activation.as_mut() {
        w.alpha = bendprop::drag_muscle::Schedule::Affine {
            intercept: 0.04,
            slope: 0.1,
        };
        w.beta = bendprop::drag_muscle::Schedule::Constant { value: 0.8 };
    }
    sc.set_t_end(t_end)?;
    sc.validate()?;
    let c = compare(&sc, &RunOptions::default())?;
    println!(
        "{}: ROM {} / full {}; ROM - full over [0, {:.3}] s: mu RMS {:.2} mm, eps RMS {:.2} 1/m",
        sc.name,
        c.rom.stop.id(),
        c.full.stop.id(),
        c.diff.t_common,
        1e3 * c.diff.mu_rms,
        c.diff.eps_rms
    );
    assert!(c.diff.n > 10);
    // The edited scenario round-trips through its TOML form.
    assert_eq!(Scenario::from_toml(&sc.to_toml())?, sc);
    if let Some(dir) = out {
        let wo = WriteOptions::default();
        write_run_dir(&dir.join("rom"), &sc, &c.rom, wo)?;
        write_run_dir(&dir.join("full"), &sc, &c.full, wo)?;
        println!("written to {}", dir.display());
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = std::env::args().nth(1).map(std::path::PathBuf::from);
    run(1.0, out.as_deref())
}

#[test]
fn scenario_edit_runs() {
    let dir = std::env::temp_dir().join(format!("bendprop-example-{}", std::process::id()));
    run(0.1, Some(&dir)).unwrap();
    assert!(dir.join("rom/states.csv").exists() && dir.join("full/scenario.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
