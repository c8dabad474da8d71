//! Regression pin: `Dopri5` and `Rk4` reproduce, bit for bit, the results of the implementation
//! they had before the stepping-solver rewrite (issue 12). The ROM's control map is compared
//! bit for bit downstream, so the operation order of the stage sums, the error norm and the
//! step controller must not change.
//!
//! The constants below were computed by running this very file against the old
//! implementation (commit 0e5e86b, before `integrate::solver` existed) with
//! `BITPIN_PRINT=1 cargo test -p rod-core --test integrate_bitpin -- --nocapture`, which
//! prints them instead of asserting. They are a regression pin, not hand-tuned values: never
//! edit them to make a test pass.
//!
//! Each case pins the counts (steps, rejected, rhs evaluations), the stop, the exact bits of
//! the final time and state, of one sample in the middle of the run, and an FNV-1a hash of the
//! bits of every sample the observer received (times and states, in order).

use rod_core::integrate::test_models::{
    BlowUp, DampedOscillator, FallingBody, HarmonicOscillator, Pendulum, TestModel,
};
use rod_core::integrate::{Dopri5, Dopri5Options, OdeReport, OdeStepper, OdeStop, OdeSystem, Rk4};
use std::ops::ControlFlow;

/// Van der Pol with mu = 10 (stiff-ish: dopri5 is stability-limited on the slow branches, so
/// the controller rejects steps all along), written here so that the pin does not depend on
/// any test model added later.
struct StiffVdp;

impl OdeSystem for StiffVdp {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = 10.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
}

/// A damped oscillator with its position stored in units of c, so abs_tol_scale matters.
struct Scaled {
    c: f64,
}

impl OdeSystem for Scaled {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let x = y[0] / self.c;
        dy[0] = self.c * y[1];
        dy[1] = -x - 0.3 * y[1];
    }
    fn abs_tol_scale(&self, i: usize) -> f64 {
        if i == 0 {
            self.c
        } else {
            1.0
        }
    }
}

/// The oscillator with the event g = q.
struct OscEvent(HarmonicOscillator);

impl OdeSystem for OscEvent {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy);
    }
    fn n_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
}

/// A right-hand side that turns NaN after t = 0.5.
struct NanAfter;

impl OdeSystem for NanAfter {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = if t > 0.5 { f64::NAN } else { 1.0 };
    }
}

/// What a case pins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Pin {
    steps: usize,
    rejected: usize,
    rhs_evals: usize,
    /// A short code of the stop: 0 completed, 1 event, 2 floor, 3 non-finite, 4 max steps.
    stop: u8,
    t_reached: u64,
    y: [u64; 2],
    n_samples: usize,
    mid_t: u64,
    mid_y: [u64; 2],
    hash: u64,
}

fn fnv(hash: &mut u64, bits: u64) {
    for b in bits.to_le_bytes() {
        *hash ^= u64::from(b);
        *hash = hash.wrapping_mul(0x100_0000_01b3);
    }
}

fn stop_code(s: OdeStop) -> u8 {
    match s {
        OdeStop::Completed => 0,
        OdeStop::Event { .. } => 1,
        OdeStop::StepSizeFloor { .. } => 2,
        OdeStop::NonFinite => 3,
        OdeStop::MaxSteps => 4,
        _ => 9,
    }
}

fn run<St: OdeStepper, S: OdeSystem>(
    st: &St,
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_out: f64,
) -> Pin {
    let mut samples: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut obs = |t: f64, y: &[f64]| {
        samples.push((t, y.to_vec()));
        ControlFlow::Continue(())
    };
    let rep: OdeReport = st.integrate(sys, t0, y0, t_end, dt_out, &mut obs);
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for (t, y) in &samples {
        fnv(&mut hash, t.to_bits());
        for v in y {
            fnv(&mut hash, v.to_bits());
        }
    }
    let two = |y: &[f64]| [y[0].to_bits(), y.get(1).map_or(0, |v| v.to_bits())];
    let mid = &samples[samples.len() / 2];
    Pin {
        steps: rep.steps,
        rejected: rep.rejected,
        rhs_evals: rep.rhs_evals,
        stop: stop_code(rep.stop),
        t_reached: rep.t_reached.to_bits(),
        y: two(&rep.y),
        n_samples: samples.len(),
        mid_t: mid.0.to_bits(),
        mid_y: two(&mid.1),
        hash,
    }
}

