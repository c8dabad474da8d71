//! The paper's Section V pipeline end to end on a synthetic film (docs/field-data.md):
//!
//! 1. a full-rod run of a hidden-parameter variant of `experiment-case-2` (the "octopus");
//! 2. filmed at 30 fps: 10 points along the arm rendered into a DeepLabCut CSV through a
//!    rotated camera (image y down), with pixel noise, mis-detections at low likelihood, two
//!    frames that lose the base and one that loses most points;
//! 3. the file read back (`scenario::dlc`, as `bendprop fit points --format dlc` does) and
//!    (mu, eps) reconstructed frame by frame;
//! 4. compared with the full rod's own projection (the truth: what the reconstruction should
//!    find) and with the ROM run of the published case (the model);
//! 5. the activation alpha(t), beta(t) fitted to the reconstruction with `control::track` on
//!    the published case (pwl, [`KNOTS`] knots, at most [`MAX_ITER`] iterations; what
//!    `bendprop control track --target target.csv --scenario experiment-case-2 --knots 5 --max-iter 20`
//!    does), the fitted controls run in the ROM and the full rod, compared with the
//!    reconstruction and the truth;
//! 6. one figure of data, reconstruction, model and fitted model.
//!
//! `cargo run --release --example field_data [OUT_DIR]` (default `out/field-data`) prints the
//! error per frame, its summary, the fit and its tracking errors, and writes `arm_dlc.csv`,
//! `fit/` (fit.csv, curvature.csv, shape.csv), `full/` and `rom/` run folders,
//! `reconstruction.csv`, `target.csv`, `track/` (the `control track` folder: controls.csv,
//! iterations.csv, scenario.toml, rom/, full/, summary.json), `track.csv` (fitted, hidden and
//! published controls and the fitted runs' (mu, eps) at the frame times) and `field_data.svg`.

use bendprop::control::report::at_times;
use bendprop::control::study::{track_scenario, TrackRequest};
use bendprop::control::target::Target;
use bendprop::control::track::tracking_rms;
use bendprop::drag_muscle::Schedule;
use bendprop::fit;
use bendprop::scenario::dlc::figure::{FieldFig, FieldFrame};
use bendprop::scenario::dlc::{read_dlc, DlcOptions, DlcWriter, PixelScale};
use bendprop::scenario::figures::write_figure;
use bendprop::scenario::fit_io;
use bendprop::scenario::schema::TimeStep;
use bendprop::scenario::write::{num, write_run_dir, WriteOptions};
use bendprop::scenario::{run_full, run_rom, ModelRun, RunOptions, Scenario};
use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Video frame rate [1/s].
const FPS: f64 = 30.0;
/// Camera scale [m/px]: the 0.2 m arm spans 800 px.
const SCALE: f64 = 2.5e-4;
/// Camera rotation [rad]: the image axes are turned by 20 degrees against the lab's.
const ROT: f64 = 0.349_065_850_398_865_9;
/// Pixel of the arm's base.
const BASE_PX: (f64, f64) = (420.0, 700.0);
/// Pixel noise (standard deviation) [px].
const NOISE_PX: f64 = 0.7;
/// Probability of a mis-detection of a point other than the base.
const P_MISS: f64 = 0.04;
/// Rod nodes filmed (of 101): 10 points, base and tip included.
const NODES: [usize; 10] = [0, 11, 22, 33, 44, 56, 67, 78, 89, 100];

/// Knots of the fitted pwl activation (uniform over [0, t_end]): 5 knots, 10 parameters. The
/// filmed wave (alpha affine in t, beta constant) is exactly representable with 2; 5 leave
/// room for a front that speeds up or slows down. The CLI's default 8 (16 parameters) costs
/// about 1.6x per iteration (one sensitivity per parameter) and fits 35 frames of (mu, eps)
/// that carry millimetres of definition error with more freedom than the film supports.
const KNOTS: usize = 5;
/// Largest number of Levenberg-Marquardt iterations (the CLI's default is 30). 30 iterations
/// of the 5-knot fit cost 39 s CPU (59 s wall on the shared machine); 20 keep the step within
/// about 40 s wall (see docs/field-data.md for what the last 10 would change).
const MAX_ITER: usize = 20;
/// Relative tolerance of the ROM runs inside the fit (the CLI's default).
const TRACK_RTOL: f64 = 1e-8;

