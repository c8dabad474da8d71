//! The studies behind the ROM defaults and the damping table of docs/rom.md:
//! `cargo run --release -p bend-rom --example rom_studies [quadrature|tolerance|damping|scenarios|cost|user-ansatz|fingerprint FILE|all]`.

use bend_rom::sweep::{run_sweep, SweepGrid, SweepOptions};
use bend_rom::{simulate, IntegratorConfig, QuadratureConfig, RomConfig, RomRun};
use rod_core::ansatz::{CurvatureAnsatz, Jet, Lorentzian};
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};
use std::time::Instant;

/// The paper's ansatz, k = 1.2.
fn paper_ansatz() -> Lorentzian {
    Lorentzian::new(1.2).expect("k")
}

fn run(c: &RomConfig) -> RomRun {
    simulate(paper_ansatz(), c, &mut Never, &CancelToken::new()).expect("valid configuration")
}

fn map(base: &RomConfig, threads: usize) -> Vec<bend_rom::sweep::SweepCell> {
    run_sweep(
        &paper_ansatz(),
        base,
        &SweepGrid::paper(),
        &SweepOptions {
            threads: Some(threads),
            ..Default::default()
        },
        &CancelToken::new(),
        &|_, _| {},
    )
    .expect("sweep")
}

fn at(r: &RomRun, t: f64) -> (f64, f64) {
    let s = r.sample_near(t).expect("samples");
    (s.q[0], s.q[1])
}

fn quadrature() {
    println!("## Quadrature study (bend propagation, dopri5 rtol 1e-12, q at t = 1.0 s)");
    let mut c = RomConfig::paper_bend_propagation();
    c.integrator = IntegratorConfig::dopri5(1e-12, 1e-14);
    c.t_end = 1.0;
    let mut rows = Vec::new();
    for (p, o) in [
        (4, 10),
        (8, 6),
        (8, 10),
        (12, 10),
        (16, 6),
        (16, 8),
        (16, 10),
        (24, 10),
        (32, 10),
        (64, 10),
        (128, 10),
    ] {
        c.quadrature = QuadratureConfig {
            panels: p,
            order: o,
        };
        let r = run(&c);
        rows.push((p, o, r.stop.id(), at(&r, 1.0)));
    }
    let (_, _, _, (mr, er)) = rows.last().copied().expect("rows");
    println!("| panels x order | nodes | stop | mu(1) [m] | eps(1) [1/m] | |d mu| / mu | |d eps| / eps |");
    println!("|---|---|---|---|---|---|---|");
    for (p, o, stop, (m, e)) in rows {
        println!(
            "| {p} x {o} | {} | {stop} | {m:.12} | {e:.10} | {:.1e} | {:.1e} |",
            p * o,
            ((m - mr) / mr).abs(),
            ((e - er) / er).abs()
        );
    }
    // The 420-cell map (the default ROM tolerance) with the default rule against 32 x 10.
    let base = RomConfig::paper_bend_propagation();
    let fine = RomConfig {
        quadrature: QuadratureConfig {
            panels: 32,
            order: 10,
        },
        ..base.clone()
    };
    let (a, b) = (map(&base, 2), map(&fine, 2));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| ((x.min_eps - y.min_eps) / y.min_eps).abs())
        .fold(0.0f64, f64::max);
    let same_stops = a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.stop_reason == y.stop_reason);
    println!(
        "\n420-cell map, 16 x 8 vs 32 x 10: min eps within {worst:.1e} relative; same stop in every cell: {same_stops}"
    );
    // c4 = 0: the sharp-bend run (eps to several hundred 1/m before the det M stop).
    println!("\nc4 = 0 (sharpest bends), stop time and eps at the stop:");
    let mut c = RomConfig::paper_bend_propagation();
    c.damping = DampingParams {
        rotational: 0.0,
        ..DampingParams::table_i_literal()
    }
    .into();
    c.integrator = IntegratorConfig::dopri5(1e-12, 1e-14);
    for (p, o) in [
        (8, 10),
        (16, 6),
        (16, 8),
        (16, 10),
        (32, 10),
        (64, 10),
        (128, 10),
    ] {
        c.quadrature = QuadratureConfig {
            panels: p,
            order: o,
        };
        let r = run(&c);
        let l = r.samples.last().expect("samples");
        println!(
            "| {p} x {o} | {} | t_stop {:.10} | eps {:.6} | peak {:.4} |",
            r.stop.id(),
            r.t_reached,
            l.q[1],
            l.peak_kappa
        );
    }
}

