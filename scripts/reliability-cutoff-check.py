#!/usr/bin/env python3
"""Compare surface-stats --tip-radius with SurfaceTopography's scanning_probe_reliability_cutoff
on the AFM fixtures in tests/fixtures/measured.

Each file is read twice: by import-surface (no preparation: the cutoff is a second derivative,
which neither a plane nor a mean changes) and surface-stats, and by SurfaceTopography's own
reader, channel 0 (the default channel of both). Prints a Markdown table of both cutoffs, in nm,
for tip radii of 5, 20 and 50 nm, and the relative difference. Needs SurfaceTopography
(pip install SurfaceTopography) and the tools built (BIN, default target/release).

    python3 scripts/reliability-cutoff-check.py [BIN]
"""
import csv
import io
import subprocess
import sys
import tempfile
from pathlib import Path

from SurfaceTopography.IO import open_topography
from SurfaceTopography.Support.UnitConversion import get_unit_conversion_factor

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests/fixtures/measured"
FILES = ["di-3.di", "spot_1-1000nm.ibw", "mi-1.mi", "nid-1.nid", "example_ps.tiff",
         "topostats.jpk", "topostats-square.gwy", "topostats-landscape.gwy", "stp-1.stp",
         "top-1.top"]
RADII_NM = [5, 20, 50]


def ours(bin_dir: Path, path: Path, radius_m: float, work: Path):
    npy = work / "surf.npy"
    subprocess.run([bin_dir / "import-surface", path, "-o", npy], check=True,
                   stderr=subprocess.DEVNULL)
    out = subprocess.run([bin_dir / "surface-stats", npy, "--tip-radius", repr(radius_m)],
                         check=True, capture_output=True, text=True).stdout
    row = next(csv.DictReader(io.StringIO(out)))
    return float(row["reliability_cutoff"]) if row["reliability_cutoff"] else None


def theirs(path: Path, radius_m: float):
    topo = open_topography(str(path)).topography(channel_index=0)
    to_unit = get_unit_conversion_factor("m", topo.unit)
    cutoff = topo.scanning_probe_reliability_cutoff(radius_m * to_unit)
    return None if cutoff is None else cutoff / to_unit


def nm(v):
    return "none" if v is None else f"{v * 1e9:.4g}"


def main() -> int:
    bin_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target/release"
    print("| file | R (nm) | surface-stats (nm) | SurfaceTopography (nm) | difference |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in FILES:
            for r in RADII_NM:
                a = ours(bin_dir, FIXTURES / name, r * 1e-9, Path(tmp))
                b = theirs(FIXTURES / name, r * 1e-9)
                diff = "" if a is None or b is None else f"{abs(a - b) / b:.0e}"
                print(f"| `{name}` | {r} | {nm(a)} | {nm(b)} | {diff} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