/// SplitMix64 with Box-Muller normals (seeded: the same film every run).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// Lab (x, y) [m] to image pixels: rotation, scale, y down.
fn to_px(x: f64, y: f64) -> (f64, f64) {
    let (c, s) = (ROT.cos(), ROT.sin());
    let (xr, yr) = (c * x - s * y, s * x + c * y);
    (BASE_PX.0 + xr / SCALE, BASE_PX.1 - yr / SCALE)
}

/// Lab (x, y) [m] to the metres the reader gives back (pixels times the scale, y flipped).
fn to_camera_m(x: f64, y: f64) -> (f64, f64) {
    let (px, py) = to_px(x, y);
    (px * SCALE, -py * SCALE)
}

/// The scenarios: the filmed arm (hidden parameters) and the published case (the model's).
fn scenarios() -> Result<(Scenario, Scenario), Box<dyn Error>> {
    let mut model = Scenario::builtin("experiment-case-2")?;
    // Samples every 1/300 s, so that every video frame k/30 s is a sample, and the full rod's
    // step on that grid (dt_full = auto).
    model.output_interval = 1.0 / 300.0;
    model.numerics.dt_full = TimeStep::Auto;
    let frames = (model.t_end * FPS + 1e-9).floor() as usize;
    model.snapshot_times = (0..=frames).map(|k| k as f64 / FPS).collect();
    let mut truth = model.clone();
    truth.name = "experiment-case-2-hidden".into();
    truth.description =
        "experiment case 2 with hidden parameters: zeta2 12 (15), c_per 16.2 (20.26), front 0.18 t (0.16 t)"
            .into();
    truth.muscle.zeta2 = 12.0;
    truth.drag.c_per = 16.2;
    if let Some(w) = truth.activation.as_mut() {
        w.alpha = Schedule::Affine {
            intercept: 0.0,
            slope: 0.18,
        };
    }
    model.validate()?;
    truth.validate()?;
    Ok((truth, model))
}

/// (mu, eps) of the run's sample at `t`, and |t_sample - t|.
fn state_at(run: &ModelRun, t: f64) -> (f64, f64, f64) {
    let s = run
        .samples
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .expect("a run has samples");
    (s.mu, s.eps, (s.t - t).abs())
}