fn dopri5(rtol: f64, atol: f64) -> Dopri5 {
    Dopri5::new(rtol, atol).unwrap()
}

/// Every pinned case, by name.
fn cases() -> Vec<(&'static str, Pin)> {
    let mut v = Vec::new();
    let mut pend = Pendulum::new(2.0, 1.2, 0.5).unwrap();
    let tp = pend.period();
    let y0 = pend.initial_state();
    let mut osc = HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap();
    let to = osc.period();
    let yo = osc.initial_state();
    let mut damped = DampedOscillator::new(1.3, 0.3, 1.0, 0.4).unwrap();
    let yd = damped.initial_state();
    v.push((
        "dopri5 pendulum 10 T rtol 1e-6",
        run(
            &dopri5(1e-6, 1e-9),
            &mut pend,
            0.0,
            &y0,
            10.0 * tp,
            tp / 7.0,
        ),
    ));
    v.push((
        "dopri5 pendulum 10 T rtol 1e-10",
        run(&dopri5(1e-10, 1e-13), &mut pend, 0.0, &y0, 10.0 * tp, 0.01),
    ));
    v.push((
        "dopri5 oscillator 5 T rtol 1e-8 from t0 = 0.3",
        run(
            &dopri5(1e-8, 1e-11),
            &mut osc,
            0.3,
            &yo,
            0.3 + 5.0 * to,
            0.0173,
        ),
    ));
    v.push((
        "dopri5 damped oscillator default",
        run(&Dopri5::default(), &mut damped, 0.0, &yd, 20.0, 0.1),
    ));
    v.push((
        "dopri5 stiff van der pol mu 10 rtol 1e-6",
        run(
            &dopri5(1e-6, 1e-6),
            &mut StiffVdp,
            0.0,
            &[2.0, 0.0],
            30.0,
            0.05,
        ),
    ));
    v.push((
        "dopri5 scaled component c 1e-3",
        run(
            &dopri5(1e-6, 1e-6),
            &mut Scaled { c: 1e-3 },
            0.0,
            &[0.0, 1.0],
            20.0,
            0.5,
        ),
    ));
    let h_init = Dopri5::with_options(Dopri5Options {
        h_init: Some(1.0),
        h_max: 0.7,
        ..Dopri5Options::default()
    })
    .unwrap();
    v.push((
        "dopri5 h_init 1 h_max 0.7 oscillator",
        run(&h_init, &mut osc, 0.0, &yo, 30.0, 0.5),
    ));
    let fixed = Dopri5::with_options(Dopri5Options {
        rtol: 1e3,
        atol: 1e3,
        h_init: Some(to / 40.0),
        h_max: to / 40.0,
        ..Dopri5Options::default()
    })
    .unwrap();
    v.push((
        "dopri5 fixed step T/40 oscillator",
        run(&fixed, &mut osc, 0.0, &yo, 2.0 * to, 0.0173),
    ));
    v.push((
        "dopri5 event oscillator q = 0",
        run(
            &dopri5(1e-11, 1e-14),
            &mut OscEvent(HarmonicOscillator::new(1.3, 1.0, 0.0).unwrap()),
            0.0,
            &[1.0, 0.0],
            10.0,
            0.1,
        ),
    ));
    v.push((
        "dopri5 event falling body",
        run(
            &Dopri5::default(),
            &mut FallingBody::new(9.81).unwrap(),
            0.0,
            &[2.0, 3.0],
            10.0,
            0.05,
        ),
    ));
    v.push((
        "dopri5 blow-up step-size floor",
        run(&dopri5(1e-8, 1e-10), &mut BlowUp, 0.0, &[1.0], 2.0, 0.25),
    ));
    v.push((
        "dopri5 non-finite rhs",
        run(&Dopri5::default(), &mut NanAfter, 0.0, &[0.0], 1.0, 0.1),
    ));
    let budget = Dopri5::with_options(Dopri5Options {
        max_steps: 10,
        ..Dopri5Options::default()
    })
    .unwrap();
    v.push((
        "dopri5 max steps",
        run(&budget, &mut osc, 0.0, &[1.0, 0.0], 1000.0, 1.0),
    ));
    v.push((
        "rk4 pendulum 10 T dt T/100",
        run(
            &Rk4::new(tp / 100.0).unwrap(),
            &mut pend,
            0.0,
            &y0,
            10.0 * tp,
            tp / 7.0,
        ),
    ));
    v.push((
        "rk4 oscillator dt 0.07 from t0 = 0.5",
        run(&Rk4::new(0.07).unwrap(), &mut osc, 0.5, &yo, 1.55, 0.1),
    ));
    v.push((
        "rk4 stiff van der pol mu 10 dt 1e-3",
        run(
            &Rk4::new(1e-3).unwrap(),
            &mut StiffVdp,
            0.0,
            &[2.0, 0.0],
            30.0,
            0.05,
        ),
    ));
    v.push((
        "rk4 event falling body",
        run(
            &Rk4::new(0.1).unwrap(),
            &mut FallingBody::new(9.81).unwrap(),
            0.0,
            &[2.0, 3.0],
            10.0,
            0.05,
        ),
    ));
    v.push((
        "rk4 event oscillator q = 0",
        run(
            &Rk4::new(0.01).unwrap(),
            &mut OscEvent(HarmonicOscillator::new(1.3, 1.0, 0.0).unwrap()),
            0.0,
            &[1.0, 0.0],
            10.0,
            0.1,
        ),
    ));
    v.push((
        "rk4 blow-up non-finite",
        run(&Rk4::new(0.01).unwrap(), &mut BlowUp, 0.0, &[1.0], 2.0, 0.1),
    ));
    v
}

