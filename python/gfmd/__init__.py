"""gfmd: the elastic contact of rough surfaces, as numpy functions.

The engine of gfmd-tools (Campañá, Phys. Rev. E 78, 026110, 2008) called in process: each
function does what the tool of the same name does, with the same numbers, and takes and
returns numpy arrays. Keyword arguments are named as the tools' options.

    surface        gen-surface: a self-affine Gaussian surface (float64, lattice units)
    read_surface   import-surface: a measured file to heights in metres, and its metadata
    stats          surface-stats: rms height and slope, moments, Hurst exponent
    relax          gfmd-relax: the contact solve at a load or an approach
    label          hk-label: the contact clusters, uint32 labels
    clusters       cluster-stats -o: the per-cluster table as numpy columns
    hertz_fraction hertz-fraction: A* and the Hertzian share by three estimators
    asperity_model asperity-model: GW, BGT and Persson predictions

Refusals raise ValueError (bad values), TypeError (wrong dtype or shape) or OSError
(files) with the tool's one-line message; a solve short of its tolerance raises
ConvergenceError, a RuntimeError. help(gfmd.relax) and the others are the manual.
"""

from ._gfmd import (
    LATTICE_MODULUS,
    ConvergenceError,
    RelaxResult,
    __version__,
    asperity_model,
    clusters,
    hertz_fraction,
    label,
    read_surface,
    relax,
    stats,
    surface,
)

__all__ = [
    "LATTICE_MODULUS",
    "ConvergenceError",
    "RelaxResult",
    "__version__",
    "asperity_model",
    "clusters",
    "hertz_fraction",
    "label",
    "read_surface",
    "relax",
    "stats",
    "surface",
]
