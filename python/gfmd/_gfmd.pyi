"""Type stubs of the native module gfmd._gfmd (re-exported by gfmd). The manual of each
function is its docstring: help(gfmd.relax)."""

from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from typing import Any, Literal, Optional, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str
LATTICE_MODULUS: float
"""E' = 8/3: the effective modulus of the lattice units (λ = μ = 1)."""

F64 = npt.NDArray[np.float64]
Heights = npt.ArrayLike
Solver = Literal["bccg", "cg", "fire", "gfmd"]
Boundary = Literal["periodic", "free"]

class ConvergenceError(RuntimeError):
    """A solve that did not reach its tolerance within max_iter iterations."""

class RelaxResult:
    """The solved contact at one load (gfmd-relax's pressure.npy and summary.csv)."""

    @property
    def pressure(self) -> F64:
        """Contact pressure (ny, nx), in the modulus' unit; zero off contact."""
    @property
    def displacement(self) -> F64:
        """Sheet position z = u + c (ny, nx), in the heights' unit."""
    @property
    def gap(self) -> F64:
        """Gap g = z − h ≥ 0 (ny, nx), in the heights' unit."""
    @property
    def iterations(self) -> int: ...
    @property
    def residual(self) -> float: ...
    @property
    def area_fraction(self) -> float:
        """A/A0."""
    @property
    def seconds(self) -> float: ...
    @property
    def mean_pressure(self) -> float: ...
    @property
    def contact_nodes(self) -> int: ...
    @property
    def summary(self) -> dict[str, Any]:
        """summary.csv's row: n, nx, ny, mean_pressure, area_fraction, contact_nodes,
        iterations, residual, tol, seconds, solver, modulus, boundary, kernel, thickness,
        approach (given, or with adhesion under a load the one found), time_step,
        operator_applications, point_updates, coarse_applications, rms_slope,
        reduced_pressure, kappa, ranks, exchange_seconds, hardness, plastic_fraction,
        adhesion, work, range, attractive_fraction (None where empty)."""

def surface(
    n: Optional[int] = None,
    hurst: Optional[float] = None,
    qs: Optional[float] = None,
    rms_slope: Optional[float] = None,
    seed: int = 1,
    ql: float = 1.0,
    *,
    nx: Optional[int] = None,
    ny: Optional[int] = None,
    rms_height: Optional[float] = None,
) -> F64:
    """gen-surface: a self-affine surface, float64 (ny, nx), lattice units."""

def read_surface(
    path: Union[str, PathLike[str]],
    channel: Optional[str] = None,
    align_rows: Optional[Literal["median", "mean", "poly"]] = None,
    fill: bool = False,
    detrend: Optional[Literal["mean", "plane", "curvature"]] = None,
    *,
    format: Optional[str] = None,
    pixel_size: Optional[float] = None,
    unit: Optional[str] = None,
    skip_header: Optional[int] = None,
    align_degree: int = 1,
    scan_axis: Optional[Literal["x", "y"]] = None,
    crop: Optional[Sequence[int]] = None,
    resample: Optional[str] = None,
    lowpass: Optional[float] = None,
    tip_radius: Optional[float] = None,
    reliable_only: bool = False,
) -> tuple[F64, dict[str, Any]]:
    """import-surface: heights in metres and a dict of dx, dy, unit, periodic, source,
    provenance."""

def stats(
    heights: Heights,
    *,
    dx: float = 1.0,
    dy: Optional[float] = None,
    unit: str = "a",
    periodic: bool = True,
    bins_per_decade: int = 10,
    band: Optional[tuple[float, float]] = None,
) -> dict[str, Any]:
    """surface-stats: its CSV row as a dict."""

