"""What the tests of the Python module share: the built tools to compare with, and a surface
made and relaxed by them once per session."""

import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def tool_dir():
    """The folder of the built tools: $GFMD_BIN (the Makefile sets it), else target/fast."""
    d = pathlib.Path(os.environ.get("GFMD_BIN", ROOT / "target" / "fast"))
    if not (d / "gfmd-relax").exists():
        raise RuntimeError(
            f"no gfmd-relax in {d}: build the tools (cargo build --profile fast -p gfmd-cli) "
            "or set GFMD_BIN to their folder"
        )
    return d


def run_tool(name, *args):
    """Run a tool to its end; a failure fails the test with its standard error."""
    out = subprocess.run(
        [str(tool_dir() / name), *map(str, args)], capture_output=True, text=True
    )
    assert out.returncode == 0, f"{name} {args}: exit {out.returncode}: {out.stderr}"
    return out


def read_csv(path_or_text, text=False):
    """A CSV table as a list of dicts of strings."""
    if text:
        return list(csv.DictReader(path_or_text.splitlines()))
    with open(path_or_text, newline="") as f:
        return list(csv.DictReader(f))


def same_value(python_value, csv_text):
    """Whether a Python value is the one a CSV field holds: exactly for numbers (the tools
    write the shortest text that reads back as the same double), NaN or None for empty."""
    if csv_text == "":
        return python_value is None or (
            isinstance(python_value, float) and np.isnan(python_value)
        )
    if isinstance(python_value, (bool, np.bool_)):
        return str(bool(python_value)).lower() == csv_text
    if isinstance(python_value, str):
        return python_value == csv_text
    return float(python_value) == float(csv_text)


def same_bits(a, b):
    """Whether two float64 arrays are the same, bit for bit."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


# The README's surface at a size the tests afford.
SURFACE = dict(n=128, hurst=0.3, qs=16, rms_slope=0.031, seed=1)


@pytest.fixture(scope="session")
def chain(tmp_path_factory):
    """The README's chain by the tools: surface, relaxed at 0.002 with both fields, labels,
    cluster table."""
    d = tmp_path_factory.mktemp("chain")
    s = SURFACE
    run_tool("gen-surface", "--n", s["n"], "--hurst", s["hurst"], "--qs", s["qs"],
             "--rms-slope", s["rms_slope"], "--seed", s["seed"], "-o", d / "s.npy")
    run_tool("gfmd-relax", d / "s.npy", "--pressure", 0.002, "--fields", "displacement,gap",
             "-o", d / "run", "-q")
    run_tool("hk-label", d / "run" / "pressure.npy", "-o", d / "run" / "labels.npy")
    run_tool("cluster-stats", d / "run" / "labels.npy", d / "run" / "pressure.npy",
             "--heights", d / "s.npy", "-o", d / "run" / "clusters.csv")
    return d