fn tolerance() {
    println!("## Integrator study (bend propagation 1.25 s, default quadrature)");
    let mut refc = RomConfig::paper_bend_propagation();
    refc.integrator = IntegratorConfig::dopri5(1e-13, 1e-15);
    let r0 = run(&refc);
    println!("| integrator | steps | rhs | wall [ms] | max |d mu| [m] | max |d eps|/eps | balance drift |");
    println!("|---|---|---|---|---|---|---|");
    for integ in [
        IntegratorConfig::dopri5(1e-4, 1e-4),
        IntegratorConfig::dopri5(1e-5, 1e-5),
        IntegratorConfig::dopri5(1e-6, 1e-6),
        IntegratorConfig::dopri5(1e-6, 1e-8),
        IntegratorConfig::dopri5(1e-8, 1e-8),
        IntegratorConfig::dopri5(1e-8, 1e-10),
        IntegratorConfig::dopri5(1e-10, 1e-10),
        IntegratorConfig::rk4_paper(),
        IntegratorConfig::Rk4 { dt: 2.5e-4 },
    ] {
        let mut c = RomConfig::paper_bend_propagation();
        c.integrator = integ;
        let t0 = Instant::now();
        let r = run(&c);
        let wall = t0.elapsed().as_secs_f64() * 1e3;
        let mut dm = 0.0f64;
        let mut de = 0.0f64;
        for s in &r.samples {
            let (m, e) = at(&r0, s.t);
            dm = dm.max((s.q[0] - m).abs());
            de = de.max(((s.q[1] - e) / e).abs());
        }
        let e0 = r.samples[0].balance();
        let drift = r
            .samples
            .iter()
            .map(|s| ((s.balance() - e0) / e0).abs())
            .fold(0.0, f64::max);
        println!(
            "| {integ:?} | {} | {} | {wall:.2} | {dm:.1e} | {de:.1e} | {drift:.1e} |",
            r.stats.steps, r.stats.rhs_evals
        );
    }
}

fn damping_presets() -> Vec<(&'static str, DampingParams)> {
    let rod = rod_core::params::RodParams::paper();
    let mut c4zero = DampingParams::table_i_literal();
    c4zero.rotational = 0.0;
    vec![
        (
            "Table I literal (c3 = c4 = 0.01)",
            DampingParams::table_i_literal(),
        ),
        ("c4 = 0 (c3 = 0.01)", c4zero),
        (
            "Elastica octopus (r^2, r^4)",
            DampingParams::elastica_octopus(),
        ),
        (
            "mass-proportional nu = 0.1",
            DampingParams::mass_proportional(0.1, &rod),
        ),
        ("none", DampingParams::none()),
    ]
}

