#!/usr/bin/env python3
"""The ROM's bend-propagation run in numpy/scipy: the peer of `bendprop`'s ROM run speed.

The same equations as bend-rom's Euler-Lagrange form (docs/rom.md), vectorised over the nodes
of a 64 x 10 composite Gauss-Legendre rule on [0, L0], integrated by scipy's solve_ivp DOP853
with dense output on the 1 ms grid (1251 samples) at the same tolerances as the ROM
(rtol, and atol scaled per component: atol |q0_i| for q_i and its rate, atol for the two
energy accumulators divided by E0). Table I arm (tapered, literal damping c_t = c_r = 0.01),
quadratic drag, muscle wave alpha = (0.2 + 0.8 t) L0, beta = 0.5, a = 200 1/m, k = 1.2,
(mu, eps)(0) = (0.2 L0, 20/L0), theta0 = pi/6, t in [0, 1.25 s].

State y = (mu, eps, mu', eps', W_d/E0, W_m/E0); per right-hand side:
  Theta = k [atan(eps (s - mu)) + atan(eps mu)] and its q-derivatives (closed form),
  P_q(s) = int_0^s (-sin th, cos th) Theta_q, the Coriolis integral int_0^s a, a =
  (-cos th th_t^2 - sin th v, -sin th th_t^2 + cos th v), v = qd^T Theta_qq qd,
  M = int rho A P_q.P_q + rho I Theta_q Theta_q, and
  M qdd = -int [P_q.(rho A a_cum + f_drag + c_t P_t) + Theta_q (rho I v + c_r th_t)
                + EI (1 + zeta2 u) phi phi_q].

Usage (not run by CI; numpy and scipy in a venv under /tmp, e.g. the PyElastica one):
  /tmp/bendprop-pyelastica-venv/bin/python benches/peers/rom_numpy.py [--rtol 1e-9]
      [--rounds 3] [--check FILE.csv] [--method DOP853|LSODA|RK45] [--rule PANELS ORDER]
      [--accuracy]
Prints the wall time of each solve_ivp call, the evaluation count, and (mu, eps) at 1.25 s;
`--check` compares the trajectory with a bendprop ROM states.csv on the same grid.
`--method` picks another scipy method (the peer of the speed ratio is DOP853; LSODA is
ODEPACK's variable-order Adams for this non-stiff run, the multistep comparison of
docs/benchmarks.md), `--rule` another Gauss rule (16 8 is bendprop's default), and
`--accuracy` adds the largest error in mu (relative to mu0) and eps (relative) on the 1 ms
grid against a DOP853 run at rtol 1e-13 on the same rule.
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

L0, R_BASE, R_TIP, RHO, E_MOD = 0.2, 0.01, 0.001, 1042.0, 1.0e4
RHO_W, C_TAN, C_PER = 1022.0, 0.155, 5.065
C_T, C_R = 0.01, 0.01
ZETA2, K, THETA0, STEEP = 15.0, 1.2, np.pi / 6, 200.0
T_END, DT_OUT = 1.25, 1e-3


def composite_gauss(panels, order):
    x, w = np.polynomial.legendre.leggauss(order)
    h = L0 / panels
    s = (np.arange(panels)[:, None] * h + 0.5 * h * (x[None, :] + 1.0)).ravel()
    wt = np.tile(0.5 * h * w, panels)
    # In-panel integration matrix: C[j, m] = int_{-1}^{x_j} l_m(xi) dxi (Lagrange basis l_m).
    V = np.vander(x, order, increasing=True)  # V[j, p] = x_j^p
    inv = np.linalg.inv(V)  # l_m(xi) = sum_p inv[p, m] xi^p
    p = np.arange(order)
    antider = (x[:, None] ** (p + 1) - (-1.0) ** (p + 1)) / (p + 1)  # [j, p]
    C = 0.5 * h * antider @ inv
    return s, wt, C


class Rom:
    def __init__(self, panels=64, order=10):
        self.s, self.w, self.C = composite_gauss(panels, order)
        self.panels, self.order = panels, order
        r = R_TIP * self.s / L0 + R_BASE * (1.0 - self.s / L0)
        area = np.pi * r * r
        inertia = area * area / (4.0 * np.pi)
        self.wa = self.w * RHO * area
        self.wi = self.w * RHO * inertia
        self.wei = self.w * E_MOD * inertia
        self.wc1 = self.w * 0.5 * RHO_W * 2.0 * np.pi * r * C_TAN
        self.wc2 = self.w * 0.5 * RHO_W * 2.0 * r * C_PER
        self.wc3 = self.w * C_T
        self.wc4 = self.w * C_R
        self.nfev = 0

    def cumulative(self, f):
        """int_0^{s_j} f at every node, f of shape (..., n)."""
        shp = f.shape[:-1]
        fp = f.reshape(shp + (self.panels, self.order))
        inside = fp @ self.C.T
        totals = fp @ (self.w[: self.order])
        before = np.cumsum(totals, axis=-1) - totals
        return (inside + before[..., None]).reshape(f.shape)

    def activation(self, t):
        alpha, dalpha, beta = (0.2 + 0.8 * t) * L0, 0.8 * L0, 0.5
        f = 0.5 * (1.0 - np.tanh(0.5 * STEEP * (self.s - alpha)))
        return beta * f, beta * STEEP * dalpha * f * (1.0 - f)

    def jets(self, mu, eps):
        s = self.s
        x = s - mu
        ex2 = (eps * x) ** 2
        d = 1.0 + ex2
        phi = K * eps / d
        phi_q = np.array([2.0 * K * eps**3 * x / d**2, K * (1.0 - ex2) / d**2])

        def f(xx):
            dd = 1.0 + (eps * xx) ** 2
            ph = K * eps / dd
            ph_mu = 2.0 * K * eps**3 * xx / dd**2
            ph_eps = K * (1.0 - (eps * xx) ** 2) / dd**2
            fq = np.array([-ph, K * xx / dd])
            fqq = np.array([[-ph_mu, -ph_eps], [-ph_eps, -2.0 * K * eps * xx**3 / dd**2]])
            return K * np.arctan(eps * xx), fq, fqq

        f_s, fq_s, fqq_s = f(x)
        f_0, fq_0, fqq_0 = f(np.array(-mu))
        theta = f_s - f_0
        th_q = fq_s - fq_0[:, None]
        th_qq = fqq_s - fqq_0[:, :, None]
        return theta, th_q, th_qq, phi, phi_q

    def rhs(self, t, y, e0):
        self.nfev += 1
        mu, eps, qd = y[0], y[1], y[2:4]
        theta, th_q, th_qq, phi, phi_q = self.jets(mu, eps)
        th = THETA0 + theta
        sn, cs = np.sin(th), np.cos(th)
        th_t = qd @ th_q
        v = np.einsum("a,abn,b->n", qd, th_qq, qd)
        chans = np.empty((6, self.s.size))
        chans[0:2] = -sn * th_q
        chans[2:4] = cs * th_q
        chans[4] = -cs * th_t * th_t - sn * v
        chans[5] = -sn * th_t * th_t + cs * v
        cum = self.cumulative(chans)
        px, py, ax, ay = cum[0:2], cum[2:4], cum[4], cum[5]
        ptx, pty = qd @ px, qd @ py
        v1 = cs * ptx + sn * pty
        v2 = -sn * ptx + cs * pty
        f1 = self.wc1 * np.abs(v1) * v1
        f2 = self.wc2 * np.abs(v2) * v2
        fx, fy = cs * f1 - sn * f2, sn * f1 + cs * f2
        u, ut = self.activation(t)
        gx = self.wa * ax + fx + self.wc3 * ptx
        gy = self.wa * ay + fy + self.wc3 * pty
        gs = self.wi * v + self.wc4 * th_t
        g = self.wei * phi * (1.0 + ZETA2 * u)
        force = -(px @ gx + py @ gy + th_q @ gs + phi_q @ g)
        m = (px * self.wa) @ px.T + (py * self.wa) @ py.T + (th_q * self.wi) @ th_q.T
        qdd = np.linalg.solve(m, force)
        dissipated = np.sum(f1 * v1 + f2 * v2 + self.wc3 * (ptx**2 + pty**2) + self.wc4 * th_t**2)
        muscle = np.sum(ZETA2 * ut * 0.5 * self.wei * phi * phi)
        return np.array([qd[0], qd[1], qdd[0], qdd[1], dissipated / e0, muscle / e0])

    def initial_energy(self, q0):
        mu, eps = q0
        _, _, _, phi, _ = self.jets(mu, eps)
        u, _ = self.activation(0.0)
        return np.sum(0.5 * self.wei * phi * phi * (1.0 + ZETA2 * u))


def run(rtol, panels=64, order=10, method="DOP853"):
    rom = Rom(panels, order)
    q0 = np.array([0.2 * L0, 20.0 / L0])
    y0 = np.array([q0[0], q0[1], 0.0, 0.0, 0.0, 0.0])
    e0 = rom.initial_energy(q0)
    atol = rtol * np.array([q0[0], q0[1], q0[0], q0[1], 1.0, 1.0])
    t_eval = np.arange(1251) * DT_OUT
    t_eval[-1] = T_END
    start = time.perf_counter()
    sol = solve_ivp(rom.rhs, (0.0, T_END), y0, method=method, t_eval=t_eval, rtol=rtol,
                    atol=atol, args=(e0,))
    wall = time.perf_counter() - start
    return wall, sol, rom.nfev


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--check", help="a bendprop ROM states.csv to compare with")
    ap.add_argument("--method", default="DOP853", choices=["DOP853", "LSODA", "RK45"])
    ap.add_argument("--rule", type=int, nargs=2, default=[64, 10], metavar=("PANELS", "ORDER"))
    ap.add_argument("--accuracy", action="store_true")
    a = ap.parse_args()
    panels, order = a.rule
    ref = run(1e-13, panels, order)[1] if a.accuracy else None
    for _ in range(a.rounds):
        wall, sol, nfev = run(a.rtol, panels, order, a.method)
        line = (f"numpy/scipy {a.method} rtol {a.rtol:g} ({panels} x {order}): {wall:.4f} s, "
                f"{nfev} rhs, {sol.t.size} samples, status {sol.status}; "
                f"mu(1.25) = {sol.y[0, -1]:.12e}, eps(1.25) = {sol.y[1, -1]:.12e}")
        if ref is not None:
            n = min(ref.t.size, sol.t.size)
            dmu = np.max(np.abs(sol.y[0, :n] - ref.y[0, :n])) / abs(ref.y[0, 0])
            deps = np.max(np.abs(sol.y[1, :n] - ref.y[1, :n]) / np.abs(ref.y[1, :n]))
            line += f"; max |d mu|/mu0 = {dmu:.2e}, max |d eps|/eps = {deps:.2e}"
        print(line, flush=True)
    if a.check:
        ref = np.genfromtxt(a.check, delimiter=",", names=True)
        n = min(ref.size, sol.t.size)
        dmu = np.max(np.abs(ref["mu"][:n] - sol.y[0, :n]))
        deps = np.max(np.abs(ref["eps"][:n] - sol.y[1, :n]) / np.abs(ref["eps"][:n]))
        print(f"against {a.check}: max |d mu| = {dmu:.3e} m, max |d eps|/eps = {deps:.3e}")


if __name__ == "__main__":
    main()
