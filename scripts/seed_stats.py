"""What scripts/kernel-table.py and scripts/paper-statements.py share: a scale's variables,
a CSV table's rows, and the mean of per-seed values with its 95 % Student-t interval."""

import csv
import math
import os
import re

# Student's t, two-sided 95 %, by degrees of freedom (1 ... 30; beyond, 1.96 + 2.4/dof).
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
        2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
        2.060, 2.056, 2.052, 2.048, 2.045, 2.042]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def t975(dof):
    if dof < 1:
        return float("nan")
    d = int(math.floor(dof))
    return T975[d - 1] if d <= len(T975) else 1.96 + 2.4 / dof


def mean_ci(values):
    """Mean, low, high (Student t over the finite values), count."""
    v = [x for x in values if x is not None and math.isfinite(x)]
    n = len(v)
    if n == 0:
        return (float("nan"),) * 3 + (0,)
    m = sum(v) / n
    if n == 1:
        return m, float("nan"), float("nan"), 1
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1))
    h = t975(n - 1) * sd / math.sqrt(n)
    return m, m - h, m + h, n


def scale_params(scale):
    """The variables data/scales/SCALE.mk sets, as lists of words; None if there is no such scale."""
    path = os.path.join(ROOT, "data", "scales", scale + ".mk")
    if not os.path.exists(path):
        return None
    # The Makefile's defaults of what the scale files may leave out.
    p = {"DECADES_LOAD": ["0.002"]}
    with open(path) as f:
        for line in f:
            m = re.match(r"^([A-Z0-9_]+)\s*\??:?=\s*(.*?)\s*(#.*)?$", line)
            if m:
                p[m.group(1)] = m.group(2).split()
    return p


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