fn damping(with_map: bool) {
    println!("## Damping study");
    println!("| damping | unfolding stop / t | bend-prop stop / t | peak kappa for t >= 0.25 s [1/m] | eps(end) | mu - alpha at 0.25/0.5/1.0 s [mm] | map: cells min eps > 57 | map wall [s] |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, d) in damping_presets() {
        let mut u = RomConfig::paper_unfolding();
        u.damping = d.into();
        let ru = run(&u);
        let mut b = RomConfig::paper_bend_propagation();
        b.damping = d.into();
        let rb = run(&b);
        let l0 = b.rod.length;
        let dma: Vec<String> = [0.25, 0.5, 1.0]
            .iter()
            .map(|&t| {
                if t <= rb.t_reached {
                    let (m, _) = at(&rb, t);
                    format!("{:.1}", (m - (0.2 + 0.8 * t) * l0) * 1e3)
                } else {
                    "-".into()
                }
            })
            .collect();
        let (map, wall) = if with_map {
            let t0 = Instant::now();
            let rows = map(&b, 2);
            let wall = t0.elapsed().as_secs_f64();
            let mut reasons = std::collections::BTreeMap::new();
            for r in &rows {
                *reasons.entry(r.stop_reason.clone()).or_insert(0usize) += 1;
            }
            eprintln!("stop reasons {name}: {reasons:?}");
            let above = rows.iter().filter(|r| r.min_eps > 57.0).count();
            let g = SweepGrid::paper();
            eprintln!("map {name}: rows beta0 = 1.0 (top) .. 0.0, columns v0/L0 = 0.1 .. 2.0; # min eps > 57, + > 50, . otherwise");
            for ib in (0..g.beta0.len()).rev() {
                let line: String = (0..g.v0_over_l0.len())
                    .map(|iv| {
                        let e = rows[iv * g.beta0.len() + ib].min_eps;
                        if e > 57.0 {
                            '#'
                        } else if e > 50.0 {
                            '+'
                        } else {
                            '.'
                        }
                    })
                    .collect();
                eprintln!("  {:.2} {line}", g.beta0[ib]);
            }
            let best = rows
                .iter()
                .max_by(|a, b| a.min_eps.total_cmp(&b.min_eps))
                .map(|r| (r.v0_over_l0, r.beta0, r.min_eps));
            eprintln!("  largest min eps: {best:?}");
            // Shape: for each beta0 column, the smallest v0/L0 with min eps > 57.
            let g = SweepGrid::paper();
            let mut edge = String::new();
            for (ib, beta) in g.beta0.iter().enumerate().step_by(4) {
                let first = (0..g.v0_over_l0.len())
                    .find(|&iv| rows[iv * g.beta0.len() + ib].min_eps > 57.0)
                    .map(|iv| format!("{:.1}", g.v0_over_l0[iv]))
                    .unwrap_or_else(|| "-".into());
                edge.push_str(&format!(" b{beta:.1}:{first}"));
            }
            (format!("{above}/420 (v0 edge{edge})"), format!("{wall:.2}"))
        } else {
            ("-".into(), "-".into())
        };
        println!(
            "| {name} | {} {:.3} | {} {:.3} | {:.1} | {:.1} | {} | {map} | {wall} |",
            ru.stop.id(),
            ru.t_reached,
            rb.stop.id(),
            rb.t_reached,
            rb.samples
                .iter()
                .filter(|s| s.t >= 0.25)
                .map(|s| s.peak_kappa.abs())
                .fold(0.0, f64::max),
            rb.samples.last().expect("samples").q[1],
            dma.join(" / ")
        );
    }
}

fn scenarios() {
    println!("## Paper scenarios (default settings)");
    for c in [
        RomConfig::paper_unfolding(),
        RomConfig::paper_bend_propagation(),
    ] {
        let r = run(&c);
        print!(
            "t_end {} stop {} t_reached {} steps {} rhs {} wall {:.2} ms peak {:.2} |",
            c.t_end,
            r.stop.id(),
            r.t_reached,
            r.stats.steps,
            r.stats.rhs_evals,
            r.stats.wall_seconds * 1e3,
            r.max_peak_kappa()
        );
        for t in [0.25, 0.5, 1.0] {
            let (m, e) = at(&r, t);
            print!(" t={t}: mu {m:.5} eps {e:.3} |");
        }
        println!();
    }
}

