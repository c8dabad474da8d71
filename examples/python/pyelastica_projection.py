"""Project a PyElastica rod's curvature history onto (mu, eps) with bendprop in one call.

A tapered PyElastica Cosserat rod (the paper's arm, Table I: L0 = 0.2 m, radii 12 mm to
1 mm, E = 10 kPa, rho = 1042 kg/m^3) is released from the paper's initial bend
phi(s; 0.2 L0, 20/L0) with k = 1.2, clamped at the base, with linear damping; its curvature is
recorded every 10 ms and the whole (frames x elements) history is projected by one
`bendprop.project` call (vectorised, all cores).

Runs only where pyelastica is installed (`pip install pyelastica`); elsewhere it says so and
exits 0.

    python examples/python/pyelastica_projection.py
"""

import sys
import time

import numpy as np

import bendprop

try:
    import elastica as ea
except ImportError:
    print("pyelastica is not installed (pip install pyelastica): nothing to project")
    sys.exit(0)

L0, N = 0.2, 100
r_base, r_tip = 0.012, 0.001
E, rho, nu_poisson = 1e4, 1042.0, 0.5
k, mu0, eps0 = 1.2, 0.2 * L0, 20 / L0
t_end, dt, every = 1.0, 1e-5, 1000  # record every 10 ms

s_nodes = np.linspace(0, L0, N + 1)
s_mid = 0.5 * (s_nodes[1:] + s_nodes[:-1])
radius = r_tip * s_mid / L0 + r_base * (1 - s_mid / L0)
# The initial centreline of phi(s) = k eps / (1 + (eps (s - mu))^2): theta(s) = k (atan(eps
# (s - mu)) + atan(eps mu)).
theta = k * (np.arctan(eps0 * (s_nodes - mu0)) + np.arctan(eps0 * mu0))
x = np.concatenate([[0.0], np.cumsum(np.cos(0.5 * (theta[1:] + theta[:-1])) * np.diff(s_nodes))])
y = np.concatenate([[0.0], np.cumsum(np.sin(0.5 * (theta[1:] + theta[:-1])) * np.diff(s_nodes))])
positions = np.vstack([x, y, np.zeros_like(x)])


class Arm(ea.BaseSystemCollection, ea.Constraints, ea.Damping, ea.CallBacks):
    pass


sim = Arm()
rod = ea.CosseratRod.straight_rod(
    N, np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 0, 1.0]), L0, r_base, rho,
    youngs_modulus=E, shear_modulus=E / (2 * (1 + nu_poisson)), position=positions,
)
rod.radius[:] = radius
sim.append(rod)
sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
sim.dampen(rod).using(ea.AnalyticalLinearDamper, damping_constant=2.0, time_step=dt)
history = []


class Record(ea.CallBackBaseClass):
    def make_callback(self, system, time, current_step):
        if current_step % every == 0:
            history.append((time, system.kappa[0].copy()))


sim.collect_diagnostics(rod).using(Record)
sim.finalize()
t0 = time.perf_counter()
ea.integrate(ea.PositionVerlet(), sim, t_end, int(round(t_end / dt)), progress_bar=False)
print(f"PyElastica: {t_end} s in {time.perf_counter() - t0:.1f} s wall, {len(history)} frames")

times = np.array([h[0] for h in history])
kappa = np.stack([np.abs(h[1]) for h in history])  # frames x (N - 1) internal nodes
s_int = s_nodes[1:-1]
t0 = time.perf_counter()
fit = bendprop.project(s_int, kappa, k=k, t=times)
print(f"bendprop.project: {len(times)} profiles in {1e3 * (time.perf_counter() - t0):.1f} ms")
for i in range(0, len(times), max(1, len(times) // 10)):
    print(f"  t = {times[i]:.2f} s: mu = {1e3 * fit['mu'][i]:6.1f} mm, eps = {fit['eps'][i]:6.1f} 1/m "
          f"{fit['error'][i]}")
