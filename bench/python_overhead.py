"""What a gfmd.relax call costs beyond the solve: the tool's run of the same solve at 1024²
beside the Python call, on one surface.

    GFMD_BIN=target/release python bench/python_overhead.py [--n 1024] [--repeat 5]

Prints, for each repeat, the tool's wall time and its own `seconds`, the Python call's wall
time and its `seconds`, the overhead of the call, and the time of the first read of
`.summary`. Both `seconds` are the same clock of the library's solve, started after its checks
of the problem and stopped when the solver returns; so the overhead, (wall − seconds) /
seconds of the Python call, is all the call adds around that solve: the conversion of the
heights in, the checks of the problem, the release and the retaking of the GIL, and the
result out. The previous result is freed outside the timed call. The summary is made on its
first read (with ḡ's transform for κ, which the tool also spends outside its `seconds`) and is
timed on its own. The budget of a call is 2 %. Run it on a quiet machine: on a shared one the
numbers say little.
"""

import argparse
import csv
import os
import pathlib
import subprocess
import tempfile
import time

import numpy as np

import gfmd


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--pressure", type=float, default=0.002)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    root = pathlib.Path(__file__).resolve().parents[1]
    bin_dir = pathlib.Path(os.environ.get("GFMD_BIN", root / "target" / "release"))
    h = gfmd.surface(a.n, 0.3, a.n / 64, 0.031, 1)
    with tempfile.TemporaryDirectory() as d:
        np.save(f"{d}/s.npy", h)
        print("repeat,tool_wall,tool_seconds,python_wall,python_seconds,python_overhead,"
              "summary_seconds")
        for k in range(a.repeat):
            t = time.perf_counter()
            subprocess.run([bin_dir / "gfmd-relax", f"{d}/s.npy", "--pressure", str(a.pressure),
                            "-o", f"{d}/run", "-q"], check=True)
            tool_wall = time.perf_counter() - t
            with open(f"{d}/run/summary.csv") as f:
                tool_seconds = float(next(csv.DictReader(f))["seconds"])
            t = time.perf_counter()
            r = gfmd.relax(h, pressure=a.pressure)
            wall = time.perf_counter() - t
            seconds = r.seconds
            overhead = (wall - seconds) / seconds
            t = time.perf_counter()
            r.summary
            summary = time.perf_counter() - t
            # Freeing this result is not the next call's cost: it goes here, untimed.
            del r
            print(f"{k},{tool_wall:.4f},{tool_seconds:.4f},{wall:.4f},{seconds:.4f},{overhead:.4%},"
                  f"{summary:.4f}")


if __name__ == "__main__":
    main()
