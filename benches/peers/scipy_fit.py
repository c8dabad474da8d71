#!/usr/bin/env python3
"""Side-by-side peer of crates/fit/benches/projection.rs: scipy.optimize.least_squares on the
same profile (not run by CI).

Profile: n = 100 uniform samples on [0, 0.2] m of
    kappa_i = 1.2 * 40 / (1 + (40 (s_i - 0.1))^2) + 0.5 sin(37 i)   [1/m],
trapezoid weights w_i; residuals sqrt(w_i) (phi(s_i; mu, eps) - kappa_i), fixed k = 1.2,
analytic Jacobian, warm start (mu, eps) = (0.101, 40.4); default tolerances of each method
plus xtol = 1e-10 for 'lm' (MINPACK) and 'trf' (bounded, eps > 0 as in the Rust fit).

Usage (creates a throw-away venv):
    python3 -m venv /tmp/scipy-venv && /tmp/scipy-venv/bin/pip install scipy numpy
    /tmp/scipy-venv/bin/python benches/peers/scipy_fit.py
"""

import timeit

import numpy as np
from scipy.optimize import least_squares

N = 100
K = 1.2
S = np.linspace(0.0, 0.2, N)
KAPPA = K * 40.0 / (1.0 + (40.0 * (S - 0.1)) ** 2) + 0.5 * np.sin(37.0 * np.arange(N))
W = np.empty(N)
H = np.diff(S)
W[:] = 0.0
W[:-1] += 0.5 * H
W[1:] += 0.5 * H
SW = np.sqrt(W)
X0 = np.array([0.101, 40.4])


def resid(q):
    mu, eps = q
    x = S - mu
    return SW * (K * eps / (1.0 + (eps * x) ** 2) - KAPPA)


def jac(q):
    mu, eps = q
    x = S - mu
    ex2 = (eps * x) ** 2
    d2 = (1.0 + ex2) ** 2
    j = np.empty((N, 2))
    j[:, 0] = SW * 2.0 * K * eps**3 * x / d2
    j[:, 1] = SW * K * (1.0 - ex2) / d2
    return j


def run(method):
    if method == "lm":
        return least_squares(resid, X0, jac=jac, method="lm", xtol=1e-10)
    return least_squares(
        resid, X0, jac=jac, method="trf", xtol=1e-10, bounds=([-0.2, 1e-6], [0.4, np.inf])
    )


def main():
    for method in ("lm", "trf"):
        r = run(method)
        n, best = 2000, float("inf")
        for _ in range(5):
            t = timeit.timeit(lambda: run(method), number=n) / n
            best = min(best, t)
        rms = np.sqrt(np.sum(r.fun**2) / W.sum())
        print(
            f"scipy least_squares method={method}: {best * 1e6:.1f} us per fit "
            f"(best of 5 x {n}); mu={r.x[0]:.6f} eps={r.x[1]:.4f} nfev={r.nfev} "
            f"njev={r.njev} residual_rms={rms:.4f}"
        )


if __name__ == "__main__":
    main()