/// CPU time of this thread [s] (Linux /proc/thread-self/schedstat), to report costs on a
/// shared machine where wall time includes waiting for a core.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .next()
                .and_then(|x| x.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn cost() {
    use bend_rom::simulate::build_system;
    use rod_core::integrate::OdeSystem;
    println!("## Cost (CPU time of the thread, and wall time; best of 5 batches)");
    for (panels, order, form, simd) in [
        (16, 8, bend_rom::EquationForm::EulerLagrange, true),
        (16, 8, bend_rom::EquationForm::EulerLagrange, false),
        (16, 10, bend_rom::EquationForm::EulerLagrange, true),
        (64, 10, bend_rom::EquationForm::EulerLagrange, true),
        (16, 8, bend_rom::EquationForm::Hamiltonian, true),
    ] {
        let mut cfg = RomConfig::paper_bend_propagation();
        cfg.quadrature = QuadratureConfig { panels, order };
        cfg.form = form;
        let (mut sys, mut y) = build_system(paper_ansatz(), &cfg).expect("cfg");
        sys.model_mut().set_simd(simd);
        y[0] = 0.118;
        y[1] = 56.6;
        y[2] = 0.05;
        y[3] = -20.0;
        let mut dy = vec![0.0; y.len()];
        let n = 20_000;
        let (mut c_best, mut w_best) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            let (c0, w0) = (cpu_seconds(), Instant::now());
            for i in 0..n {
                sys.rhs(0.5 + 1e-9 * i as f64, &y, &mut dy);
            }
            c_best = c_best.min(cpu_seconds() - c0);
            w_best = w_best.min(w0.elapsed().as_secs_f64());
        }
        let path = match (form, simd) {
            (bend_rom::EquationForm::Hamiltonian, _) => "two-pass reference path",
            (_, true) => "fused kernel, best instruction set",
            (_, false) => "fused kernel, portable baseline",
        };
        println!(
            "rhs {panels}x{order} {form:?} ({path}): {:.2} us CPU, {:.2} us wall",
            c_best / n as f64 * 1e6,
            w_best / n as f64 * 1e6
        );
    }
    for (label, integ) in [
        ("dopri5 1e-4", IntegratorConfig::dopri5(1e-4, 1e-4)),
        ("dopri5 1e-5", IntegratorConfig::dopri5(1e-5, 1e-5)),
        ("dopri5 1e-6 (default)", IntegratorConfig::default()),
        ("dopri5 1e-8", IntegratorConfig::dopri5(1e-8, 1e-10)),
        ("rk4 1e-3", IntegratorConfig::rk4_paper()),
    ] {
        let mut cfg = RomConfig::paper_bend_propagation();
        cfg.integrator = integ;
        let reps = 20;
        let (c0, w0) = (cpu_seconds(), Instant::now());
        let mut rhs = 0;
        let mut integ_wall = f64::INFINITY;
        for _ in 0..reps {
            let r = run(&cfg);
            rhs = r.stats.rhs_evals;
            integ_wall = integ_wall.min(r.stats.wall_seconds);
        }
        let (c, w) = (cpu_seconds() - c0, w0.elapsed().as_secs_f64());
        println!(
            "bend propagation {label}: {:.2} ms CPU, {:.2} ms wall per run incl. per-sample outputs; integration loop alone (RomRun::wall_seconds, best of {reps}) {:.2} ms ({rhs} rhs)",
            c / reps as f64 * 1e3,
            w / reps as f64 * 1e3,
            integ_wall * 1e3
        );
    }
    // The paper's 20 x 21 control map on 2 threads (Table I literal, default integrator).
    let base = RomConfig::paper_bend_propagation();
    let opts = SweepOptions {
        threads: Some(2),
        ..Default::default()
    };
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        let rows = map(&base, opts.threads.unwrap_or(2));
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(rows.len(), 420);
    }
    println!("20 x 21 map, 2 threads: {best:.2} s wall (best of 3)");
}

/// The bits of the paper runs (every sample) and of the default 20 x 21 map (every cell), one
/// line each, to compare two builds: `rom_studies fingerprint out.txt` on both, then `cmp`.
fn fingerprint(path: &str) {
    use std::io::Write;
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).expect("output file"));
    for (name, c) in [
        ("unfolding", RomConfig::paper_unfolding()),
        ("bend", RomConfig::paper_bend_propagation()),
    ] {
        let r = run(&c);
        writeln!(
            f,
            "run {name} {} {:016x} steps {} rej {} rhs {}",
            r.stop.id(),
            r.t_reached.to_bits(),
            r.stats.steps,
            r.stats.rejected,
            r.stats.rhs_evals
        )
        .expect("write");
        for s in &r.samples {
            let v = [
                s.t,
                s.q[0],
                s.q[1],
                s.qdot[0],
                s.qdot[1],
                s.det_mass,
                s.kinetic,
                s.elastic,
                s.muscle,
                s.dissipated,
                s.muscle_work,
                s.peak_kappa,
                s.s_peak,
                s.tip[0],
                s.tip[1],
            ];
            let hex: Vec<String> = v.iter().map(|x| format!("{:016x}", x.to_bits())).collect();
            writeln!(f, "{}", hex.join(" ")).expect("write");
        }
    }
    for r in map(&RomConfig::paper_bend_propagation(), 2) {
        writeln!(
            f,
            "cell {} {:016x} {:016x} {:016x} {:016x} {} {}",
            r.index,
            r.v0_over_l0.to_bits(),
            r.beta0.to_bits(),
            r.min_eps.to_bits(),
            r.t_reached.to_bits(),
            r.stop_reason,
            r.stop_detail
        )
        .expect("write");
    }
}

