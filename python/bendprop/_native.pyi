"""Type stubs of the native module bendprop._native (PyO3). Users call the wrappers in
`bendprop` (documented there); these are the raw functions they call."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union
import os

import numpy as np
import numpy.typing as npt

__version__: str
STATES_COLUMNS: List[str]
BUILTIN_SCENARIOS: List[str]

class InputError(ValueError):
    """Bad input; the message names the field."""

    field: Optional[str]
    line: Optional[int]
    file: Optional[str]

class SimulationError(RuntimeError):
    """A run that diverged or could not be done."""

class Scenario:
    """Every parameter of a run (SI units); immutable, `replace` returns an edited copy."""

    @staticmethod
    def builtin(name: str) -> "Scenario": ...
    @staticmethod
    def builtin_names() -> List[str]: ...
    @staticmethod
    def from_toml(text_or_path: Union[str, "os.PathLike[str]"]) -> "Scenario": ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def replace(self, **sections: Any) -> "Scenario": ...
    def with_t_end(self, t: float) -> "Scenario": ...
    def validate(self) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def t_end(self) -> float:
        """Simulated horizon [s]."""
    @property
    def output_interval(self) -> float:
        """Interval between output samples [s]."""
    @property
    def snapshot_times(self) -> List[float]:
        """Snapshot times [s]."""
    @property
    def length(self) -> float:
        """Arm length L0 [m]."""
    def __eq__(self, other: object) -> bool: ...

class NativeRun:
    @property
    def model(self) -> str: ...
    @property
    def scenario_name(self) -> str: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def t_end(self) -> float: ...
    @property
    def t_reached(self) -> float: ...
    @property
    def stop_reason(self) -> str: ...
    @property
    def stop_detail(self) -> str: ...
    @property
    def activation_calls(self) -> int: ...
    def states(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    def curvature(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    def shape(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    def summary_json(self) -> str: ...
    def write(self, dir: str, figures: bool = False) -> None: ...

def simulate(
    scenario: Union[Scenario, str],
    model: str = "rom",
    t_end: Optional[float] = None,
    activation: Optional[Callable[..., Any]] = None,
    fd_step: float = 1e-6,
    breakpoints: Sequence[float] = ...,
    out: Optional[str] = None,
    figures: bool = False,
) -> NativeRun: ...
def compare(
    scenario: Union[Scenario, str],
    t_end: Optional[float] = None,
    activation: Optional[Callable[..., Any]] = None,
    fd_step: float = 1e-6,
    breakpoints: Sequence[float] = ...,
) -> Tuple[NativeRun, NativeRun, Dict[str, float]]: ...
def sweep(
    scenario: Union[Scenario, str],
    v0: Tuple[float, float, int] = (0.1, 2.0, 20),
    beta0: Tuple[float, float, int] = (0.0, 1.0, 21),
    t_end: Optional[float] = None,
    jobs: Optional[int] = None,
    out: Optional[str] = None,
    figures: bool = False,
    eps_bend: float = 57.0,
) -> Dict[str, Any]: ...
def project(
    s: npt.NDArray[np.float64],
    kappa: npt.NDArray[np.float64],
    t: npt.NDArray[np.float64],
    k: float = 1.2,
    fit_k: bool = False,
    warm_start: bool = False,
) -> Dict[str, Any]: ...
def fit_points(
    t: npt.NDArray[np.float64],
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    k: float = 1.2,
    fit_k: bool = False,
    length: float = 0.2,
    method: str = "model",
) -> Dict[str, Any]: ...
def control_track(
    scenario: Union[Scenario, str],
    target: Union[
        str,
        Tuple[
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
            Optional[npt.NDArray[np.float64]],
            Optional[npt.NDArray[np.float64]],
        ],
    ],
    family: str = "pwl",
    knots: int = 8,
    smoothness: float = 0.0,
    rtol: float = 1e-8,
    max_iter: int = 30,
    out: Optional[str] = None,
    figures: bool = False,
) -> Dict[str, Any]:
    """`bendprop control track`: a dict with converged, reason, iterations, objective,
    wall_seconds [s], controls (t [s], alpha [m], beta [-]), parameters, history (the
    iterations.csv columns), summary_json, rom and full (NativeRun)."""

def control_deliver(
    scenario: Union[Scenario, str],
    s_target: float,
    t_final: float,
    eps_min: float,
    family: str = "pwl",
    knots: int = 8,
    rtol: float = 1e-8,
    max_iter: int = 200,
    out: Optional[str] = None,
    figures: bool = False,
    method: str = "sqp",
) -> Dict[str, Any]:
    """`bendprop control deliver`: the keys of `control_track`, objective = effort [m s],
    and effort [m s], mu_final [m], eps_min [1/m] (the ROM's)."""

#: mpc.csv's columns (control::report::MPC_COLUMNS).
MPC_COLUMNS: List[str]

def control_mpc(
    scenario: Union[Scenario, str],
    target: Union[
        str,
        Tuple[
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
            npt.NDArray[np.float64],
            Optional[npt.NDArray[np.float64]],
            Optional[npt.NDArray[np.float64]],
        ],
    ],
    interval: float = 0.05,
    horizon: float = 0.2,
    knots: int = 4,
    iterations: int = 1,
    rtol: float = 1e-6,
    out: Optional[str] = None,
    figures: bool = False,
) -> Dict[str, Any]:
    """`bendprop control mpc`: the keys of `control_track` (controls = the applied history,
    full = the closed loop, rom = the ROM run of the applied history) and steps (the mpc.csv
    columns)."""
