"""bendprop: bend propagation in an octopus arm, from Python.

The paper's full-order model (a planar, tapered, extensible and shearable Cosserat rod with
drag and muscle stiffening), its reduced-order model (ROM) in the Lorentzian coordinates
(mu, eps) of phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2), the least-squares projection of
curvature profiles and labelled points onto (mu, eps), and the control map min eps over
(v0/L0, beta0). The computations are the Rust library's (the same numbers as the `bendprop`
command line, bit for bit); this package hands them over as numpy arrays.

All quantities are SI: s, m, 1/m, kg, N, J.

    >>> import bendprop
    >>> sc = bendprop.Scenario.builtin("bend-propagation")
    >>> rom = bendprop.simulate(sc, "rom")
    >>> rom.stop_reason, rom.states["eps"].min()
    >>> full = bendprop.simulate(sc.replace(damping={"preset": "elastica-octopus"}), "full", t_end=0.5)
    >>> fit = bendprop.project(s, kappa_history, k=1.2)      # frames x len(s) -> mu, eps per frame
    >>> r = bendprop.control.deliver(sc, s_target=0.045, t_final=0.08, eps_min=57.0, family="constant")

The control problems of `bendprop control track`, `control deliver` and `control mpc` are the
submodule `bendprop.control` (`track`, `deliver`, `mpc`).

Every computation runs with the GIL released; Ctrl-C stops it within a fraction of a second
with KeyboardInterrupt (nothing is returned or written). Bad input raises InputError (a
ValueError naming the field); a diverged run raises SimulationError (a RuntimeError) with the
run up to its last finite sample as the exception's `run` attribute.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import (
    BUILTIN_SCENARIOS,
    STATES_COLUMNS,
    InputError,
    Scenario,
    SimulationError,
    __version__,
)

__all__ = [
    "Scenario",
    "Run",
    "Comparison",
    "SweepMap",
    "simulate",
    "compare",
    "sweep",
    "project",
    "fit_points",
    "control",
    "to_pandas",
    "InputError",
    "SimulationError",
    "STATES_COLUMNS",
    "BUILTIN_SCENARIOS",
    "FIT_COLUMNS",
    "__version__",
]

#: Columns of fit.csv (and of the dict `project` returns, besides `error`).
FIT_COLUMNS = ("t", "mu", "eps", "k", "residual_rms")

ScenarioLike = Union[Scenario, str]
"""A `Scenario`, or the name of a built-in one."""

Activation = Callable[[np.ndarray, float], Any]
"""u(s, t): s a float64 array of arc lengths [m], t [s] -> u in [0, 1] (array of len(s) or a
scalar), or a pair (u, du_dt) with du/dt [1/s]."""

PathLike = Union[str, "os.PathLike[str]"]


def _input_error(field: str, msg: str) -> InputError:
    """An InputError about `field` (the message and attributes the native errors carry)."""
    e = InputError(f"field `{field}`: {msg}")
    e.field, e.line, e.file = field, None, None
    return e


def to_pandas(columns: Dict[str, Any]):
    """A pandas DataFrame of a dict of equal-length columns (e.g. `run.states`,
    `run.curvature`, the dict `project` returns). Needs pandas (`pip install pandas`)."""
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas needs pandas: pip install pandas") from e
    return pd.DataFrame({k: v for k, v in columns.items() if np.ndim(v) == 1})


class Run:
    """One run of one model on one scenario (what `bendprop simulate` writes, in memory).

    Attributes (SI units):
      model: "rom" or "full".
      scenario: the `Scenario` that was run (its horizon is the run's).
      t_end: requested horizon [s]; t_reached: time reached [s].
      stop_reason: "completed", "mass_matrix_singular" (ROM: det M(q) <= threshold, the
        paper's natural end) or "diverged" (then `simulate` raised SimulationError with this
        run as `err.run`); stop_detail: what stopped it, in words.
      states: dict of float64 arrays, the columns of states.csv, one entry per output sample:
        t [s], mu [m], eps [1/m], peak_kappa [1/m], s_peak [m], tip_x [m], tip_y [m],
        kinetic [J], elastic [J] (V^e), muscle [J] (V^r), dissipated [J] (since t = 0),
        muscle_work [J] (since t = 0). For the full rod, mu and eps are the least-squares
        projection of its curvature onto phi(s; mu, eps) with the scenario's gain k (NaN
        where the projection failed).
      curvature: dict t [s], s [m], kappa [1/m]: curvature.csv, long form (one row per
        sample of each snapshot at the scenario's snapshot times).
      shape: dict t [s], s [m], x [m], y [m]: shape.csv, long form.
      summary: dict, summary.json (steps, wall_seconds, max_peak_kappa, ...; output_seconds
        is 0 because nothing was written).
      activation_calls: calls of a Python activation (0 without one).
    """

    def __init__(self, native: "_native.NativeRun"):
        self._native = native
        self.model: str = native.model
        self.scenario: Scenario = native.scenario
        self.t_end: float = native.t_end
        self.t_reached: float = native.t_reached
        self.stop_reason: str = native.stop_reason
        self.stop_detail: str = native.stop_detail
        self.activation_calls: int = native.activation_calls
        self.states: Dict[str, np.ndarray] = native.states()
        self.curvature: Dict[str, np.ndarray] = native.curvature()
        self.shape: Dict[str, np.ndarray] = native.shape()
        self.summary: Dict[str, Any] = json.loads(native.summary_json())

    def to_pandas(self, what: str = "states"):
        """`states` (default), `curvature` or `shape` as a pandas DataFrame (needs pandas)."""
        if what not in ("states", "curvature", "shape"):
            raise _input_error("what", f"use 'states', 'curvature' or 'shape', got {what!r}")
        return to_pandas(getattr(self, what))

    def snapshots(self) -> List[Tuple[float, np.ndarray, np.ndarray]]:
        """The shape snapshots as (t [s], x [m], y [m]) tuples, in time order."""
        t = self.shape["t"]
        out = []
        for ti in np.unique(t):
            m = t == ti
            out.append((float(ti), self.shape["x"][m], self.shape["y"][m]))
        return out

    def write(self, dir: PathLike, figures: bool = False) -> None:
        """Writes the run folder `bendprop simulate` writes (states.csv, curvature.csv,
        shape.csv, scenario.toml, summary.json; SVG figures with `figures=True`) into `dir`,
        staged: the folder appears complete or not at all. Refused (InputError, field `out`)
        for a run with a Python activation, which its scenario.toml could not reproduce."""
        self._native.write(os.fspath(dir), figures)

    def __repr__(self) -> str:
        return (
            f"Run(model={self.model!r}, scenario={self.scenario.name!r}, "
            f"stop_reason={self.stop_reason!r}, t_reached={self.t_reached:g} s, "
            f"samples={len(self.states['t'])})"
        )


def _activation_args(activation, fd_step, breakpoints):
    bp = [float(b) for b in breakpoints] if breakpoints is not None else []
    return dict(activation=activation, fd_step=float(fd_step), breakpoints=bp)


def _raise_if_diverged(run: Run) -> None:
    if run.stop_reason == "diverged":
        err = SimulationError(
            f"{run.model} run of {run.scenario.name!r} diverged at t = {run.t_reached:g} s: "
            f"{run.stop_detail}"
        )
        err.run = run
        raise err


def simulate(
    scenario: ScenarioLike,
    model: str = "rom",
    t_end: Optional[float] = None,
    *,
    activation: Optional[Activation] = None,
    fd_step: float = 1e-6,
    breakpoints: Sequence[float] = (),
    out: Optional[PathLike] = None,
    figures: bool = False,
) -> Run:
    """Runs one model on a scenario: `bendprop simulate --model MODEL` in memory.

    Args:
      scenario: a `Scenario` or the name of a built-in one ("bend-propagation", ...).
      model: "rom" (reduced-order model in (mu, eps), Dormand-Prince 5(4) by default) or
        "full" (the Cosserat rod, N = 100 elements, position Verlet at dt = 1e-5 s by default;
        projected onto (mu, eps) at every output sample).
      t_end: horizon [s] replacing the scenario's (snapshot times beyond it dropped, t_end
        added as the last one: the CLI's --t-end). None keeps the scenario's.
      activation: a Python callable u(s, t) replacing the scenario's stiffening wave in either
        model: s is a float64 array of arc lengths [m] (all nodes of the model at once), t the
        time [s]; it returns u in [0, 1] (an array of len(s), or a scalar for a uniform u) or
        a pair (u, du_dt) with du/dt [1/s]. Called once per evaluation with the whole node
        array; without du_dt it is called three times (du/dt by central differences
        (u(t + h) - u(t - h)) / (2 h), h = fd_step). This is the slow path: one Python call
        per stage (measured about 0.15 ms on the full rod, against about 3 us for a whole
        built-in step), so a 1.25 s full-rod run with a Python activation costs about 20 s;
        prefer the ROM (0.5 s of ROM: 1,809 calls, 0.44 s), or the scenario's wave.
      fd_step: h [s] of the central differences above (default 1e-6 s).
      breakpoints: times [s], increasing, where the activation has a kink in t (the ROM's
        adaptive integrator stops there instead of stepping across).
      out: if given, the run folder is also written there, as the CLI writes it (staged:
        complete or absent). Not with a Python activation.
      figures: with `out`, also the SVG figures.

    Returns a `Run` (states, curvature, shape, summary, stop_reason).

    Raises InputError (a ValueError naming the field, e.g. `model`, `t_end`,
    `numerics.rtol`, `activation`) for bad input; SimulationError when the run diverged
    (`err.run` holds the run up to its last finite sample); KeyboardInterrupt on Ctrl-C;
    whatever the activation raised, unchanged.
    """
    native = _native.simulate(
        scenario,
        model,
        None if t_end is None else float(t_end),
        out=None if out is None else os.fspath(out),
        figures=figures,
        **_activation_args(activation, fd_step, breakpoints),
    )
    run = Run(native)
    _raise_if_diverged(run)
    return run


class Comparison:
    """Both models on one scenario and their differences (`bendprop compare` in memory).

    Attributes:
      rom, full: the two `Run`s (the full rod projected onto (mu, eps)).
      diff: dict over the common time range, at the ROM's sample times (the full rod
        interpolated linearly): t_common [s], samples_compared, mu_rms [m], mu_max_abs [m],
        eps_rms [1/m], eps_max_abs [1/m] (the keys of comparison.json).
    """

    def __init__(self, rom: Run, full: Run, diff: Dict[str, float]):
        self.rom = rom
        self.full = full
        self.diff = diff

    def __repr__(self) -> str:
        return (
            f"Comparison(scenario={self.rom.scenario.name!r}, mu_rms={1e3 * self.diff['mu_rms']:.3f} mm, "
            f"eps_rms={self.diff['eps_rms']:.3f} 1/m)"
        )


def compare(
    scenario: ScenarioLike,
    t_end: Optional[float] = None,
    *,
    activation: Optional[Activation] = None,
    fd_step: float = 1e-6,
    breakpoints: Sequence[float] = (),
) -> Comparison:
    """Runs the ROM and the full rod on `scenario` and compares mu(t), eps(t)
    (`bendprop compare` in memory). Arguments as for `simulate`. Raises SimulationError
    (with `err.comparison`) when either run diverged."""
    rom, full, diff = _native.compare(
        scenario,
        None if t_end is None else float(t_end),
        **_activation_args(activation, fd_step, breakpoints),
    )
    c = Comparison(Run(rom), Run(full), diff)
    for r in (c.rom, c.full):
        if r.stop_reason == "diverged":
            err = SimulationError(
                f"compare: the {r.model} run diverged at t = {r.t_reached:g} s: {r.stop_detail}"
            )
            err.comparison = c
            err.run = r
            raise err
    return c


Grid = Union[Tuple[float, float, int], str, float]
"""A grid: (A, B, N) = N values from A to B inclusive, the CLI's "A:B:N", or one value."""


