#!/usr/bin/env python3
"""Make the import fixtures that no instrument file in the collection covers, and their reference
values from independent public readers (development only: the tests read the committed files).

    pip install surfacetopography==1.27.1 rosettasciio==0.15.0
    python3 scripts/make-import-fixtures.py tests/fixtures/measured

Writes koala-phase.txt (a `key=value` text header as Lyncee Tec Koala exports it),
sur-offset.sur (Digital Surf with a non-zero z minimum and z offset, lateral in µm, heights in nm,
undefined points) and sur-inverted.sur (the inversion flag set to "flip"), then reads each back
with SurfaceTopography or RosettaSciIO and merges what they say into reference.json.
"""
import json
import struct
import sys
from pathlib import Path

import numpy as np

out = Path(sys.argv[1])
rng = np.random.default_rng(20261214)


def surface(ny, nx):
    """A smooth random field: a few sinusoids plus noise, so gradients are not trivial."""
    y, x = np.mgrid[0:ny, 0:nx]
    h = np.sin(2 * np.pi * x / nx * 2 + 0.3) + 0.5 * np.cos(2 * np.pi * y / ny * 3) + 0.1 * rng.standard_normal((ny, nx))
    return h


def koala(path):
    ny, nx = 24, 20
    phase = surface(ny, nx)
    lines = [f"h={ny} w={nx}", "pixel size=3.69862e-007 m", "data unit=rad", "height conversion factor (-> m)=6.30079e-008"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in phase]
    path.write_text("\n".join(lines) + "\n")


def sur(path, *, bits, zmin, z_spacing, z_offset, units, inversion, undefined, special):
    ny, nx = 16, 20
    lateral, zunit = units
    h = surface(ny, nx)
    top = min(2 ** (bits - 1) - 3, 40000)
    raw = np.round((h - h.min()) / (h.max() - h.min()) * (top - zmin - 10)).astype(np.int64) + zmin
    for (j, i) in undefined:
        raw[j, i] = zmin - 2
    s16 = lambda t: t.encode("latin-1").ljust(16, b"\0")
    head = b"DIGITAL SURF" + struct.pack("<HHHH", 0, 1, 1, 2)
    head += b"made".ljust(30, b"\0") + b"make-import-fixtures".ljust(30, b"\0")
    head += struct.pack("<HHHHH", 0, 0, 0, special, 0) + b"\0" * 8
    head += struct.pack("<Hii", bits, zmin, int(raw.max()))
    head += struct.pack("<iiI", nx, ny, nx * ny)
    head += struct.pack("<fff", 0.5, 0.25, z_spacing)
    head += s16("X") + s16("Y") + s16("Z")
    head += s16(lateral) + s16(lateral) + s16(zunit) + s16(lateral) + s16(lateral) + s16(zunit)
    head += struct.pack("<fff", 1.0, 1.0, 1.0)
    head += struct.pack("<HHH", 0, inversion, 0) + b"\0" * 12
    head += struct.pack("<HHHHHHH", 0, 0, 12, 14, 12, 2026, 0)
    head += struct.pack("<f", 1.0) + b"\0" * 10
    head += struct.pack("<HH", 0, 0) + b"\0" * 128
    head += struct.pack("<fff", 11.0, -7.0, z_offset) + b"\0" * 34
    assert len(head) == 512, len(head)
    data = raw.astype("<i2" if bits == 16 else "<i4").tobytes()
    path.write_bytes(head + data)


def stats(h, unit_factor, sx, sy, reader, unit, gradient=None):
    h = np.asarray(h, dtype=float) * unit_factor
    defined = np.isfinite(h)
    mean = float(h[defined].mean())
    return {
        "reader": reader,
        "nx": int(h.shape[1]),
        "ny": int(h.shape[0]),
        "unit_in_file_reader": unit,
        "size_x_m": float(sx),
        "size_y_m": float(sy),
        "undefined_points": int((~defined).sum()),
        "rms_height_m": float(np.sqrt(((h[defined] - mean) ** 2).mean())),
        "mean_height_m": mean,
        "rms_gradient": gradient,
        "channels": ["Default"],
        # Orientation: the heights at the first point, the end of the first row and the start of
        # the last row (row = y), as the reader lays them out.
        "corner_heights_m": [float(h[0, 0]), float(h[0, -1]), float(h[-1, 0])],
    }