/// Renders the full run's shape snapshots into DeepLabCut rows (x px, y px, likelihood).
fn film(full: &ModelRun) -> Vec<Vec<[f64; 3]>> {
    let mut rng = Rng(2026);
    full.snapshots
        .iter()
        .enumerate()
        .map(|(k, snap)| {
            NODES
                .iter()
                .enumerate()
                .map(|(j, &n)| {
                    let (px, py) = to_px(snap.x[n], snap.y[n]);
                    let (mut px, mut py) =
                        (px + NOISE_PX * rng.normal(), py + NOISE_PX * rng.normal());
                    let mut l = 0.85 + 0.15 * rng.uniform();
                    // A mis-detection: somewhere else, at low likelihood.
                    let miss = j > 0 && rng.uniform() < P_MISS;
                    let lost_base = j == 0 && (k == 7 || k == 23);
                    let lost_most = k == 30 && (2..9).contains(&j);
                    if miss || lost_base || lost_most {
                        l = 0.05 + 0.45 * rng.uniform();
                        px += 15.0 * rng.normal();
                        py += 15.0 * rng.normal();
                    }
                    [px, py, l]
                })
                .collect()
        })
        .collect()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn run(out: &Path) -> Result<(), Box<dyn Error>> {
    std::fs::create_dir_all(out)?;
    let (truth, model) = scenarios()?;
    let t0 = std::time::Instant::now();
    let full = run_full(&truth, &RunOptions::default())?;
    let rom = run_rom(&model, &RunOptions::default())?;
    let rom_hidden = run_rom(&truth, &RunOptions::default())?;
    let wo = WriteOptions::default();
    write_run_dir(&out.join("full"), &truth, &full, wo)?;
    write_run_dir(&out.join("rom"), &model, &rom, wo)?;
    println!(
        "runs: full rod ({}, {}) {} to t = {:.3} s, ROM ({}) {} to t = {:.3} s; {:.1} s",
        truth.name,
        full.extra
            .iter()
            .find(|(k, _)| k == "dt")
            .map_or("dt ?".to_string(), |(_, v)| format!("dt = {v} s")),
        full.stop.id(),
        full.t_reached,
        model.name,
        rom.stop.id(),
        rom.t_reached,
        t0.elapsed().as_secs_f64()
    );
    // Do the snapshots land on the video frames?
    let off = full
        .snapshots
        .iter()
        .zip(&truth.snapshot_times)
        .map(|(s, &t)| (s.t - t).abs())
        .fold(0.0, f64::max);
    println!(
        "{} snapshots (frames k/30 s); largest |t_snapshot - k/30| = {off:.1e} s",
        full.snapshots.len()
    );

    // The film.
    let rows = film(&full);
    let writer = DlcWriter {
        scorer: "DLC_resnet50_octopusArmDec17shuffle1_200000".into(),
        individuals: vec![],
        bodyparts: (0..NODES.len()).map(|j| format!("arm{j}")).collect(),
    };
    let file = out.join("arm_dlc.csv");
    std::fs::write(&file, writer.csv(&rows))?;

    // Read and reconstruct, as `bendprop fit points arm_dlc.csv --format dlc --scale 2.5e-4
    // --k 1.65` does.
    let t1 = std::time::Instant::now();
    let data = read_dlc(&file, &DlcOptions::new(PixelScale::MetresPerPixel(SCALE)))?;
    let frames = data.to_fit_frames();
    let popts = fit::PointsOptions {
        gain: fit::Gain::Fixed(truth.initial.k),
        length: truth.rod.length,
        ..fit::PointsOptions::default()
    };
    let results = fit_io::fit_frames(&frames, &popts);
    let recon_s = t1.elapsed().as_secs_f64();
    fit_io::write_points_dir(&out.join("fit"), &frames, &results, &file)?;
    println!("{}: {}", file.display(), data.report());
    println!("read + reconstruct: {recon_s:.3} s");

    // The floor of the method: the same ten rod nodes without camera, noise or drop-outs.
    // What is left is the difference between fitting positions (points) and fitting
    // curvature (the projection), plus the rod's stretch (the fit takes the arc length L).
    let clean: Vec<fit_io::Frame> = full
        .snapshots
        .iter()
        .enumerate()
        .map(|(k, snap)| fit_io::Frame {
            t: snap.t,
            x: NODES.iter().map(|&n| snap.x[n]).collect(),
            y: NODES.iter().map(|&n| snap.y[n]).collect(),
            line: k + 1,
        })
        .collect();
    let clean_fit = fit_io::fit_frames(&clean, &popts);
    let (mut cmu, mut ceps) = (vec![], vec![]);
    for (f, r) in clean.iter().zip(&clean_fit) {
        if let Ok(p) = r {
            let (mf, ef, _) = state_at(&full, f.t);
            cmu.push(p.mu - mf);
            ceps.push(p.eps - ef);
        }
    }
    // The spline route (points -> smoothing spline -> curvature -> projection) on the clean
    // nodes: the projection's own definition, through ten points.
    let spline = fit::PointsOptions {
        method: fit::Method::Spline,
        ..popts
    };
    let (mut smu, mut seps) = (vec![], vec![]);
    for (f, r) in clean.iter().zip(fit_io::fit_frames(&clean, &spline)) {
        if let Ok(p) = r {
            let (mf, ef, _) = state_at(&full, f.t);
            smu.push(p.mu - mf);
            seps.push(p.eps - ef);
        }
    }
    let stretch = full
        .snapshots
        .iter()
        .map(|snap| {
            let l: f64 = (1..snap.x.len())
                .map(|i| (snap.x[i] - snap.x[i - 1]).hypot(snap.y[i] - snap.y[i - 1]))
                .sum();
            l / truth.rod.length - 1.0
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });

    // Per frame: reconstruction - truth (the full rod's projection), model - truth.
    let mut csv = String::from(
        "t,frame,mu,eps,residual_rms,mu_full,eps_full,mu_rom,eps_rom,mu_rom_hidden,eps_rom_hidden\n",
    );
    let mut target = String::from("t,mu,eps\n");
    let (mut dmu, mut deps, mut rmu, mut reps) = (vec![], vec![], vec![], vec![]);
    let (mut rec, mut tru, mut mdl) = (vec![], vec![], vec![]);
    let mut worst_t = 0.0f64;
    println!(
        "{:>6} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "frame", "t [s]", "mu [mm]", "full", "d [mm]", "eps [1/m]", "full", "d [1/m]"
    );
    for (f, (d, r)) in frames.iter().zip(data.frames.iter().zip(&results)) {
        let (mf, ef, dt) = state_at(&full, f.t);
        worst_t = worst_t.max(dt);
        let (mr, er, _) = state_at(&rom, f.t);
        let (mh, eh, _) = state_at(&rom_hidden, f.t);
        tru.push((f.t, mf, ef));
        mdl.push((f.t, mr, er));
        let Ok(p) = r else {
            println!("{:>6} {:>8.4}  no reconstruction", d.frame, f.t);
            continue;
        };
        dmu.push(p.mu - mf);
        deps.push(p.eps - ef);
        rmu.push(mr - mf);
        reps.push(er - ef);
        rec.push((f.t, p.mu, p.eps));
        println!(
            "{:>6} {:>8.4} {:>9.2} {:>9.2} {:>9.3} {:>9.2} {:>9.2} {:>9.2}",
            d.frame,
            f.t,
            1e3 * p.mu,
            1e3 * mf,
            1e3 * (p.mu - mf),
            p.eps,
            ef,
            p.eps - ef
        );
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            num(f.t),
            d.frame,
            num(p.mu),
            num(p.eps),
            num(p.residual_rms),
            num(mf),
            num(ef),
            num(mr),
            num(er),
            num(mh),
            num(eh)
        );
        let _ = writeln!(target, "{},{},{}", num(f.t), num(p.mu), num(p.eps));
    }
    std::fs::write(out.join("reconstruction.csv"), csv)?;
    std::fs::write(out.join("target.csv"), target)?;
    let mean_eps = tru.iter().map(|q| q.2).sum::<f64>() / tru.len() as f64;
    println!("largest |t_sample - t_frame| of the truth: {worst_t:.1e} s");
    println!(
        "reconstruction - full rod projection over {} frames: mu RMS {:.3} mm, max {:.3} mm; \
         eps RMS {:.3} 1/m, max {:.3} 1/m ({:.2} % of the mean eps {:.1} 1/m)",
        dmu.len(),
        1e3 * rms(&dmu),
        1e3 * max_abs(&dmu),
        rms(&deps),
        max_abs(&deps),
        100.0 * rms(&deps) / mean_eps,
        mean_eps
    );
    println!(
        "floor (the same nodes, no camera, noise or drop-outs) - projection over {} frames: mu \
         RMS {:.3} mm, max {:.3} mm; eps RMS {:.3} 1/m, max {:.3} 1/m; the arm's stretch \
         (polyline length / L - 1) in [{:.2} %, {:.2} %]",
        cmu.len(),
        1e3 * rms(&cmu),
        1e3 * max_abs(&cmu),
        rms(&ceps),
        max_abs(&ceps),
        100.0 * stretch.0,
        100.0 * stretch.1
    );
    println!(
        "spline route on the same clean nodes - projection over {} frames: mu RMS {:.3} mm, max \
         {:.3} mm; eps RMS {:.3} 1/m, max {:.3} 1/m",
        smu.len(),
        1e3 * rms(&smu),
        1e3 * max_abs(&smu),
        rms(&seps),
        max_abs(&seps)
    );
    println!(
        "ROM of the published case - full rod projection at the same frames: mu RMS {:.2} mm, \
         max {:.2} mm; eps RMS {:.2} 1/m, max {:.2} 1/m",
        1e3 * rms(&rmu),
        1e3 * max_abs(&rmu),
        rms(&reps),
        max_abs(&reps)
    );

    // Fitting the activation to the reconstruction, as `bendprop control track --target
    // target.csv --scenario experiment-case-2 --knots 5 --max-iter 20` does, on the published case (the
    // model a researcher has; the hidden parameters are what the film came from).
    let fitted_rom = track_step(out, &truth, &model, &full, &rom, &rom_hidden, &rec)?;

    // The figure: four kept frames spread over the film.
    let n = data.frames.len();
    let shown: Vec<usize> = (0..4).map(|i| (i * (n - 1)) / 3).collect();
    let mut fig_frames = Vec::new();
    for &i in &shown {
        let (d, r) = (&data.frames[i], &results[i]);
        let Ok(p) = r else { continue };
        let snap = &full.snapshots[d.frame];
        fig_frames.push(FieldFrame {
            t: d.t,
            points: d.x.iter().copied().zip(d.y.iter().copied()).collect(),
            reconstruction: p.x.iter().copied().zip(p.y.iter().copied()).collect(),
            truth: snap
                .x
                .iter()
                .zip(&snap.y)
                .map(|(&x, &y)| to_camera_m(x, y))
                .collect(),
        });
    }
    let fig = FieldFig {
        title: format!(
            "Section V pipeline: DeepLabCut film of {} (30 fps, {} px noise, camera turned 20 deg) -> (mu, eps)",
            truth.name, NOISE_PX
        ),
        frames: fig_frames,
        reconstructed: rec,
        truth: tru,
        truth_label: "the filmed arm's own projection (full rod, hidden parameters)".into(),
        model: mdl,
        model_label: format!("model: ROM of {} (published parameters)", model.name),
        fitted: fitted_rom,
        fitted_label: format!(
            "fitted: ROM of {} with the activation fitted to the crosses (pwl, {KNOTS} knots)",
            model.name
        ),
    };
    write_figure(&out.join("field_data.svg"), &fig, false)?;
    println!("written to {}", out.display());
    Ok(())
}

