#!/usr/bin/env python3
"""PyElastica peer of `cosserat-full`: the paper's bend-propagation arm, timed per step.

Same arm as `FullModelConfig::bend_propagation()` (Table I): 100 elements, L0 = 0.2 m, radius
0.01 -> 0.001 m (linear taper), rho = 1042 kg/m^3, E = 10 kPa, G = (4/3) E / (2 (1 + 0.5)),
initial curvature phi(s) = k eps / (1 + (eps (s - mu))^2) with k = 1.2, mu = 0.2 L0,
eps = 20 / L0 at theta0 = pi/6 (pure bending), clamped base, quadratic drag (rho_w = 1022,
c_tan = 0.155, c_per = 5.065), muscle stiffening EA (1 + 15 u), EI (1 + 15 u) with the wave
u = 0.5 / (1 + exp(200 (s - (0.2 + 0.8 t) L0))), and linear damping (Table I literal: 0.01 on
forces and couples per unit length) through PyElastica's AnalyticalLinearDamper (physical
protocol, applied once per step). dt = 1e-5, position Verlet.

PyElastica is a 3-D code: the arm moves in the x-y plane (d1 = e_z), so twist and out-of-plane
modes stay at rest but are still computed every step. The drag and muscle forcings are written
here as numba kernels (PyElastica has no built-in for them); no PyElastica code is copied.

Usage (not run by CI; needs network for the first call):
    python3 benches/peers/pyelastica_full.py [--steps 20000] [--bare]
The script re-executes itself inside a throw-away virtual environment
/tmp/bendprop-pyelastica-venv, created with `pip install pyelastica numba` when absent.
`--bare` times the rod alone (no drag, muscle or damping).
Prints us/step (process CPU time and wall time) and the state at the end for a sanity check.
"""

import os
import subprocess
import sys

VENV = os.environ.get("BENDPROP_PYELASTICA_VENV", "/tmp/bendprop-pyelastica-venv")


def ensure_env():
    try:
        import elastica  # noqa: F401
        import numba  # noqa: F401
        return
    except ImportError:
        pass
    py = os.path.join(VENV, "bin", "python")
    if os.path.abspath(sys.executable) == os.path.abspath(py):
        sys.exit("pyelastica/numba not importable inside " + VENV)
    if not os.path.exists(py):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([py, "-m", "pip", "install", "-q", "pyelastica", "numba"])
    os.execv(py, [py] + sys.argv)


ensure_env()

import argparse  # noqa: E402
import time  # noqa: E402

import elastica as ea  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402

L0, R_BASE, R_TIP, RHO, E = 0.2, 0.01, 0.001, 1042.0, 1.0e4
G = (4.0 / 3.0) * E / (2.0 * 1.5)
RHO_W, C_TAN, C_PER = 1022.0, 0.155, 5.065
ZETA1 = ZETA2 = 15.0
K, MU, EPS, THETA0 = 1.2, 0.2 * L0, 20.0 / L0, np.pi / 6.0
N = 100
DT = 1e-5


@numba.njit(cache=True)
def drag_kernel(vel, directors, c1, c2, dl, ext):
    n = c1.shape[0]
    for e in range(n):
        # Scalar arithmetic only: no temporary arrays inside the kernel.
        v0 = 0.5 * (vel[0, e] + vel[0, e + 1])
        v1 = 0.5 * (vel[1, e] + vel[1, e + 1])
        vz = 0.5 * (vel[2, e] + vel[2, e + 1])
        v2 = directors[1, 0, e] * v0 + directors[1, 1, e] * v1 + directors[1, 2, e] * vz
        v3 = directors[2, 0, e] * v0 + directors[2, 1, e] * v1 + directors[2, 2, e] * vz
        f2 = -c2[e] * abs(v2) * v2 * dl
        f3 = -c1[e] * abs(v3) * v3 * dl
        for k in range(3):
            f = directors[1, k, e] * f2 + directors[2, k, e] * f3
            ext[k, e] += 0.5 * f
            ext[k, e + 1] += 0.5 * f


class Drag(ea.NoForces):
    def __init__(self, radius, dl):
        super().__init__()
        self.c1 = 0.5 * RHO_W * 2.0 * np.pi * radius * C_TAN
        self.c2 = 0.5 * RHO_W * 2.0 * radius * C_PER
        self.dl = dl

    def apply_forces(self, system, time=0.0):
        drag_kernel(system.velocity_collection, system.director_collection, self.c1, self.c2,
                    self.dl, system.external_forces)