def _grid(name: str, g: Grid) -> Tuple[float, float, int]:
    if isinstance(g, str):
        parts = g.split(":")
        if len(parts) != 3:
            raise _input_error(name, f"`{g}`: need three fields (expected A:B:N, e.g. 0.1:2.0:20)")
        try:
            return (float(parts[0]), float(parts[1]), int(parts[2]))
        except ValueError:
            raise _input_error(name, f"`{g}` is not A:B:N (numbers, then a count)") from None
    if np.isscalar(g):
        return (float(g), float(g), 1)
    try:
        a, b, n = g
    except (TypeError, ValueError):
        raise _input_error(name, f"give (A, B, N), 'A:B:N' or one value, got {g!r}") from None
    if int(n) != n:
        raise _input_error(name, f"N must be a whole count, got {n!r}")
    return (float(a), float(b), int(n))


class SweepMap:
    """The ROM's control map (paper Fig. 6; `bendprop sweep` in memory).

    Attributes:
      v0_over_L0: (n_v0,) front speeds v0/L0 [1/s]; beta0: (n_beta0,) activation levels [-].
      min_eps: (n_v0, n_beta0) min eps [1/m] over each cell's horizon (front at the tip,
        t = L0/v0, or the ROM's stop; or the fixed t_end).
      t_reached: (n_v0, n_beta0) [s]; stop_reason, stop_detail: (n_v0, n_beta0) arrays of str.
      wall_seconds: wall time of the map [s].
    """

    def __init__(self, d: Dict[str, Any]):
        self.v0_over_L0: np.ndarray = d["v0_over_L0"]
        self.beta0: np.ndarray = d["beta0"]
        self.min_eps: np.ndarray = d["min_eps"]
        self.t_reached: np.ndarray = d["t_reached"]
        self.stop_reason: np.ndarray = np.array(d["stop_reason"], dtype=str)
        self.stop_detail: np.ndarray = np.array(d["stop_detail"], dtype=object)
        self.wall_seconds: float = d["wall_seconds"]

    def columns(self) -> Dict[str, np.ndarray]:
        """phase.csv's columns (v0-major rows): v0_over_L0, beta0, min_eps, t_reached,
        stop_reason."""
        v, b = np.meshgrid(self.v0_over_L0, self.beta0, indexing="ij")
        return {
            "v0_over_L0": v.ravel(),
            "beta0": b.ravel(),
            "min_eps": self.min_eps.ravel(),
            "t_reached": self.t_reached.ravel(),
            "stop_reason": self.stop_reason.ravel(),
        }

    def to_pandas(self):
        """phase.csv as a pandas DataFrame (needs pandas)."""
        return to_pandas(self.columns())

    def __repr__(self) -> str:
        return f"SweepMap({self.min_eps.shape[0]} x {self.min_eps.shape[1]} cells, {self.wall_seconds:.2f} s)"