/// The pins, computed with the implementation before issue 12 (see the module docs).
const PINS: &[(&str, Pin)] = &[
    (
        "dopri5 pendulum 10 T rtol 1e-6",
        Pin {
            steps: 292,
            rejected: 78,
            rhs_evals: 2222,
            stop: 0,
            t_reached: 0x4041589664e267a9,
            y: [0x3ff3333b84116344, 0x3fdffd6bea0e3962],
            n_samples: 71,
            mid_t: 0x4031589664e267a9,
            mid_y: [0x3ff33332745b14d8, 0x3fdfff50ef6accc0],
            hash: 0x6953edd83a021f26,
        },
    ),
    (
        "dopri5 pendulum 10 T rtol 1e-10",
        Pin {
            steps: 1853,
            rejected: 37,
            rhs_evals: 11342,
            stop: 0,
            t_reached: 0x4041589664e267a9,
            y: [0x3ff33333336ed8e7, 0x3fdfffffeb1067f0],
            n_samples: 3471,
            mid_t: 0x403159999999999a,
            mid_y: [0x3ff33b2e432f2e48, 0x3fdf0e516c8aa6cf],
            hash: 0xf33f90619a5c2a85,
        },
    ),
    (
        "dopri5 oscillator 5 T rtol 1e-8 from t0 = 0.3",
        Pin {
            steps: 419,
            rejected: 19,
            rhs_evals: 2630,
            stop: 0,
            t_reached: 0x4038775227abe477,
            y: [0x3feffffff19b9580, 0x3fd9999987f860f7],
            n_samples: 1398,
            mid_t: 0x4028c90ff9724745,
            mid_y: [0xbff00f7d68de4f46, 0xbfd88ddb0dec78fd],
            hash: 0xf1f9e88087b29709,
        },
    ),
    (
        "dopri5 damped oscillator default",
        Pin {
            steps: 133,
            rejected: 6,
            rhs_evals: 836,
            stop: 0,
            t_reached: 0x4034000000000000,
            y: [0x3faa8ad339ce6b1c, 0xbf9c7d5166ce8b69],
            n_samples: 201,
            mid_t: 0x4024000000000000,
            mid_y: [0x3fcefeb187231896, 0xbf934ad17d192b93],
            hash: 0xade18883f5904253,
        },
    ),
    (
        "dopri5 stiff van der pol mu 10 rtol 1e-6",
        Pin {
            steps: 387,
            rejected: 29,
            rhs_evals: 2498,
            stop: 0,
            t_reached: 0x403e000000000000,
            y: [0xbffe816398c60a9b, 0x3fb279f7f2871e42],
            n_samples: 601,
            mid_t: 0x402e000000000000,
            mid_y: [0xbff8dcc5389026c2, 0x3fbbcd63a08a8e7a],
            hash: 0xbe1f711da369e8c5,
        },
    ),
    (
        "dopri5 scaled component c 1e-3",
        Pin {
            steps: 65,
            rejected: 0,
            rhs_evals: 392,
            stop: 0,
            t_reached: 0x4034000000000000,
            y: [0x3f05121c0e76d92d, 0x3f988b0d1101df8b],
            n_samples: 41,
            mid_t: 0x4024000000000000,
            mid_y: [0xbf1a5fedc36cae2e, 0xbfc7a22f8f14709f],
            hash: 0x9628195db0477d4a,
        },
    ),
    (
        "dopri5 h_init 1 h_max 0.7 oscillator",
        Pin {
            steps: 200,
            rejected: 26,
            rhs_evals: 1357,
            stop: 0,
            t_reached: 0x403e000000000000,
            y: [0x3fe205abe3fd715a, 0xbff25723382ec736],
            n_samples: 61,
            mid_t: 0x402e000000000000,
            mid_y: [0x3fef6da242a6c0b3, 0xbfde020fd3a04368],
            hash: 0x07d6bfe0b30e5508,
        },
    ),
    (
        "dopri5 fixed step T/40 oscillator",
        Pin {
            steps: 80,
            rejected: 0,
            rhs_evals: 481,
            stop: 0,
            t_reached: 0x402355377be5ac88,
            y: [0x3fefffff607fd2b2, 0x3fd99998918619fa],
            n_samples: 560,
            mid_t: 0x4013604189374bc6,
            mid_y: [0x3ff0114267e0690a, 0x3fd86e765d6450c4],
            hash: 0x4e38728fa71744c9,
        },
    ),
    (
        "dopri5 event oscillator q = 0",
        Pin {
            steps: 88,
            rejected: 0,
            rhs_evals: 530,
            stop: 1,
            t_reached: 0x3ff355377be5ab69,
            y: [0xbc9ca00000000000, 0xbff4ccccccccad66],
            n_samples: 14,
            mid_t: 0x3fe6666666666667,
            mid_y: [0x3fe3a3ce204383e5, 0xbff06bf3134a5c3d],
            hash: 0x102776aece327d95,
        },
    ),
    (
        "dopri5 event falling body",
        Pin {
            steps: 3,
            rejected: 0,
            rhs_evals: 20,
            stop: 1,
            t_reached: 0x3ff038939e3cc8c8,
            y: [0xbcd8000000000000, 0xc01bc831b6a3274f],
            n_samples: 22,
            mid_t: 0x3fe199999999999a,
            mid_y: [0x40015474538ef34c, 0xc00329fbe76c8b46],
            hash: 0x5114b5bb1b203aff,
        },
    ),
    (
        "dopri5 blow-up step-size floor",
        Pin {
            steps: 411,
            rejected: 0,
            rhs_evals: 2468,
            stop: 2,
            t_reached: 0x3ff0000000229e2d,
            y: [0x422ba7a05a4e68e1, 0x0000000000000000],
            n_samples: 6,
            mid_t: 0x3fe8000000000000,
            mid_y: [0x401000000059e62b, 0x0000000000000000],
            hash: 0xae305d2617d7d707,
        },
    ),
    (
        "dopri5 non-finite rhs",
        Pin {
            steps: 37,
            rejected: 42,
            rhs_evals: 476,
            stop: 3,
            t_reached: 0x3fdfffffffffb286,
            y: [0x3fdfffffffffb284, 0x0000000000000000],
            n_samples: 6,
            mid_t: 0x3fd3333333333334,
            mid_y: [0x3fd3333333333333, 0x0000000000000000],
            hash: 0xe83e46e5edf4f506,
        },
    ),
    (
        "dopri5 max steps",
        Pin {
            steps: 10,
            rejected: 0,
            rhs_evals: 62,
            stop: 4,
            t_reached: 0x3fed85c57d334a44,
            y: [0x3fd73abdd7db15cc, 0xbff361ac36dcb3e4],
            n_samples: 2,
            mid_t: 0x3fed85c57d334a44,
            mid_y: [0x3fd73abdd7db15cc, 0xbff361ac36dcb3e4],
            hash: 0x60da925476bbcc66,
        },
    ),
    (
        "rk4 pendulum 10 T dt T/100",
        Pin {
            steps: 1000,
            rejected: 0,
            rhs_evals: 4001,
            stop: 0,
            t_reached: 0x4041589664e267a9,
            y: [0x3ff333317d929fdd, 0x3fe0000e4ee2c240],
            n_samples: 71,
            mid_t: 0x4031589664e267a9,
            mid_y: [0x3ff3333213364dd2, 0x3fe0000b2f026b16],
            hash: 0x6ac4f5a1906c56d7,
        },
    ),
    (
        "rk4 oscillator dt 0.07 from t0 = 0.5",
        Pin {
            steps: 15,
            rejected: 0,
            rhs_evals: 61,
            stop: 0,
            t_reached: 0x3ff8cccccccccccd,
            y: [0x3fe02d70e1716e09, 0xbff30da28f8049fa],
            n_samples: 12,
            mid_t: 0x3ff199999999999a,
            mid_y: [0x3fedac80370f98fb, 0xbfe4281e18db6c09],
            hash: 0xd0878684c4cee705,
        },
    ),
    (
        "rk4 stiff van der pol mu 10 dt 1e-3",
        Pin {
            steps: 30000,
            rejected: 0,
            rhs_evals: 120001,
            stop: 0,
            t_reached: 0x403e000000000000,
            y: [0xbffe81640821fb7d, 0x3fb279f471021a13],
            n_samples: 601,
            mid_t: 0x402e000000000000,
            mid_y: [0xbff8dcc584d858de, 0x3fbbcd679498e629],
            hash: 0xeb5ddb5cf6af9313,
        },
    ),
    (
        "rk4 event falling body",
        Pin {
            steps: 11,
            rejected: 0,
            rhs_evals: 45,
            stop: 1,
            t_reached: 0x3ff038939e3cc8c8,
            y: [0xbcda800000000000, 0xc01bc831b6a3274c],
            n_samples: 22,
            mid_t: 0x3fe199999999999a,
            mid_y: [0x40015474538ef34c, 0xc00329fbe76c8b45],
            hash: 0x436d5096af3749fd,
        },
    ),
    (
        "rk4 event oscillator q = 0",
        Pin {
            steps: 121,
            rejected: 0,
            rhs_evals: 485,
            stop: 1,
            t_reached: 0x3ff355377bf9724e,
            y: [0x3c91e00000000000, 0xbff4ccccccca54c0],
            n_samples: 14,
            mid_t: 0x3fe6666666666667,
            mid_y: [0x3fe3a3ce205aeecb, 0xbff06bf3133e59de],
            hash: 0x25c77f868afda95e,
        },
    ),
    (
        "rk4 blow-up non-finite",
        Pin {
            steps: 101,
            rejected: 0,
            rhs_evals: 409,
            stop: 3,
            t_reached: 0x3ff028f5c28f5c29,
            y: [0x42a25f6bfcb1ac39, 0x0000000000000000],
            n_samples: 12,
            mid_t: 0x3fe3333333333334,
            mid_y: [0x4003fffffe4c3ee5, 0x0000000000000000],
            hash: 0x816f2a674ec1358d,
        },
    ),
];