/// The paper's Lorentzian written by a user with only the two required methods: the ROM
/// integrates its curvature jets itself (the quadrature-Theta path).
#[derive(Clone)]
struct UserLorentzian;

impl CurvatureAnsatz<2> for UserLorentzian {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        let (mu, eps, k) = (q[0], q[1], 1.2);
        let x = s - mu;
        let ex2 = eps * eps * x * x;
        let d = 1.0 + ex2;
        let (d2, d3) = (d * d, d * d * d);
        let mueps = 2.0 * k * eps * eps * x * (3.0 - ex2) / d3;
        Jet {
            value: k * eps / d,
            grad: [2.0 * k * eps * eps * eps * x / d2, k * (1.0 - ex2) / d2],
            hess: [
                [2.0 * k * eps * eps * eps * (3.0 * ex2 - 1.0) / d3, mueps],
                [mueps, -2.0 * k * eps * x * x * (3.0 - ex2) / d3],
            ],
        }
    }
    fn check(&self, q: &[f64; 2]) -> Result<(), rod_core::RodError> {
        paper_ansatz().check(q)
    }
}

/// [`UserLorentzian`] claiming a closed-form angle without having one: the ROM then calls the
/// trait's default (adaptive-quadrature) `angle_jet` at every node, which is what a user
/// ansatz cost before the quadrature-Theta path.
#[derive(Clone)]
struct AdaptiveAngle;

impl CurvatureAnsatz<2> for AdaptiveAngle {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        UserLorentzian.curvature_jet(s, q)
    }
    fn check(&self, q: &[f64; 2]) -> Result<(), rod_core::RodError> {
        paper_ansatz().check(q)
    }
    fn has_closed_form_angle(&self) -> bool {
        true
    }
}

/// Best-of-5 thread CPU time of one right-hand side [us] at the paper state near t = 0.5 s.
fn rhs_cost<A: CurvatureAnsatz<2> + Clone>(a: A, n: usize) -> f64 {
    use bend_rom::simulate::build_system;
    use rod_core::integrate::OdeSystem;
    let cfg = RomConfig::paper_bend_propagation();
    let (mut sys, mut y) = build_system(a, &cfg).expect("cfg");
    y[0] = 0.118;
    y[1] = 56.6;
    y[2] = 0.05;
    y[3] = -20.0;
    let mut dy = vec![0.0; y.len()];
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let c0 = cpu_seconds();
        for i in 0..n {
            sys.rhs(0.5 + 1e-9 * i as f64, &y, &mut dy);
        }
        best = best.min(cpu_seconds() - c0);
    }
    best / n as f64 * 1e6
}

/// Best-of-5 thread CPU time of one right-hand side [us] of the 3-coordinate Lorentzian at the
/// paper state near t = 0.5 s (k = 1.2, kdot = 0).
fn rhs_cost_gain(n: usize) -> f64 {
    use bend_rom::simulate::build_system;
    use rod_core::integrate::OdeSystem;
    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.q0 = vec![0.04, 100.0, 1.2];
    cfg.qdot0 = vec![];
    cfg.det_threshold = 0.0;
    let (mut sys, mut y) = build_system(rod_core::ansatz::LorentzianGain, &cfg).expect("cfg");
    y[..6].copy_from_slice(&[0.118, 56.6, 1.2, 0.05, -20.0, 0.0]);
    let mut dy = vec![0.0; y.len()];
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let c0 = cpu_seconds();
        for i in 0..n {
            sys.rhs(0.5 + 1e-9 * i as f64, &y, &mut dy);
        }
        best = best.min(cpu_seconds() - c0);
    }
    best / n as f64 * 1e6
}