def sweep(
    scenario: ScenarioLike = "bend-propagation",
    v0: Grid = (0.1, 2.0, 20),
    beta0: Grid = (0.0, 1.0, 21),
    t_end: Optional[float] = None,
    jobs: Optional[int] = None,
    *,
    out: Optional[PathLike] = None,
    figures: bool = False,
    eps_bend: float = 57.0,
) -> SweepMap:
    """The ROM's control map min eps over (v0/L0, beta0): `bendprop sweep` in memory.

    Every cell runs the ROM of `scenario` with alpha(t) = v0 t, beta(t) = beta0 (the rest of
    the scenario unchanged) until the front reaches the tip (t = L0/v0) or the ROM stops; a
    fixed `t_end` [s] replaces that horizon. Cells are independent of `jobs` (threads; None:
    all cores).

    Args:
      v0: v0/L0 grid [1/s]: (A, B, N) (N values from A to B inclusive), "A:B:N", or one value.
      beta0: beta0 grid [-], the same forms.
      out: if given, phase.csv, scenario.toml, summary.json (and phase.svg with
        `figures=True`, contour at eps_bend [1/m]) are written there as the CLI writes them.

    Returns a `SweepMap` (min_eps as an (n_v0, n_beta0) array, stop reasons). A cell whose run
    failed keeps its stop reason; the map goes on. Raises InputError for a bad grid
    (field `v0`, `beta0`, `t_end`, `jobs`), KeyboardInterrupt on Ctrl-C.
    """
    return SweepMap(
        _native.sweep(
            scenario,
            _grid("v0", v0),
            _grid("beta0", beta0),
            None if t_end is None else float(t_end),
            jobs,
            out=None if out is None else os.fspath(out),
            figures=figures,
            eps_bend=float(eps_bend),
        )
    )