@numba.njit(cache=True)
def muscle_kernel(t, s_elem, s_vor, ea0, ei0, shear, bend):
    alpha = (0.2 + 0.8 * t) * L0
    for e in range(s_elem.shape[0]):
        u = 0.5 / (1.0 + np.exp(200.0 * (s_elem[e] - alpha)))
        shear[2, 2, e] = ea0[e] * (1.0 + ZETA1 * u)
    for i in range(s_vor.shape[0]):
        u = 0.5 / (1.0 + np.exp(200.0 * (s_vor[i] - alpha)))
        bend[0, 0, i] = ei0[i] * (1.0 + ZETA2 * u)
        bend[1, 1, i] = ei0[i] * (1.0 + ZETA2 * u)


class Muscle(ea.NoForces):
    """Stiffening wave: rewrites the stretch and bend rigidities at each stage time."""

    def __init__(self, rod):
        super().__init__()
        dl = L0 / N
        self.s_elem = (np.arange(N) + 0.5) * dl
        self.s_vor = (np.arange(1, N)) * dl
        self.ea0 = rod.shear_matrix[2, 2, :].copy()
        self.ei0 = rod.bend_matrix[0, 0, :].copy()

    def apply_forces(self, system, time=0.0):
        muscle_kernel(time, self.s_elem, self.s_vor, self.ea0, self.ei0, system.shear_matrix,
                      system.bend_matrix)


class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
    pass


def build(bare):
    dl = L0 / N
    s_elem = (np.arange(N) + 0.5) * dl
    radius = R_TIP * s_elem / L0 + R_BASE * (1.0 - s_elem / L0)
    d0 = np.array([np.cos(THETA0), np.sin(THETA0), 0.0])
    rod = ea.CosseratRod.straight_rod(N, np.zeros(3), d0, np.array([0.0, 0.0, 1.0]), L0, radius,
                                      RHO, youngs_modulus=E, shear_modulus=G)
    # Pure-bending initial state: theta_e = theta_{e-1} + phi(s_e) dl, r_{e+1} = r_e + dl t_e.
    theta = np.empty(N)
    theta[0] = THETA0
    for e in range(1, N):
        s = e * dl
        theta[e] = theta[e - 1] + K * EPS / (1.0 + (EPS * (s - MU)) ** 2) * dl
    pos = np.zeros((3, N + 1))
    for e in range(N):
        c, s = np.cos(theta[e]), np.sin(theta[e])
        pos[:, e + 1] = pos[:, e] + dl * np.array([c, s, 0.0])
        rod.director_collection[0, :, e] = [0.0, 0.0, 1.0]
        rod.director_collection[1, :, e] = [s, -c, 0.0]
        rod.director_collection[2, :, e] = [c, s, 0.0]
    rod.position_collection[:] = pos
    sim = Sim()
    sim.append(rod)
    sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,),
                             constrained_director_idx=(0,))
    if not bare:
        sim.add_forcing_to(rod).using(Drag, radius=radius, dl=dl)
        sim.add_forcing_to(rod).using(Muscle, rod=rod)
        node_c = np.zeros(N + 1)
        node_c[:-1] += 0.5 * 0.01 * dl
        node_c[1:] += 0.5 * 0.01 * dl
        sim.dampen(rod).using(ea.AnalyticalLinearDamper,
                              translational_damping_constant=node_c,
                              rotational_damping_constant=np.full(N, 0.01 * dl),
                              time_step=DT)
    sim.finalize()
    return sim, rod


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--bare", action="store_true")
    args = ap.parse_args()
    sim, rod = build(args.bare)
    stepper = ea.PositionVerlet()
    t = np.float64(0.0)
    for _ in range(200):  # warm-up: numba compilation
        t = stepper.step(sim, t, DT)
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(args.steps):
        t = stepper.step(sim, t, DT)
    c1, w1 = time.process_time(), time.perf_counter()
    tip = rod.position_collection[:2, -1]
    print(f"pyelastica {ea.__name__} {'bare rod' if args.bare else 'drag+muscle+damping'}: "
          f"{(c1 - c0) / args.steps * 1e6:.2f} us/step CPU, "
          f"{(w1 - w0) / args.steps * 1e6:.2f} us/step wall "
          f"({args.steps} steps, t = {t:.4f} s, tip = ({tip[0]:.4f}, {tip[1]:.4f}) m)")


if __name__ == "__main__":
    main()
