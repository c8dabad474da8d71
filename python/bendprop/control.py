"""The control problems of `bendprop control`, from Python: `track` (fit the stiffening wave
alpha(t), beta(t) to a target trajectory (t, mu, eps)), `deliver` (carry the bend to
s_target by t_final with eps >= eps_min at the least effort) and `mpc` (model-predictive
control of the full rod on a target, re-optimised with the ROM every interval). Track and
deliver optimise with the ROM (exact forward-sensitivity gradients), then run the optimised
controls in the ROM and the full rod. They run the code the CLI runs (`control::study`), so the numbers are the CLI's, and
`out=` writes the CLI's folder.

    >>> import bendprop
    >>> sc = bendprop.Scenario.builtin("bend-propagation").with_t_end(0.1)
    >>> r = bendprop.control.deliver(sc, s_target=0.045, t_final=0.08, eps_min=57.0, family="constant")
    >>> r.converged, r.effort, r.mu_final          # effort [m s], mu(t_f) [m] (ROM)
    >>> r.full.states["mu"][-1]                      # the full rod with the same controls

All quantities are SI: s, m, 1/m. Bad input raises `bendprop.InputError` naming the field
(`knots`, `rtol`, `smoothness`, `family`, `max_iter`, `s_target`, `t_final`, `eps_min`, `t`,
`mu`, `eps`, `w_mu`, `w_eps`, `target`); Ctrl-C raises KeyboardInterrupt (nothing written).
An optimisation that did not converge is returned (`converged` False, its best iterate), as
the CLI writes its folder and exits 1.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Mapping, Optional, Union

import numpy as np

from . import Run, ScenarioLike, PathLike, _input_error, _native

__all__ = [
    "track",
    "deliver",
    "mpc",
    "ControlResult",
    "TrackResult",
    "DeliverResult",
    "MpcResult",
    "TARGET_COLUMNS",
    "MPC_COLUMNS",
]

#: Columns of a target: t [s], mu [m], eps [1/m] and the optional weights w_mu [1/m^2],
#: w_eps [m^2] (both or neither).
TARGET_COLUMNS = ("t", "mu", "eps", "w_mu", "w_eps")

#: Columns of `controls` (controls.csv): t [s], alpha [m], beta [-].
CONTROLS_COLUMNS = ("t", "alpha", "beta")

#: Columns of `history` (iterations.csv).
HISTORY_COLUMNS = ("iteration", "objective", "gradient_norm", "constraint_violation", "step")

#: Columns of `MpcResult.steps` (mpc.csv), one entry per control interval: t, t_next [s]; the
#: state estimate mu_est [m], eps_est [1/m], mu_rate [m/s], eps_rate [1/(m s)]; target_rows
#: in the window; the window's objective; lm_iterations; reopt_seconds, full_seconds [s]; the
#: applied alpha [m], beta [-] at t_next; the ROM's one-step prediction mu_predicted,
#: eps_predicted and the full rod's mu_full, eps_full at t_next.
MPC_COLUMNS = tuple(_native.MPC_COLUMNS)

TargetLike = Union[PathLike, Mapping[str, Any]]
"""A target CSV path (header `t,mu,eps`, optional `w_mu,w_eps`), or a mapping (dict, pandas
DataFrame, `run.states`) with columns t, mu, eps and optionally w_mu, w_eps."""


class ControlResult:
    """The result of `track` or `deliver`: what the CLI writes into its folder, in memory.

    Attributes (SI units):
      problem: "track" or "deliver".
      converged: whether the optimiser's convergence test was met (the CLI exits 0 then, 1
        otherwise); reason: which test, or why not ("projected gradient", "stalled step",
        "kkt", "max iterations", ...); iterations: iterations done.
      objective: track: F = 1/2 |r|^2 of the (dimensionless or weighted) residuals; deliver:
        the effort int_0^t_f int_0^L0 u^2 ds dt [m s].
      controls: dict of float64 arrays, the columns of controls.csv: t [s] (every output
        interval over the horizon), alpha [m] (the front position), beta [-] (the level, as
        the wave applies it).
      parameters: dict, the optimised family parameters by name (pwl: alpha_k [m], beta_k
        [-]; constant: alpha0 [m], v0 [m/s], beta0 [-]; bell: alpha0 [m], v_peak [m/s],
        t_peak [s], width [s], beta0 [-]).
      history: dict of arrays, the columns of iterations.csv: iteration (int64), objective,
        gradient_norm, constraint_violation, step (one entry per iteration, 0 the start).
      rom, full: `bendprop.Run`s of the optimised controls over the horizon (as `simulate`
        returns them; the full rod's mu, eps are its projection).
      scenario: the input scenario with the optimised activation (scenario.toml; for deliver
        its t_end is t_final).
      summary: dict, summary.json (wall_seconds are this call's).
      wall_seconds: wall time of the optimisation [s].
    """

    problem: str

    def __init__(self, d: Dict[str, Any]):
        self.converged: bool = bool(d["converged"])
        self.reason: str = d["reason"]
        self.iterations: int = int(d["iterations"])
        self.objective: float = float(d["objective"])
        self.controls: Dict[str, np.ndarray] = d["controls"]
        self.parameters: Dict[str, float] = d["parameters"]
        self.history: Dict[str, np.ndarray] = d["history"]
        self.rom: Run = Run(d["rom"])
        self.full: Run = Run(d["full"])
        self.scenario = self.rom.scenario
        self.summary: Dict[str, Any] = json.loads(d["summary_json"])
        self.wall_seconds: float = float(d["wall_seconds"])

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(family={self.summary['family']!r}, converged={self.converged}, "
            f"reason={self.reason!r}, iterations={self.iterations}, objective={self.objective:.6e})"
        )


class TrackResult(ControlResult):
    """The result of `track` (see `ControlResult`); `summary["rom_outcome"]` and
    `summary["full_outcome"]` hold tracking_rms_mu [m] and tracking_rms_eps [1/m]."""

    problem = "track"


class DeliverResult(ControlResult):
    """The result of `deliver` (see `ControlResult`), and:

      effort: int_0^t_f int_0^L0 u^2 ds dt [m s] of the optimised controls (= objective).
      mu_final: the ROM's mu(t_f) [m] with them.
      eps_min: the ROM's smallest eps over the path samples [1/m].
      delivery: dict s_target [m], t_final [s], eps_min [1/m] (the request).
    """

    problem = "deliver"

    def __init__(self, d: Dict[str, Any]):
        super().__init__(d)
        self.effort: float = float(d["effort"])
        self.mu_final: float = float(d["mu_final"])
        self.eps_min: float = float(d["eps_min"])
        self.delivery: Dict[str, float] = self.summary["delivery"]


class MpcResult(ControlResult):
    """The result of `mpc` (see `ControlResult`; here `full` is the closed loop, `rom` the ROM
    run from t = 0 with the applied history and no feedback, `controls` the applied history,
    `history` one row per interval), and:

      steps: dict of float64 arrays, the columns of mpc.csv (`MPC_COLUMNS`), one entry per
        control interval.
      converged: the closed loop covered the horizon; iterations: the intervals; objective:
        the last window's.
      summary["reopt_seconds_mean"], ["reopt_seconds_max"]: the re-optimisation's wall time
        against the interval (real time when below it); summary["full_outcome"] and
        ["rom_outcome"]: tracking_rms_mu [m], tracking_rms_eps [1/m] against the target.
    """

    problem = "mpc"

    def __init__(self, d: Dict[str, Any]):
        super().__init__(d)
        self.steps: Dict[str, np.ndarray] = d["steps"]


def _count(name: str, v: Any) -> int:
    """A whole count >= 0 (knots, max_iter), else InputError naming `name`."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise _input_error(name, f"must be a whole number, got {v!r}")
    if v < 0:
        raise _input_error(name, f"must be >= 0, got {v}")
    return int(v)


def _number(name: str, v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        raise _input_error(name, f"must be a number, got {v!r}") from None


def _column(name: str, v: Any) -> np.ndarray:
    try:
        a = np.ascontiguousarray(v, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _input_error(name, f"target column is not an array of numbers ({e})") from None
    if a.ndim != 1:
        raise _input_error(name, f"target column must be one-dimensional, got shape {a.shape}")
    return a


def _target(target: TargetLike):
    """The native form of a target: a path (str) or (t, mu, eps, w_mu, w_eps) arrays."""
    if isinstance(target, (str, os.PathLike)):
        return os.fspath(target)
    if not hasattr(target, "__getitem__") or not hasattr(target, "__contains__"):
        raise _input_error(
            "target",
            f"give a target CSV path or a mapping with columns t, mu, eps, got {type(target).__name__}",
        )
    for c in ("t", "mu", "eps"):
        if c not in target:
            raise _input_error(c, f"the target has no column `{c}` (columns t, mu, eps; optional w_mu, w_eps)")
    w = ["w_mu" in target, "w_eps" in target]
    if w[0] != w[1]:
        raise _input_error("target", "give both weight columns w_mu and w_eps, or neither")
    cols = [_column(c, target[c]) for c in ("t", "mu", "eps")]
    weights = [_column(c, target[c]) if w[0] else None for c in ("w_mu", "w_eps")]
    return (*cols, *weights)


def _out(out: Optional[PathLike]) -> Optional[str]:
    return None if out is None else os.fspath(out)


def track(
    scenario: ScenarioLike,
    target: TargetLike,
    family: str = "pwl",
    knots: int = 8,
    smoothness: float = 0.0,
    rtol: float = 1e-8,
    max_iter: int = 30,
    out: Optional[PathLike] = None,
    figures: bool = False,
) -> TrackResult:
    """Fits the stiffening wave alpha(t), beta(t) to a target trajectory with the ROM, then
    runs the optimised controls in the ROM and the full rod: `bendprop control track` in
    memory (the same computation and numbers).

    Minimises 1/2 sum_k [c_mu,k^2 (mu(t_k) - mu_k)^2 + c_eps,k^2 (eps(t_k) - eps_k)^2] (plus
    the smoothness rows) by projected Levenberg-Marquardt on exact forward-sensitivity
    Jacobians, over the family's feasible set: front speed in [0, 1] m/s, alpha in [0, L0 +
    0.05 m], beta in [0, 1]. c = sqrt(w) with weight columns, else 1/L0 and 1/mean(target
    eps) (dimensionless residuals). Starts from the scenario's own wave sampled onto the
    family.

    Args:
      scenario: a `Scenario` or a built-in name; its t_end [s] is the horizon (use
        `sc.with_t_end(t)`), its activation the starting point.
      target: a target CSV path (header `t,mu,eps`, optional `w_mu,w_eps`), or a mapping with
        columns t [s] (strictly increasing, within [0, t_end]), mu [m], eps [1/m] (> 0) and
        optionally both w_mu [1/m^2] and w_eps [m^2] (finite, >= 0).
      family: "pwl" (alpha and beta piecewise linear on `knots` knots uniform over [0,
        t_end]), "constant" (alpha = alpha0 + v0 t, beta = beta0) or "bell" (a bell-shaped
        front speed and constant beta).
      knots: knots of the pwl family, 2 to 40 (checked for every family, as the CLI does).
      smoothness: weight lambda_s >= 0 [-] on the pwl knots' second differences.
      rtol: relative (and absolute) tolerance of the ROM runs, in [1e-14, 1e-2].
      max_iter: largest number of optimiser iterations.
      out: if given, the folder the CLI writes (controls.csv, iterations.csv, scenario.toml,
        rom/, full/, summary.json), staged: complete or absent.
      figures: with `out`, also the SVG figures of rom/ and full/ (the CLI always writes
        them).

    Returns a `TrackResult`. Raises InputError naming the field for bad input (`knots`,
    `rtol`, `smoothness`, `family`, `max_iter`; for the target `t`, `mu`, `eps`, `w_mu`,
    `w_eps`, `target`, with file and line for a CSV); KeyboardInterrupt on Ctrl-C.
    """
    d = _native.control_track(
        scenario,
        _target(target),
        family=str(family),
        knots=_count("knots", knots),
        smoothness=_number("smoothness", smoothness),
        rtol=_number("rtol", rtol),
        max_iter=_count("max_iter", max_iter),
        out=_out(out),
        figures=bool(figures),
    )
    return TrackResult(d)


def deliver(
    scenario: ScenarioLike,
    s_target: float,
    t_final: float,
    eps_min: float,
    family: str = "pwl",
    knots: int = 8,
    rtol: float = 1e-8,
    max_iter: int = 200,
    out: Optional[PathLike] = None,
    figures: bool = False,
    method: str = "sqp",
) -> DeliverResult:
    """Carries the bend to `s_target` by `t_final` with eps >= `eps_min` at every output
    sample at the least effort int_0^t_f int_0^L0 u^2 ds dt, with the ROM, then runs the
    optimised controls in the ROM and the full rod: `bendprop control deliver` in memory (the
    same computation and numbers).

    SQP (`method="sqp"`, the default: one QP over every constraint's linearisation per
    iteration) or an augmented Lagrangian with projected BFGS (`method="al"`), on exact
    gradients; the constraints are
    mu(t_f) >= s_target and eps(t_k) >= eps_min at the output samples of [0, t_f]. Starts from
    the scenario's own wave sampled onto the family; the runs' horizon is t_final.

    Args:
      scenario: a `Scenario` or a built-in name (its t_end is replaced by t_final).
      s_target: target bend position [m], 0 < s_target <= L0.
      t_final: final time [s], finite > 0, within the scenario layer's limits for the full
        rod.
      eps_min: smallest sharpness [1/m], 0 <= eps_min <= eps(0) (the paper: eps_bend = 57).
      family, knots, rtol: as for `track` (knots uniform over [0, t_final]).
      max_iter: largest number of inner iterations in all (each one gradient).
      out, figures: as for `track`.
      method: "sqp" or "al" (summary.json's `method`).

    Returns a `DeliverResult` (effort [m s], mu_final [m], eps_min [1/m], ...). Raises
    InputError naming `s_target`, `t_final`, `eps_min`, `knots`, `rtol`, `family`,
    `max_iter`, `method`; KeyboardInterrupt on Ctrl-C.
    """
    d = _native.control_deliver(
        scenario,
        _number("s_target", s_target),
        _number("t_final", t_final),
        _number("eps_min", eps_min),
        family=str(family),
        knots=_count("knots", knots),
        rtol=_number("rtol", rtol),
        max_iter=_count("max_iter", max_iter),
        out=_out(out),
        figures=bool(figures),
        method=str(method),
    )
    return DeliverResult(d)


def mpc(
    scenario: ScenarioLike,
    target: TargetLike,
    interval: float = 0.05,
    horizon: float = 0.2,
    knots: int = 4,
    iterations: int = 1,
    rtol: float = 1e-6,
    out: Optional[PathLike] = None,
    figures: bool = False,
) -> MpcResult:
    """Model-predictive control of the full rod on a target trajectory: `bendprop control
    mpc` in memory (the same computation and numbers).

    Every `interval` DT: the ROM state (mu, eps and their rates) is estimated from the full
    rod (the projection, and a 3-point backward difference over the output samples), the
    controls over the receding window [t, t + H] (pwl on `knots` knots) are re-fitted to the
    target rows inside it with the ROM (`iterations` Levenberg-Marquardt steps from the
    previous window, shifted: 1 = real-time iteration), and their first interval is applied
    to the full rod. Starts from the scenario's own wave. See docs/control.md, "MPC".

    Args:
      scenario: a `Scenario` or a built-in name; its t_end [s] is the horizon of the loop.
      target: as for `track`.
      interval: DT [s], a multiple of the output interval, 0 < DT <= horizon.
      horizon: H [s], <= the scenario's t_end.
      knots: knots of each window's pwl controls, 2 to 40.
      iterations: Levenberg-Marquardt iterations per interval, 1 to 50.
      rtol: relative (and absolute) tolerance of the ROM runs (dopri5), in [1e-14, 1e-2].
      out, figures: as for `track` (the folder also holds mpc.csv).

    Returns an `MpcResult`. Raises InputError naming `interval`, `horizon`, `knots`,
    `iterations`, `rtol` or the target's field; KeyboardInterrupt on Ctrl-C.
    """
    d = _native.control_mpc(
        scenario,
        _target(target),
        interval=_number("interval", interval),
        horizon=_number("horizon", horizon),
        knots=_count("knots", knots),
        iterations=_count("iterations", iterations),
        rtol=_number("rtol", rtol),
        out=_out(out),
        figures=bool(figures),
    )
    return MpcResult(d)
