"""hoop: electromagnetic deployment of current-carrying coils (Biot-Savart self-force, flexible
and rigid coil dynamics), the Rust library with NumPy arrays in and out.

Units are SI throughout: m, A, N, T, H, s, kg, N/m. See docs/python.md.
"""

import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
MU0: float
"""Vacuum permeability mu0 in H/m (4e-7 pi)."""

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]
Value = Union[bool, int, float, str, Sequence[Any], Mapping[str, Any]]

def self_force(
    nodes: ArrayLike,
    current: float,
    wire_radius: float,
    *,
    order: int = 2,
    exclusion: str = "cutoff",
    summation: str = "auto",
) -> FloatArray:
    """Self-force on each node of a closed coil, in N: an (N, 3) float64 array.

    nodes: (N, 3) nodes of the loop in m (closed, N >= 3). current: effective current n*I in A.
    wire_radius: winding-bundle radius a in m (cutoff l = (a/2) e^(3/4), the ring's hoop tension
    mu0 I^2/4pi (ln(8R/a) - 3/4)). order: Gauss points per segment. exclusion: "cutoff" or
    "neighbours:K" (legacy). summation: "auto" (the tree code above a few thousand nodes),
    "direct" or "tree", a tolerance as "tree:1e-8" (relative RMS error of the far field,
    default 1e-6). Raises ValueError for bad input (fewer than 3 nodes, a non-finite
    or repeated node, wire_radius <= 0, ...)."""

def field(
    nodes: ArrayLike, current: float, points: ArrayLike, *, summation: str = "auto"
) -> FloatArray:
    """Flux density B in T of a closed coil (nodes (N, 3) in m, effective current in A) at
    points ((M, 3) in m): an (M, 3) float64 array. summation: as in self_force."""

def mutual_force(
    nodes_a: ArrayLike,
    current_a: float,
    nodes_b: ArrayLike,
    current_b: float,
    *,
    order: int = 2,
    about: Optional[ArrayLike] = None,
    summation: str = "auto",
) -> Tuple[FloatArray, FloatArray]:
    """(force, torque) on coil A from coil B: two (3,) float64 arrays in N and N m, the torque
    about `about` (m; default A's centroid). Nodes in m, effective currents in A. summation: as
    in self_force."""

def inductance(nodes: ArrayLike, wire_radius: float, *, order: int = 2) -> float:
    """Self-inductance in H of a closed one-turn coil (nodes (N, 3) in m, bundle radius in m);
    a ring gives mu0 R (ln(8R/a) - 7/4). Multiply by n^2 for n turns."""

def mutual_inductance(
    nodes_a: ArrayLike, nodes_b: ArrayLike, *, order: int = 2, summation: str = "auto"
) -> float:
    """Mutual inductance in H of two closed one-turn coils (nodes in m), Neumann's formula.
    summation: as in self_force."""

class Scenario:
    """A scenario (the TOML contract of `hoop run`), SI units throughout."""

    @staticmethod
    def from_toml(path_or_text: Union[PathLike, str]) -> "Scenario":
        """Read a .toml file (a path, or a str naming an existing file or ending in .toml) or
        TOML text. Raises OSError for an unreadable file, ValueError for an invalid scenario."""
    def set(self, key: str, value: Optional[Value] = None) -> None:
        """Override a key in place as `--set KEY=VALUE` ("coil.nodes", "coil[1].current" in A,
        "tethers.stiffness" in N/m, "solver.t_end" in s); or set("KEY=VALUE"). ValueError (the
        scenario unchanged) when the result is invalid."""
    def to_toml(self) -> str:
        """The scenario with its overrides, as TOML text."""
    def to_dict(self) -> Dict[str, Any]:
        """The scenario with its overrides, as a dict."""
    def copy(self) -> "Scenario":
        """An independent copy."""
    def __copy__(self) -> "Scenario": ...
    def __deepcopy__(self, memo: Any) -> "Scenario": ...
    @property
    def mode(self) -> str:
        """"expand", "separate", "unfold" or "free"."""
    @property
    def source(self) -> str:
        """The file path, "<preset NAME>" or "<string>"."""
    @property
    def overrides(self) -> List[str]:
        """The overrides applied so far, as "KEY=VALUE" lines."""

def preset(name: str, overrides: Optional[Mapping[str, Value]] = None) -> Scenario:
    """A built-in scenario ("separate-baseline", "unfold-baseline", "free-baseline") with
    overrides as a dict of --set keys, e.g. {"coil.nodes": 64}."""

def params(scenario: Union[Scenario, PathLike, str]) -> Dict[str, float]:
    """The dimensionless groups of a rigid scenario (seed Table 8), name -> value."""

