"""Speed of the bindings (not run by CI; numbers in docs/python.md).

1. project of 10,000 profiles x 100 samples (Lorentzian profiles with 1 % noise), vectorised
   over all cores, best of `--repeat`.
2. Call overhead: the same run from Python (`bendprop.simulate`, the whole call: scenario,
   run, numpy arrays, summary) and from Rust (the `bendprop simulate` process: its wall time
   less `output_seconds` of its summary.json, i.e. the same library call `scenario::run` plus
   process start-up), interleaved pair by pair; medians.

    python python/bench/bench_overhead.py [--repeat 7] [--bendprop PATH]
"""

import argparse
import json
import subprocess
import tempfile
import time

import numpy as np

import bendprop

ap = argparse.ArgumentParser()
ap.add_argument("--repeat", type=int, default=7)
ap.add_argument("--bendprop", default="target/release/bendprop")
a = ap.parse_args()

rng = np.random.default_rng(1)
s = np.linspace(0, 0.2, 100)
m = 10_000
mu = rng.uniform(0.03, 0.17, m)
eps = rng.uniform(30, 120, m)
kappa = 1.2 * eps[:, None] / (1 + (eps[:, None] * (s[None, :] - mu[:, None])) ** 2)
kappa *= 1 + 0.01 * rng.standard_normal(kappa.shape)
best, cpu = np.inf, np.inf
for _ in range(a.repeat):
    t0, c0 = time.perf_counter(), time.process_time()
    f = bendprop.project(s, kappa)
    best = min(best, time.perf_counter() - t0)
    cpu = min(cpu, time.process_time() - c0)
ok = np.isfinite(f["mu"]).sum()
print(
    f"project 10,000 x 100: best wall {1e3 * best:.1f} ms, CPU {1e3 * cpu:.1f} ms (all threads; "
    f"/2 = {0.5e3 * cpu:.1f} ms on 2 idle cores) ({ok} fitted, max |mu err| {np.nanmax(np.abs(f['mu'] - mu)):.2e} m)"
)

tmp = tempfile.mkdtemp()
for model, t_end in (("rom", 1.25), ("full", 0.25)):
    py, rs = [], []
    for i in range(a.repeat):
        t0 = time.perf_counter()
        r = bendprop.simulate("bend-propagation", model, t_end=t_end)
        py.append(time.perf_counter() - t0)
        out = f"{tmp}/{model}{i}"
        t0 = time.perf_counter()
        subprocess.run(
            [a.bendprop, "simulate", "--model", model, "--scenario", "bend-propagation", "--t-end", str(t_end), "--out", out],
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - t0
        rs.append(wall - json.load(open(f"{out}/summary.json"))["output_seconds"])
    p, q = float(np.median(py)), float(np.median(rs))
    print(f"{model} ({t_end} s): Python {1e3 * p:.1f} ms, Rust (CLI less output) {1e3 * q:.1f} ms: ratio {p / q:.3f} (median of {a.repeat})")