#[test]
fn dopri5_and_rk4_reproduce_the_pinned_bits() {
    let got = cases();
    if std::env::var_os("BITPIN_PRINT").is_some() {
        println!("const PINS: &[(&str, Pin)] = &[");
        for (name, p) in &got {
            println!("    (\n        {name:?},\n        Pin {{");
            println!(
                "            steps: {},\n            rejected: {},\n            rhs_evals: {},\n            stop: {},",
                p.steps, p.rejected, p.rhs_evals, p.stop
            );
            println!("            t_reached: {:#018x},", p.t_reached);
            println!("            y: [{:#018x}, {:#018x}],", p.y[0], p.y[1]);
            println!("            n_samples: {},", p.n_samples);
            println!("            mid_t: {:#018x},", p.mid_t);
            println!(
                "            mid_y: [{:#018x}, {:#018x}],",
                p.mid_y[0], p.mid_y[1]
            );
            println!("            hash: {:#018x},", p.hash);
            println!("        }},\n    ),");
        }
        println!("];");
        return;
    }
    assert_eq!(got.len(), PINS.len(), "every case is pinned");
    for ((name, p), (pname, pin)) in got.iter().zip(PINS) {
        assert_eq!(name, pname);
        assert_eq!(
            p, pin,
            "{name}: bits differ from the pre-issue-12 implementation"
        );
    }
}