koala(out / "koala-phase.txt")
sur(out / "sur-offset.sur", bits=16, zmin=1000, z_spacing=0.37, z_offset=1234.5, units=("µm", "nm"),
    inversion=0, undefined=[(3, 4), (10, 17)], special=1)
sur(out / "sur-inverted.sur", bits=32, zmin=0, z_spacing=2.5e-4, z_offset=0.0, units=("mm", "µm"),
    inversion=2, undefined=[], special=0)

import SurfaceTopography as st  # noqa: E402
from rsciio.digitalsurf import file_reader  # noqa: E402

metres = {"m": 1.0, "mm": 1e-3, "µm": 1e-6, "nm": 1e-9}
ref = json.loads((out / "reference.json").read_text())

t = st.open_topography(str(out / "koala-phase.txt")).topography()
# SurfaceTopography's heights are (nx, ny); ours (ny, nx).
ref["koala-phase.txt"] = stats(t.heights().T, metres[t.unit], *(np.array(t.physical_sizes) * metres[t.unit]),
                               f"SurfaceTopography {st.__version__} AscReader", t.unit, float(t.rms_gradient()))

d = file_reader(str(out / "sur-offset.sur"))[0]
# RosettaSciIO keeps the NUL padding of the header strings.
ax = {a["name"].strip("\0"): a for a in d["axes"]}
f = metres[ax["X"]["units"].strip("\0")]
ref["sur-offset.sur"] = stats(d["data"], metres["nm"], ax["X"]["scale"] * ax["X"]["size"] * f,
                              ax["Y"]["scale"] * ax["Y"]["size"] * f, "RosettaSciIO 0.15.0 digitalsurf", "nm")

t = st.open_topography(str(out / "sur-inverted.sur")).topography()
ref["sur-inverted.sur"] = stats(t.heights().T, metres[t.unit], *(np.array(t.physical_sizes) * metres[t.unit]),
                                f"SurfaceTopography {st.__version__} SURReader", t.unit, float(t.rms_gradient()))

# A .npy carries no pixel size: the test passes the hints stored beside its reference.
h = surface(12, 10) * 0.1  # µm
np.save(out / "heights.npy", h)
ref["heights.npy"] = stats(h, 1e-6, 10 * 2e-6, 12 * 2e-6, f"numpy {np.__version__}", "µm")
ref["heights.npy"]["hints"] = {"pixel_size": 2.0, "unit": "µm"}

# sur-2.sur has z_min = 89120: SurfaceTopography (the collection's reference reader) leaves z_min and
# the z offset out, the format's description (as RosettaSciIO reads it) subtracts z_min. Both agree
# on everything but the mean; the tests take the mean from the reader that follows the description.
d = file_reader(str(out / "sur-2.sur"))[0]
ref["sur-2.sur"]["overrides"] = {"mean_height_m": {
    "value": float(np.nanmean(d["data"])) * metres["mm"], "reader": "RosettaSciIO 0.15.0 digitalsurf",
    "why": "the format's description subtracts z_min (89120 here) from every point; SurfaceTopography does not"}}
# sur-3.sur has a z offset of -3.414 mm, which the description adds to every point and
# SurfaceTopography leaves out: again the mean alone differs.
d = file_reader(str(out / "sur-3.sur"))[0]
ref["sur-3.sur"]["overrides"] = {"mean_height_m": {
    "value": float(np.nanmean(d["data"])) * metres["m"], "reader": "RosettaSciIO 0.15.0 digitalsurf",
    "why": "the format's description adds the z offset (-3.414 mm here) to every point; SurfaceTopography does not"}}

(out / "reference.json").write_text(json.dumps(ref, indent=1, ensure_ascii=False) + "\n")
for k in ["koala-phase.txt", "sur-offset.sur", "sur-inverted.sur"]:
    print(k, ref[k])
