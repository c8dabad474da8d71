//! The sweep: horizon, min eps, independence of thread count and sharding, failing cells.

use bend_rom::sweep::{linspace, run_sweep, shard_indices, SweepGrid, SweepOptions};
use bend_rom::{AnsatzChoice, RomConfig};
use rod_core::ansatz::{AffineCurvature, Lorentzian};
use rod_core::run::{CancelToken, Never};
use std::sync::atomic::{AtomicUsize, Ordering};

fn lz() -> Lorentzian {
    Lorentzian::new(1.2).unwrap()
}

fn grid() -> SweepGrid {
    SweepGrid::new(
        linspace(0.8, 2.0, 3).unwrap(),
        linspace(0.0, 1.0, 3).unwrap(),
    )
    .unwrap()
}

fn key(r: &bend_rom::sweep::SweepCell) -> (usize, u64, u64, String) {
    (
        r.index,
        r.min_eps.to_bits(),
        r.t_reached.to_bits(),
        r.stop_reason.clone(),
    )
}

#[test]
fn cells_do_not_depend_on_threads_or_shards() {
    let base = RomConfig::paper_bend_propagation();
    let g = grid();
    let stop = CancelToken::new();
    let calls = AtomicUsize::new(0);
    let progress = |_d: usize, _t: usize| {
        calls.fetch_add(1, Ordering::Relaxed);
    };
    let one = SweepOptions {
        threads: Some(1),
        ..Default::default()
    };
    let two = SweepOptions {
        threads: Some(2),
        ..Default::default()
    };
    let a = run_sweep(&lz(), &base, &g, &one, &stop, &progress).unwrap();
    let b = run_sweep(&lz(), &base, &g, &two, &stop, &progress).unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), 2 * g.len());
    assert_eq!(a.len(), g.len());
    let ka: Vec<_> = a.iter().map(key).collect();
    let kb: Vec<_> = b.iter().map(key).collect();
    assert_eq!(ka, kb);
    let mut merged = Vec::new();
    for k in 0..2 {
        let o = SweepOptions {
            threads: Some(2),
            shard: Some((k, 2)),
            ..Default::default()
        };
        let rows = run_sweep(&lz(), &base, &g, &o, &stop, &|_, _| {}).unwrap();
        assert!(rows.iter().all(|r| r.index % 2 == k));
        merged.extend(rows);
    }
    merged.sort_by_key(|r| r.index);
    let km: Vec<_> = merged.iter().map(key).collect();
    assert_eq!(ka, km);
    for r in &a {
        let (v, b) = g.cell(r.index).unwrap();
        assert_eq!(
            (r.v0_over_l0.to_bits(), r.beta0.to_bits()),
            (v.to_bits(), b.to_bits())
        );
        // Horizon: until the front reaches the tip (t = L0/v0) or the ROM stops.
        let horizon = 1.0 / r.v0_over_l0;
        assert!(r.t_reached <= horizon * (1.0 + 1e-12));
        if r.stop_reason == "completed" {
            assert!((r.t_reached - horizon).abs() < 1e-12 * horizon);
        }
        // min eps includes t = 0: never above eps(0).
        assert!(r.min_eps <= base.q0[1]);
    }
    // beta0 = 0 is passive unfolding: its min eps is the unfolding run's eps minimum over the
    // same horizon (eps decreases monotonically there, so it is eps at the horizon).
    let unf = bend_rom::simulate(lz(), &RomConfig::paper_unfolding(), &mut Never, &stop).unwrap();
    for iv in 0..3 {
        let r = &a[iv * 3];
        let horizon = 1.0 / r.v0_over_l0;
        // The sweep's last sample is the state at the horizon itself: bracket it between the
        // unfolding run's samples just before and just after.
        let before = unf.samples.iter().rev().find(|s| s.t <= horizon).unwrap();
        let after = unf.samples.iter().find(|s| s.t >= horizon).unwrap();
        let (lo, hi) = (after.q[1], before.q[1]);
        assert!(
            r.min_eps >= lo * (1.0 - 1e-7) && r.min_eps <= hi * (1.0 + 1e-7),
            "v0 row {iv}: {} not in [{lo}, {hi}]",
            r.min_eps
        );
    }
}

#[test]
fn fixed_horizon_and_failing_cells_keep_rows() {
    let mut base = RomConfig::paper_bend_propagation();
    let g = grid();
    let o = SweepOptions {
        t_end: Some(0.1),
        threads: Some(2),
        shard: None,
    };
    let stop = CancelToken::new();
    let rows = run_sweep(&lz(), &base, &g, &o, &stop, &|_, _| {}).unwrap();
    assert!(rows.iter().all(|r| (r.t_reached - 0.1).abs() < 1e-12));
    // The same map through the built-in family's convenience call: the same rows.
    let again = AnsatzChoice::Lorentzian { k: 1.2 }
        .run_sweep(&base, &g, &o, &stop, &|_, _| {})
        .unwrap();
    assert_eq!(rows, again);
    // Every cell fails to start (threshold above det M(q0)): each keeps its row.
    base.det_threshold = 1.0;
    let rows = run_sweep(&lz(), &base, &g, &o, &stop, &|_, _| {}).unwrap();
    assert_eq!(rows.len(), g.len());
    assert!(rows
        .iter()
        .all(|r| r.stop_reason == "error" && r.min_eps.is_nan() && !r.stop_detail.is_empty()));
}

#[test]
fn grid_and_shard_helpers() {
    assert_eq!(
        linspace(0.0, 1.0, 21).unwrap()[20].to_bits(),
        1.0f64.to_bits()
    );
    assert!(linspace(0.0, 1.0, 0).is_err());
    assert_eq!(SweepGrid::paper().len(), 420);
    assert_eq!(shard_indices(10, 1, 3).unwrap(), vec![1, 4, 7]);
    assert!(shard_indices(10, 3, 3).is_err());
    assert!(SweepGrid::new(vec![], vec![0.5]).is_err());
    assert!(SweepGrid::new(vec![-1.0], vec![0.5]).is_err());
}

/// A cancelled token stops every cell as `interrupted` (rows kept); an ansatz without an `eps`
/// coordinate is refused with a message naming its coordinates.
#[test]
fn cancel_and_ansatz_without_eps() {
    let base = RomConfig::paper_bend_propagation();
    let g = grid();
    let o = SweepOptions {
        threads: Some(2),
        ..Default::default()
    };
    let stop = CancelToken::new();
    stop.cancel();
    let rows = run_sweep(&lz(), &base, &g, &o, &stop, &|_, _| {}).unwrap();
    assert_eq!(rows.len(), g.len());
    assert!(rows
        .iter()
        .all(|r| r.stop_reason == "interrupted" && r.t_reached == 0.0));
    let mut af = base.clone();
    af.q0 = vec![8.0, -20.0];
    let e = run_sweep(
        &AffineCurvature,
        &af,
        &g,
        &o,
        &CancelToken::new(),
        &|_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("kappa0, kappa1"), "{e}");
}
