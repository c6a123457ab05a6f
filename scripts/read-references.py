#!/usr/bin/env python3
"""Read instrument fixtures with SurfaceTopography and merge what it says into reference.json.

    python3 scripts/read-references.py tests/fixtures/measured/ibw-1.ibw[:CHANNEL] ...

CHANNEL (an index, default 0) is the channel our reader picks by default (the first in length
units); the entry records every channel's name, the grid, the physical size in metres, the
undefined points, the mean and rms height in metres over the defined points and the rms gradient
(null where points are undefined), the heights at three corners (row 0 first, then the last
column of row 0, then the first of the last row: the orientation) where they are defined, with
the reader's name and version. A file's `overrides`
(values from another reader where SurfaceTopography departs from the format, with the reason)
are kept. Needs SurfaceTopography, and zstandard for Keyence ZON files (pip install
SurfaceTopography zstandard); the tests need only the JSON it writes.
"""
import json
import sys
from pathlib import Path

import numpy as np
import SurfaceTopography as st

METRES = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "nm": 1e-9, "Å": 1e-10, "A": 1e-10, "pm": 1e-12}


def entry(path, channel):
    reader = st.open_topography(str(path))
    t = reader.topography(channel_index=channel)
    if t.dim != 2:
        raise SystemExit(f"{path}: channel {channel} is not a 2-D map")
    # A file without a length unit keeps its values as stored (unit "unknown" here too).
    f = 1.0 if t.unit is None else METRES[t.unit]
    # SurfaceTopography's heights are (nx, ny); ours (ny, nx).
    h = np.ma.filled(np.ma.masked_invalid(t.heights()).astype(float), np.nan).T * f
    defined = np.isfinite(h)
    mean = float(h[defined].mean())
    gradient = None if (~defined).any() else float(t.rms_gradient())
    sx, sy = (float(s) * f for s in t.physical_sizes)
    out = {
        "reader": f"SurfaceTopography {st.__version__} {type(reader).__name__}",
        "nx": int(h.shape[1]),
        "ny": int(h.shape[0]),
        "unit_in_file_reader": t.unit,
        "size_x_m": sx,
        "size_y_m": sy,
        "undefined_points": int((~defined).sum()),
        "rms_height_m": float(np.sqrt(((h[defined] - mean) ** 2).mean())),
        "mean_height_m": mean,
        "rms_gradient": gradient,
        "channels": [c.name for c in reader.channels],
    }
    corners = [float(h[0, 0]), float(h[0, -1]), float(h[-1, 0])]
    if np.isfinite(corners).all():
        out["corner_heights_m"] = corners
    window = defined_window(defined)
    if gradient is None and window is not None:
        (r0, r1), (c0, c1) = window
        box = h[r0:r1, c0:c1]
        dx, dy = sx / h.shape[1], sy / h.shape[0]
        part = st.Topography(box.T, (box.shape[1] * dx, box.shape[0] * dy))
        out["rms_gradient_window"] = {"rows": [r0, r1], "columns": [c0, c1], "value": float(part.rms_gradient())}
    return out


def defined_window(defined):
    """The rows and columns [start, end) of the box spanned by the fully defined rows and, within
    them, the fully defined columns, where that box is all defined and at least half the map:
    where undefined points lie only in rows and columns at the edges, the rms gradient is taken
    over it."""
    rows = np.flatnonzero(defined.all(axis=1))
    if rows.size == 0:
        return None
    r0, r1 = rows[0], rows[-1] + 1
    cols = np.flatnonzero(defined[r0:r1].all(axis=0))
    if cols.size == 0:
        return None
    c0, c1 = cols[0], cols[-1] + 1
    if not defined[r0:r1, c0:c1].all() or (r1 - r0) * (c1 - c0) * 2 < defined.size:
        return None
    return (int(r0), int(r1)), (int(c0), int(c1))


def main():
    ref_path = Path(__file__).resolve().parent.parent / "tests/fixtures/measured/reference.json"
    ref = json.loads(ref_path.read_text())
    for arg in sys.argv[1:]:
        name, _, channel = arg.partition(":")
        path = Path(name)
        kept = {k: ref[path.name][k] for k in ("overrides",) if k in ref.get(path.name, {})}
        ref[path.name] = entry(path, int(channel or 0)) | kept
        print(path.name, json.dumps(ref[path.name]))
    ref = dict(sorted(ref.items()))
    ref_path.write_text(json.dumps(ref, indent=1, ensure_ascii=False) + "\n")


if __name__ == "__main__":
    main()