@overload
def relax(
    heights: Heights,
    pressure: float,
    approach: None = None,
    solver: Solver = "bccg",
    tol: float = 1e-8,
    modulus: float = ...,
    boundary: Boundary = "periodic",
    *,
    dx: float = 1.0,
    dy: Optional[float] = None,
    max_iter: int = 200000,
    step_factor: float = 1.0,
    progress: Optional[Callable[[int, float], object]] = None,
    progress_interval: float = 0.1,
    hardness: Optional[float] = None,
    kernel: Literal["continuum", "lattice"] = "continuum",
    thickness: Optional[float] = None,
    poisson: Optional[float] = None,
    adhesion: Optional[Literal["exp", "dugdale"]] = None,
    work: Optional[float] = None,
    range: Optional[float] = None,
) -> RelaxResult: ...
@overload
def relax(
    heights: Heights,
    pressure: Sequence[float],
    approach: None = None,
    solver: Solver = "bccg",
    tol: float = 1e-8,
    modulus: float = ...,
    boundary: Boundary = "periodic",
    *,
    dx: float = 1.0,
    dy: Optional[float] = None,
    max_iter: int = 200000,
    step_factor: float = 1.0,
    progress: Optional[Callable[[int, float], object]] = None,
    progress_interval: float = 0.1,
    hardness: Optional[float] = None,
    kernel: Literal["continuum", "lattice"] = "continuum",
    thickness: Optional[float] = None,
    poisson: Optional[float] = None,
    adhesion: Optional[Literal["exp", "dugdale"]] = None,
    work: Optional[float] = None,
    range: Optional[float] = None,
) -> list[RelaxResult]: ...
@overload
def relax(
    heights: Heights,
    pressure: None = None,
    *,
    approach: float,
    solver: Solver = "bccg",
    tol: float = 1e-8,
    modulus: float = ...,
    boundary: Boundary = "periodic",
    dx: float = 1.0,
    dy: Optional[float] = None,
    max_iter: int = 200000,
    step_factor: float = 1.0,
    progress: Optional[Callable[[int, float], object]] = None,
    progress_interval: float = 0.1,
    hardness: Optional[float] = None,
    kernel: Literal["continuum", "lattice"] = "continuum",
    thickness: Optional[float] = None,
    poisson: Optional[float] = None,
    adhesion: Optional[Literal["exp", "dugdale"]] = None,
    work: Optional[float] = None,
    range: Optional[float] = None,
) -> RelaxResult: ...
@overload
def relax(
    heights: Heights,
    pressure: None = None,
    *,
    approach: Sequence[float],
    solver: Solver = "bccg",
    tol: float = 1e-8,
    modulus: float = ...,
    boundary: Boundary = "periodic",
    dx: float = 1.0,
    dy: Optional[float] = None,
    max_iter: int = 200000,
    step_factor: float = 1.0,
    progress: Optional[Callable[[int, float], object]] = None,
    progress_interval: float = 0.1,
    hardness: Optional[float] = None,
    kernel: Literal["continuum", "lattice"] = "continuum",
    thickness: Optional[float] = None,
    poisson: Optional[float] = None,
    adhesion: Optional[Literal["exp", "dugdale"]] = None,
    work: Optional[float] = None,
    range: Optional[float] = None,
) -> list[RelaxResult]: ...
def label(
    contact: npt.ArrayLike, periodic: bool = True, *, threshold: float = 0.0
) -> npt.NDArray[np.uint32]:
    """hk-label: uint32 labels, 0 = no contact, 1 … K."""

def clusters(
    labels: npt.ArrayLike,
    pressure: Heights,
    heights: Optional[Heights] = None,
    *,
    periodic: bool = True,
    dx: float = 1.0,
    dy: Optional[float] = None,
) -> dict[str, np.ndarray]:
    """cluster-stats -o: cluster, nodes, area, load, max_pressure, perimeter, centroid_x,
    centroid_y, mean_height."""

def hertz_fraction(
    clusters: Union[Mapping[str, npt.ArrayLike], npt.ArrayLike],
    load: Optional[npt.ArrayLike] = None,
    *,
    a_real: Optional[float] = None,
    roughness_ratio: Optional[float] = None,
    lambda_s: Optional[float] = None,
    min_clusters: int = 5,
    bootstrap: int = 200,
    seed: int = 1,
    allow_too_few: bool = False,
) -> dict[str, np.ndarray]:
    """hertz-fraction: one entry per estimator (cluster, binned, split)."""

def asperity_model(
    heights: Heights,
    pressure: Union[float, Sequence[float]],
    modulus: float = ...,
    *,
    models: Sequence[Literal["gw", "bgt", "persson"]] = ("gw", "bgt", "persson"),
    dx: float = 1.0,
    dy: Optional[float] = None,
    periodic: bool = True,
) -> dict[str, np.ndarray]:
    """asperity-model: one entry per model and load."""
