//! One right-hand side of the ROM on the paper's bend-propagation state at t = 0.5 s: the
//! Euler-Lagrange form through the fused kernel (`bend_rom::kernel`) with the default
//! quadrature (16 x 8 nodes), the same on the portable baseline instruction set (to show what
//! the vector path gains), 16 x 10 nodes, the 64 x 10 rule of the numpy peer, and the
//! Hamiltonian form (two-pass reference path). Beside them, what one output sample costs on the
//! default rule: the configuration-only sweep (`sample_configuration`), the full sweep it
//! replaced (`lagrange_sample`), and the peak curvature by closed form and by search.
//!
//! Peer (issue 4): an accurate numpy/scipy implementation, 64 panels x 10 nodes, ~430 us per
//! right-hand side on this machine.

use bend_rom::simulate::build_system;
use bend_rom::{EquationForm, QuadratureConfig, RomConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use rod_core::ansatz::Lorentzian;
use rod_core::integrate::OdeSystem;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for (label, panels, order, form, simd) in [
        ("el_16x8", 16, 8, EquationForm::EulerLagrange, true),
        (
            "el_16x8_portable",
            16,
            8,
            EquationForm::EulerLagrange,
            false,
        ),
        ("el_16x10", 16, 10, EquationForm::EulerLagrange, true),
        ("el_64x10", 64, 10, EquationForm::EulerLagrange, true),
        ("hamiltonian_16x8", 16, 8, EquationForm::Hamiltonian, true),
    ] {
        let mut cfg = RomConfig::paper_bend_propagation();
        cfg.quadrature = QuadratureConfig { panels, order };
        cfg.form = form;
        let (mut sys, mut y) = build_system(Lorentzian::new(1.2).unwrap(), &cfg).unwrap();
        sys.model_mut().set_simd(simd);
        // A moving state: mu = 0.118 m, eps = 56.6 1/m (the paper run near t = 0.5 s).
        y[0] = 0.118;
        y[1] = 56.6;
        y[2] = 0.05;
        y[3] = -20.0;
        let mut dy = vec![0.0; y.len()];
        c.bench_function(&format!("rom_rhs/{label}"), |b| {
            b.iter(|| {
                sys.rhs(black_box(0.5), black_box(&y), &mut dy);
                black_box(dy[3])
            })
        });
    }
}

fn bench_sample(c: &mut Criterion) {
    let cfg = RomConfig::paper_bend_propagation();
    let (mut sys, _) = build_system(Lorentzian::new(1.2).unwrap(), &cfg).unwrap();
    let (q, qd) = ([0.118, 56.6], [0.05, -20.0]);
    c.bench_function("rom_sample/configuration_16x8", |b| {
        b.iter(|| black_box(sys.model_mut().sample_configuration(0.5, black_box(&q))))
    });
    c.bench_function("rom_sample/full_sweep_16x8", |b| {
        b.iter(|| black_box(sys.model_mut().lagrange_sample(0.5, black_box(&q), &qd)))
    });
    let m = sys.model();
    c.bench_function("rom_sample/peak_closed_form", |b| {
        b.iter(|| black_box(m.peak_curvature(black_box(&q))))
    });
    c.bench_function("rom_sample/peak_search", |b| {
        b.iter(|| black_box(m.peak_curvature_search(black_box(&q))))
    });
}

criterion_group!(benches, bench, bench_sample);
criterion_main!(benches);