/// The quadrature-Theta path (a user ansatz with only `names` + `curvature_jet`) against the
/// closed form on the paper's bend propagation: (mu, eps) differences and run times.
fn user_ansatz() {
    let (r_lz, r_user, r_adapt) = (
        rhs_cost(paper_ansatz(), 20_000),
        rhs_cost(UserLorentzian, 20_000),
        rhs_cost(AdaptiveAngle, 200),
    );
    println!("## One rhs (16 x 8, CPU, best of 5)");
    println!(
        "closed-form Lorentzian {r_lz:.2} us; user ansatz, quadrature Theta {r_user:.2} us ({:.2}x); \
         user ansatz through the default adaptive angle_jet {r_adapt:.1} us ({:.0}x)",
        r_user / r_lz,
        r_adapt / r_lz
    );
    let r_gain = rhs_cost_gain(20_000);
    println!(
        "3-coordinate LorentzianGain (closed-form batched path) {r_gain:.2} us ({:.2}x)",
        r_gain / r_lz
    );
    println!("## User ansatz (names + curvature_jet only) vs the built-in Lorentzian");
    let c = RomConfig::paper_bend_propagation();
    let reps = 20;
    let time = |f: &dyn Fn() -> RomRun| {
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..reps {
            let r = f();
            best = best.min(r.stats.wall_seconds);
            last = Some(r);
        }
        (best, last.expect("runs"))
    };
    let (t_ref, r_ref) = time(&|| run(&c));
    let (t_user, r_user) =
        time(&|| simulate(UserLorentzian, &c, &mut Never, &CancelToken::new()).expect("run"));
    println!("| ansatz | stop | steps | rhs | integration loop, best of {reps} [ms] | ratio |");
    println!("|---|---|---|---|---|---|");
    let c0 = Instant::now();
    let r_adapt = simulate(AdaptiveAngle, &c, &mut Never, &CancelToken::new()).expect("run");
    let t_adapt = c0.elapsed().as_secs_f64().min(r_adapt.stats.wall_seconds);
    for (name, r, t) in [
        ("Lorentzian (closed form)", &r_ref, t_ref),
        ("user (quadrature Theta)", &r_user, t_user),
        (
            "user via the default adaptive angle_jet (one run)",
            &r_adapt,
            t_adapt,
        ),
    ] {
        println!(
            "| {name} | {} | {} | {} | {:.3} | {:.2} |",
            r.stop.id(),
            r.stats.steps,
            r.stats.rhs_evals,
            t * 1e3,
            t / t_ref
        );
    }
    let (mut dm, mut de) = (0.0f64, 0.0f64);
    for (a, b) in r_ref.samples.iter().zip(&r_user.samples) {
        dm = dm.max((a.q[0] - b.q[0]).abs());
        de = de.max(((a.q[1] - b.q[1]) / a.q[1]).abs());
    }
    println!("max over the samples: |d mu| = {dm:.2e} m, |d eps|/eps = {de:.2e}");
    for t in [0.25, 0.5, 1.0] {
        let (a, b) = (
            r_ref.sample_near(t).expect("sample"),
            r_user.sample_near(t).expect("sample"),
        );
        println!(
            "t = {t}: mu {:.9} vs {:.9} (d {:.1e} m), eps {:.7} vs {:.7} (rel d {:.1e})",
            a.q[0],
            b.q[0],
            b.q[0] - a.q[0],
            a.q[1],
            b.q[1],
            (b.q[1] - a.q[1]) / a.q[1]
        );
    }
}

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    match what.as_str() {
        "fingerprint" => fingerprint(&std::env::args().nth(2).expect("output file")),
        "user-ansatz" => user_ansatz(),
        "quadrature" => quadrature(),
        "tolerance" => tolerance(),
        "damping" => damping(true),
        "damping-nomap" => damping(false),
        "scenarios" => scenarios(),
        "cost" => cost(),
        _ => {
            scenarios();
            quadrature();
            tolerance();
            damping(true);
        }
    }
}