def force_report(scenario: Union[Scenario, PathLike, str]) -> Dict[str, Any]:
    """What `hoop force --json` prints: {"coils": [{name, nodes, perimeter_m, current_eff_a,
    force (N), torque (N m), mean_tension_n, node_force (N), ...}, ...]}."""

def modes(
    scenario: Union[Scenario, PathLike, str], *, count: int = 12, current_fraction: float = 1.0
) -> Dict[str, Any]:
    """Small vibrations about the deployed circle, as `hoop modes --json` for one current:
    {nodes, current_a (A), current_mode, radius_m, mean_tension_n (N), residual_force_n,
    residual_rel, dofs, modes: [{eigenvalue_rad2_s2, frequency_hz, growth_rate_1_s, kind,
    out_of_plane_fraction, wavenumber, wavenumber_share, twist_rad_per_m}, ...], x: (nodes, 3) array (m),
    shapes: (count, nodes, 3) array, mass-normalised}."""

class Result:
    """A run's result."""

    status: str
    """"finished", "interrupted" or "diverged"."""
    message: Optional[str]
    """Why the run did not finish."""
    summary: Dict[str, Any]
    """The summary.json keys (SI units; e.g. summary["final"]["separation_m"] in m)."""
    timeseries: Dict[str, FloatArray]
    """The timeseries.csv columns, 1-D float64 arrays (t in s, separation_m in m, ...)."""
    positions: FloatArray
    """Node positions in m of every output frame: (frames, nodes, 3) float64 (positions.npy)."""
    out: Optional[str]
    """The run folder, when written to one."""

def run(
    scenario: Union[Scenario, PathLike, str],
    out: Optional[PathLike] = None,
    progress: Union[None, bool, Callable[[float, float], Any]] = None,
    *,
    force: bool = False,
) -> Result:
    """Simulate a scenario as `hoop run` (in memory, or into the folder `out`). progress: True
    for a bar (tqdm when installed) or a callable f(t, t_end) in s. The GIL is released;
    Ctrl-C raises KeyboardInterrupt with the partial Result as its .result (frames kept)."""

def resume(
    out: PathLike,
    t_end: Optional[float] = None,
    progress: Union[None, bool, Callable[[float, float], Any]] = None,
) -> Result:
    """Continue the run in the folder `out` from its checkpoint, as `hoop run --resume OUT`;
    t_end (s): a later end time for a run that ended at its t_end (--t-end)."""

def sweep(
    sweep_toml: PathLike,
    out: PathLike,
    jobs: Optional[int] = None,
    *,
    overrides: Optional[Mapping[str, Value]] = None,
    frame: Optional[bool] = None,
) -> Any:
    """Run a sweep as `hoop sweep SWEEP.toml --out OUT --jobs J`; the results.csv table as a
    dict of 1-D arrays, or a pandas DataFrame when pandas is installed (frame=None)."""

RunSpec = Dict[str, Any]
"""One run of a sweep (hoop.sweep_plan): index (int), values (List[float], the axis values in
the SI units of the results.csv columns), sets (List[str], its --set overrides), base_toml
(str), base_path (str), and the sweep's keys (Tuple[str, ...]), shape (Tuple[int, ...]),
runs (int), combine ("product" | "zip"), mode ("rigid" | "expand"). Plain data: it pickles."""

RunResult = Dict[str, Any]
"""A run done (hoop.run_spec): index (int), row (str, the results.csv line), status
("finished" | "diverged"), metrics (Dict[str, None | bool | int | float | str] by column:
deployment_time_s in s, separation_m in m, hinge_angle_deg in degrees, steps, ...; None
where the CSV cell is empty), and the spec's keys, shape, runs, combine, mode."""

def sweep_plan(sweep_toml: PathLike, overrides: Optional[Mapping[str, Value]] = None) -> List[RunSpec]:
    """The runs of `hoop sweep SWEEP.toml [--set ...]` as picklable specs, in run order, for any
    executor (concurrent.futures, Dask, Ray); every run's scenario is checked first."""

def run_spec(spec: RunSpec) -> RunResult:
    """Run one spec of sweep_plan, no files written: the same simulation as that run of
    `hoop sweep`, so its row is the CLI's byte for byte. The GIL is released."""

def sweep_collect(results: Sequence[RunResult], out: Optional[PathLike] = None) -> str:
    """results.csv from run_spec results (any order; a repeated run must have the same row), as
    `hoop sweep` writes it; with out (a folder): also writes OUT/results.csv and, when a product
    sweep is complete, the .npy grids (not sweep.json). Returns the text."""