def _float_array(name: str, a, ndim: Tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _input_error(name, f"not an array of numbers ({e})") from None
    if arr.ndim not in ndim:
        raise _input_error(
            name,
            f"must have {' or '.join(str(n) for n in ndim)} dimension(s), got shape {arr.shape}"
        )
    return arr


def project(
    s,
    kappa,
    k: float = 1.2,
    fit_k: bool = False,
    *,
    t=None,
    warm_start: bool = False,
) -> Dict[str, np.ndarray]:
    """Least-squares projection of curvature profiles onto phi(s; mu, eps) = k eps / (1 + (eps
    (s - mu))^2) (the paper's eq. fit-kappa), vectorised over profiles: `bendprop fit
    curvature` on arrays.

    Minimises sum_i w_i (kappa_i - phi(s_i; mu, eps))^2 with trapezoid weights w_i from s, by
    bounded Levenberg-Marquardt; the profiles run in parallel (all cores).

    Args:
      s: (n,) arc lengths [m], strictly increasing, >= 0, n >= 4.
      kappa: (frames, n) curvature [1/m], one profile per row (e.g. a PyElastica rod's
        curvature history), or (n,) for one profile.
      k: the fixed gain [-] (default 1.2, the paper's); fit_k=True fits k as a third
        parameter instead.
      t: (frames,) times [s] for the `t` column (default: the row index; NaN for a 1-D kappa,
        the CLI's empty t of a single profile).
      warm_start: False (default): every profile from its automatic initial guess, in
        parallel; the result of each row equals `project(s, kappa[i])` exactly. True: the CLI's
        `fit curvature` on a t,s,kappa file: each profile warm-started from the previous
        converged one, in order (one thread; t must not decrease).

    Returns a dict of (frames,) arrays with the columns of fit.csv: t [s], mu [m], eps [1/m],
    k [-], residual_rms [1/m] (sqrt(sum w r^2 / sum w)); a profile that could not be fitted
    (flat, not positive, two peaks, unexplained, not converged) has NaN there and its reason
    in `error` (a list of str, "" where fitted).

    Raises InputError naming `s`, `kappa`, `t` or `k` for bad input.
    """
    s_arr = _float_array("s", s, (1,))
    single = np.ndim(kappa) == 1
    kap = _float_array("kappa", kappa, (1, 2))
    if single:
        kap = kap.reshape(1, -1)
    if t is None:
        t_arr = np.full(kap.shape[0], np.nan) if single else np.arange(kap.shape[0], dtype=np.float64)
    else:
        t_arr = _float_array("t", t, (0, 1)).reshape(-1)
    return _native.project(s_arr, kap, t_arr, k=float(k), fit_k=bool(fit_k), warm_start=bool(warm_start))


def fit_points(
    t,
    x,
    y,
    k: float = 1.2,
    fit_k: bool = False,
    *,
    length: float = 0.2,
    method: str = "model",
) -> Dict[str, Any]:
    """Arm reconstruction from labelled centreline points per frame: `bendprop fit points`
    on arrays.

    Args:
      t, x, y: one entry per point (the t,x,y file's columns): frame time [s] (consecutive
        equal t form a frame, t non-decreasing) and position [m], points of each frame
        ordered from base to tip (>= 4 per frame, none repeating the previous one). Or x, y
        as (frames, points) arrays with t of length frames.
      k: fixed gain [-] (default 1.2); fit_k=True fits it.
      length: arc length L of the arm [m] (default 0.2).
      method: "model" (default: the ansatz's centreline, base at the first point, base angle
        free, fitted to the points) or "spline" (smoothing spline -> curvature ->
        projection).

    Returns a dict: `fit` (t [s], mu [m], eps [1/m], k, residual_rms [m] per frame, as
    fit.csv; NaN and `error` for a frame that failed), `curvature` (t, s [m], kappa [1/m]) and
    `shape` (t, s, x [m], y [m]) of the reconstructed arms (the CLI's curvature.csv and
    shape.csv), `warnings` (list of str).
    """
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    ta = np.asarray(t, dtype=np.float64)
    if xa.ndim == 2:
        if ya.shape != xa.shape or ta.shape != (xa.shape[0],):
            raise _input_error(
                "x/y",
                f"with (frames, points) arrays x and y need equal shapes and t one time per frame; "
                f"got x {xa.shape}, y {ya.shape}, t {ta.shape}"
            )
        ta = np.repeat(ta, xa.shape[1])
        xa, ya = xa.ravel(), ya.ravel()
    return _native.fit_points(
        _float_array("t", ta, (1,)),
        _float_array("x", xa, (1,)),
        _float_array("y", ya, (1,)),
        k=float(k),
        fit_k=bool(fit_k),
        length=float(length),
        method=method,
    )


# The control problems (imports Run and the helpers above).
from . import control  # noqa: E402
