#!/usr/bin/env python3
"""Make tests/fixtures/align/di-3-offsets.di: the Nanoscope fixture di-3.di with scan-line
offsets added to its ZSensor channel, as an AFM whose feedback drifts records them.

Line k of the ZSensor image (a row: Nanoscope stores one scan line per row) is raised by
o_k = a slow random walk (steps of sd 4 nm) plus an independent jump (sd 20 nm), in counts of
0.29637 nm (0.000375 V/LSB x 790.3658 nm/V, from the file's header), seeded, so the file is
the same on every run. The header and the other channels are left as they are. Only the
standard library is needed.
"""
import array
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "tests/fixtures/measured/di-3.di"
TARGET = ROOT / "tests/fixtures/align/di-3-offsets.di"
OFFSET, NX, NY = 40960, 256, 256  # ZSensor: data offset, samples a line, lines (header)
NM_PER_COUNT = 0.000375 * 790.3658


def main() -> int:
    data = bytearray(SOURCE.read_bytes())
    z = array.array("h")
    z.frombytes(bytes(data[OFFSET : OFFSET + 2 * NX * NY]))
    if sys.byteorder != "little":
        z.byteswap()
    rng = random.Random(20081)
    walk = 0.0
    for k in range(NY):
        walk += rng.gauss(0.0, 4.0)
        o = round((walk + rng.gauss(0.0, 20.0)) / NM_PER_COUNT)
        for i in range(k * NX, (k + 1) * NX):
            z[i] = max(-32768, min(32767, z[i] + o))
    if sys.byteorder != "little":
        z.byteswap()
    data[OFFSET : OFFSET + 2 * NX * NY] = z.tobytes()
    TARGET.write_bytes(bytes(data))
    print(f"wrote {TARGET.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
