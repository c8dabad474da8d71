"""bendprop from Python: both models on the paper's bend propagation, the comparison, a
projection of the full rod's curvature, a small control map, and figures where matplotlib is
installed.

    pip install ./python          # once (needs the Rust toolchain)
    python examples/python/quickstart.py [OUT_DIR]
"""

import sys
import time
from pathlib import Path

import numpy as np

import bendprop

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/python-quickstart")
out.mkdir(parents=True, exist_ok=True)

sc = bendprop.Scenario.builtin("bend-propagation")
print(sc)

# Both models (the full rod is projected onto (mu, eps) at every 1 ms sample).
t0 = time.perf_counter()
c = bendprop.compare(sc)
print(f"compare: {time.perf_counter() - t0:.2f} s wall")
for run in (c.rom, c.full):
    st = run.states
    print(
        f"  {run.model:4}: {run.stop_reason} at t = {run.t_reached:.3f} s, "
        f"{run.summary['steps']} steps, {run.summary['wall_seconds']:.3f} s integration, "
        f"max peak kappa {run.summary['max_peak_kappa']:.1f} 1/m, "
        f"eps(end) {st['eps'][-1]:.1f} 1/m"
    )
print(f"  ROM vs full: mu RMS {1e3 * c.diff['mu_rms']:.2f} mm, eps RMS {c.diff['eps_rms']:.2f} 1/m")

# Any parameter from Python: another damping law, a stiffer wave.
edited = sc.replace(damping={"preset": "elastica-octopus"}, activation={"beta": {"kind": "constant", "value": 0.8}})
rom2 = bendprop.simulate(edited, "rom")
print(f"edited ROM: min eps {np.nanmin(rom2.states['eps']):.1f} 1/m, stop {rom2.stop_reason}")

# The projection of the full rod's curvature snapshots, all frames in one call.
cur = c.full.curvature
times = np.unique(cur["t"])
s = cur["s"][cur["t"] == times[0]]
kappa = np.stack([cur["kappa"][cur["t"] == t] for t in times])
fit = bendprop.project(s, kappa, t=times)
print(f"projected {len(times)} snapshots: eps from {fit['eps'][0]:.1f} to {fit['eps'][-1]:.1f} 1/m")

# A small control map (min eps over v0/L0 x beta0).
m = bendprop.sweep(v0=(0.2, 2.0, 6), beta0=(0.0, 1.0, 6), jobs=2)
print(f"control map {m.min_eps.shape}: min eps from {np.nanmin(m.min_eps):.1f} to {np.nanmax(m.min_eps):.1f} 1/m")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no figures (pip install matplotlib)")
    sys.exit(0)

fig, ax = plt.subplots(1, 2, figsize=(10, 4))
for run, style in ((c.full, "-"), (c.rom, "--")):
    ax[0].plot(run.states["t"], 1e3 * run.states["mu"], style, label=run.model)
    ax[1].plot(run.states["t"], run.states["eps"], style, label=run.model)
ax[0].set(xlabel="t [s]", ylabel="mu [mm]")
ax[1].set(xlabel="t [s]", ylabel="eps [1/m]")
ax[0].legend()
fig.tight_layout()
fig.savefig(out / "states.png", dpi=120)

fig, ax = plt.subplots(figsize=(5, 5))
for t, x, y in c.full.snapshots()[::4]:
    ax.plot(x, y, "-", lw=1)
ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="full rod, every 0.2 s")
fig.savefig(out / "shapes.png", dpi=120)

fig, ax = plt.subplots(figsize=(5, 4))
im = ax.pcolormesh(m.beta0, m.v0_over_L0, m.min_eps, shading="nearest")
fig.colorbar(im, label="min eps [1/m]")
ax.set(xlabel="beta0", ylabel="v0/L0 [1/s]")
fig.savefig(out / "control_map.png", dpi=120)
print(f"figures in {out}/")