/// (t [s], mu [m], eps [1/m]).
type Row = (f64, f64, f64);

/// RMS of (run - reference) of mu [m] and eps [1/m] at the reference rows (t, mu, eps).
fn rms_against(run: &ModelRun, reference: &[Row]) -> (f64, f64, f64, f64) {
    let t: Vec<f64> = reference.iter().map(|q| q.0).collect();
    let (mu, eps) = at_times(run, &t);
    let dmu: Vec<f64> = mu.iter().zip(reference).map(|(m, q)| m - q.1).collect();
    let deps: Vec<f64> = eps.iter().zip(reference).map(|(e, q)| e - q.2).collect();
    (rms(&dmu), max_abs(&dmu), rms(&deps), max_abs(&deps))
}

/// Step 5: `control::track` on the published case against `target.csv`, the fitted controls
/// in both models, the comparison table, `track/` and `track.csv`. Returns the fitted ROM's
/// (t, mu, eps) at the frame times, for the figure.
fn track_step(
    out: &Path,
    truth: &Scenario,
    model: &Scenario,
    full: &ModelRun,
    rom: &ModelRun,
    rom_hidden: &ModelRun,
    rec: &[Row],
) -> Result<Vec<Row>, Box<dyn Error>> {
    let t_end = model.t_end;
    let target = Target::read(&out.join("target.csv"), t_end)?;
    // The same request path as `bendprop control track --knots KNOTS --max-iter MAX_ITER`
    // (and `bendprop.control.track`): start from the scenario's wave, fit with the ROM, run
    // the result in both models, build summary.json.
    let req = TrackRequest {
        knots: KNOTS,
        rtol: TRACK_RTOL,
        max_iter: MAX_ITER,
        ..TrackRequest::default()
    };
    println!(
        "control track on {} (published parameters): pwl, {KNOTS} knots, at most {MAX_ITER} \
         iterations, rtol {TRACK_RTOL:e}, {} target rows, starting from the published wave",
        model.name,
        target.t.len()
    );
    let st = track_scenario(model, &target, &req, None, &mut |r| {
        println!(
            "  iteration {:>3}  objective {:.6e}  projected gradient {:.3e}  step {:.3e}",
            r.iteration, r.objective, r.gradient_norm, r.step
        );
    })?;
    let (res, runs) = (&st.result, &st.runs);
    println!(
        "control track: {} after {} iterations ({}), objective {:.6e}, {:.1} s; fitted controls \
         in the ROM ({} to t = {:.3} s) and the full rod ({} to t = {:.3} s)",
        if res.lm.converged {
            "converged"
        } else {
            "NOT converged"
        },
        res.lm.iterations,
        res.lm.reason,
        res.lm.objective,
        res.wall_seconds,
        runs.rom.stop.id(),
        runs.rom.t_reached,
        runs.full.stop.id(),
        runs.full.t_reached,
    );
    let dir = out.join("track");
    std::fs::create_dir_all(&dir)?;
    st.write(&dir, WriteOptions::default())?;

    // The controls: fitted, hidden (the film's), published (the model's starting point).
    let wave = |sc: &Scenario| sc.activation.clone().ok_or("a scenario without activation");
    let (fit_w, hid_w, pub_w) = (res.controls.wave()?, wave(truth)?, wave(model)?);
    let ab = |w: &bendprop::drag_muscle::StiffeningWave, t: f64| {
        (w.alpha.eval(t), w.beta.eval(t).clamp(0.0, 1.0))
    };
    println!(
        "{:>8} {:>12} {:>12} {:>12} {:>9} {:>9} {:>9}",
        "knot t", "alpha fit", "hidden", "published", "beta fit", "hidden", "published"
    );
    for &t in &res.controls.breakpoints() {
        let (af, bf) = ab(&fit_w, t);
        let (ah, bh) = ab(&hid_w, t);
        let (ap, bp) = ab(&pub_w, t);
        println!("{t:>8.4} {af:>12.4} {ah:>12.4} {ap:>12.4} {bf:>9.3} {bh:>9.3} {bp:>9.3}");
    }
    let knots = res.controls.breakpoints();
    let speeds: Vec<String> = knots
        .windows(2)
        .map(|w| {
            let v = (ab(&fit_w, w[1]).0 - ab(&fit_w, w[0]).0) / (w[1] - w[0]);
            format!("{v:.4}")
        })
        .collect();
    println!(
        "fitted front speed per knot interval [m/s]: {} (hidden 0.18, published 0.16); mean \
         over [0, {t_end}] s: {:.4} m/s",
        speeds.join(", "),
        (ab(&fit_w, t_end).0 - ab(&fit_w, 0.0).0) / t_end
    );

    // The fitted runs at every frame time, and the controls there.
    let frame_t: Vec<f64> = truth.snapshot_times.clone();
    let (mu_r, eps_r) = at_times(&runs.rom, &frame_t);
    let (mu_f, eps_f) = at_times(&runs.full, &frame_t);
    let mut csv = String::from(
        "t,alpha,beta,alpha_hidden,beta_hidden,alpha_published,beta_published,mu_rom_fit,eps_rom_fit,mu_full_fit,eps_full_fit\n",
    );
    for (k, &t) in frame_t.iter().enumerate() {
        let (af, bf) = ab(&fit_w, t);
        let (ah, bh) = ab(&hid_w, t);
        let (ap, bp) = ab(&pub_w, t);
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            num(t),
            num(af),
            num(bf),
            num(ah),
            num(bh),
            num(ap),
            num(bp),
            num(mu_r[k]),
            num(eps_r[k]),
            num(mu_f[k]),
            num(eps_f[k])
        );
    }
    std::fs::write(out.join("track.csv"), csv)?;

    // Tracking errors over the kept frames: against the reconstruction (the target) and
    // against the filmed arm's own projection (the truth).
    let truth_rows: Vec<Row> = rec
        .iter()
        .map(|q| {
            let (m, e, _) = state_at(full, q.0);
            (q.0, m, e)
        })
        .collect();
    let col = |i: usize| -> Vec<f64> { (0..target.t.len()).map(|k| res.eval.y_at(k, i)).collect() };
    let (rm, re) = tracking_rms(&target, &col(0), &col(1));
    println!(
        "fitted ROM inside the optimiser (rtol {TRACK_RTOL:e}) - reconstruction: mu RMS {:.3} \
         mm, eps RMS {:.3} 1/m",
        1e3 * rm,
        re
    );
    println!(
        "{:<58} {:>21} {:>43}",
        "tracking error over the kept frames", "- reconstruction", "- filmed arm's projection"
    );
    println!(
        "{:<58} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "", "mu [mm]", "eps [1/m]", "mu [mm]", "max", "eps [1/m]", "max"
    );
    let full_pub = run_full(model, &RunOptions::default())?;
    let rows: [(&str, &ModelRun); 5] = [
        ("ROM, published case (0.16 t, 1.0)", rom),
        ("full rod, published case (0.16 t, 1.0)", &full_pub),
        ("ROM, hidden parameters and wave (0.18 t, 1.0)", rom_hidden),
        ("ROM, published parameters, fitted activation", &runs.rom),
        (
            "full rod, published parameters, fitted activation",
            &runs.full,
        ),
    ];
    for (name, run) in rows {
        let (a, _, b, _) = rms_against(run, rec);
        let (c, cm, d, dm) = rms_against(run, &truth_rows);
        println!(
            "{name:<58} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3}",
            1e3 * a,
            b,
            1e3 * c,
            1e3 * cm,
            d,
            dm
        );
    }
    Ok(frame_t
        .iter()
        .zip(mu_r.iter().zip(&eps_r))
        .map(|(&t, (&m, &e))| (t, m, e))
        .collect())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("out/field-data"), PathBuf::from);
    run(&out)
}
