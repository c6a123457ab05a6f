#!/usr/bin/env python3
"""The paper's numbers with both elastic solids side by side: one table with a `kernel` column.

    scripts/kernel-table.py collect SCALE RUNS LOG DIR
    scripts/kernel-table.py SCALE DIR > DIR/kernel-check.csv

`collect` copies, from a tree RUNS where `make figures paper-check KERNEL=lattice` (or, at the
paper scale, `make fig7 paper-check KERNEL=lattice`) and `make decades KERNEL=lattice` ran, the
lattice's small tables into DIR/lattice/: paper-check.csv and model-check.csv (split from LOG,
the captured standard output of that make), fig7.csv and, where they are there, fig11-table.csv
and fig11-settled.csv. It also writes DIR/kernel-runs.csv: per seed and kernel, the contact
area, the mean pressure and every column of hertz.csv (each estimator) of the runs of Fig. 2,
of Fig. 7's two series and of the three decades, whose surfaces are the same for both kernels
(where a scale keeps only its runs' table, DIR/runs.csv, the continuum's area comes from it).
What is not there yet is left out and named on standard error; rerun it when the runs are done.
The decades' surfaces (q_s/q_l = 1024 on 2048² … 8192²) are the same at both scales, so the
quick-scale lattice decades pair with the paper scale's continuum runs in DIR/runs.csv.

The second form reads DIR only and prints rows of quantity, kernel, value, ci_low, ci_high,
seeds, source. `kernel` is continuum, lattice, or for the per-seed runs lattice/continuum (the
mean over seeds of each seed's ratio, with Student's 95 % interval over the seeds: the same
surface solved with both solids). Continuum rows come from DIR/paper-check.csv, DIR/fig7.csv and
DIR/fig11-table.csv, lattice rows from the same files under DIR/lattice/; a row of one kernel
whose file is missing is left out. Python's standard library only.
"""

import csv
import glob
import math
import os
import re
import shutil
import sys

from seed_stats import mean_ci, read, scale_params, t975

HEADER = "quantity,paper,ours,where"


def fail(msg):
    sys.stderr.write("kernel-table: error: %s\n" % msg)
    sys.exit(2)


def note(msg):
    sys.stderr.write("kernel-table: %s\n" % msg)


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


# --- collect -----------------------------------------------------------------------------

def split_log(log):
    """The paper-check and model-check tables of a captured `make -s ... paper-check`: the rows
    after paper-check's header, model-check's being those of GFMD against the models (it prints
    no header of its own)."""
    with open(log) as f:
        lines = [l for l in f.read().splitlines() if l.strip()]
    if HEADER not in lines:
        return None
    rows = lines[lines.index(HEADER) + 1:]
    model = [l for l in rows if ": GFMD against " in l.split(",", 1)[0]]
    paper = [l for l in rows if l not in model]
    return ("\n".join([HEADER] + paper) + "\n", "\n".join([HEADER] + model) + "\n")


def last_row(path, estimator=None):
    rows = read(path)
    if estimator:
        rows = [r for r in rows if r.get("estimator") == estimator]
    return rows[-1] if rows else None


def solved_runs(runs, p, seeds):
    """Header and rows of the runs of Fig. 2 (the loads at q_s/q_l = QS), of Fig. 7's two series
    (q_s/q_l varied on the N grid; the N_FIG7 grids at QS) and of the three decades, for each
    kernel: the run's keys, area fraction and mean pressure, then every column of
    its hertz.csv, one row per estimator (the keys and the summary alone where it has none)."""
    n, qs = int(p["N"][0]), int(p["QS"][0])
    cases = {(n, qs, x) for x in p["LOADS"]} | {(n, int(q), x) for q in p["QS_FIG7"] for x in p["P_FIG7"]}
    cases |= {(int(m), qs, x) for m in p["N_FIG7"] for x in p["P_FIG7"]}
    dq = int(p["DECADES_QS"][0])
    cases = sorted(cases | {(int(r) * dq, dq, p["DECADES_LOAD"][0])
                            for r in p["DECADES_RATIOS"] + p.get("DECADES_FINE_RATIOS", [])})
    rows, hertz_header = [], None
    for kernel, sub in (("continuum", "build"), ("lattice", "build/solid-lattice")):
        for m, q, load in cases:
            for s in seeds:
                run = os.path.join(runs, sub, "run", "H0.3-N%d-qs%d-s%s" % (m, q, s), "p" + load)
                summary, hertz = os.path.join(run, "summary.csv"), os.path.join(run, "hertz.csv")
                if not os.path.exists(summary):
                    continue
                sm = last_row(summary)
                keys = [kernel, str(m), str(q), str(m // q), load, s, sm["area_fraction"], sm["mean_pressure"]]
                with open(hertz, newline="") if os.path.exists(hertz) else open(os.devnull) as f:
                    r = list(csv.reader(f))
                if r:
                    hertz_header = hertz_header or r[0]
                    rows += [keys + line for line in r[1:]] or [keys]
                else:
                    rows.append(keys)
    header = ["kernel", "n", "qs_over_ql", "qa_over_qs", "load", "seed", "area_fraction", "mean_pressure"] + (hertz_header or [])
    return header, rows


def fig7_is_scale(path, p):
    """Whether a Fig. 7 table is of the scale p: its series name q_s/q_l = QS and q_a/q_l = N."""
    names = {r["series"] for r in read(path)}
    return bool(names) and all("(q_s/q_l = %s)" % p["QS"][0] in n or "(q_a/q_l = %s)" % p["N"][0] in n for n in names)


def fig11_is_scale(path, p):
    """Whether a three-decade table is of the scale p: its ratios and seed counts."""
    if not os.path.exists(path):
        return False
    want = {r: len(p["DECADES_SEEDS"]) for r in p["DECADES_RATIOS"]}
    want.update({r: len(p.get("DECADES_FINE_SEEDS", [])) for r in p.get("DECADES_FINE_RATIOS", [])})
    return {r["qa_over_qs"]: int(r["seeds"]) for r in read(path)} == want


def collect(scale, runs, log, d):
    p = scale_params(scale) or fail("no scale %s (data/scales/%s.mk)" % (scale, scale))
    lat = os.path.join(d, "lattice")
    os.makedirs(lat, exist_ok=True)
    tables = split_log(log) if os.path.exists(log) else None
    if tables:
        write_atomic(os.path.join(lat, "paper-check.csv"), tables[0])
        write_atomic(os.path.join(lat, "model-check.csv"), tables[1])
    else:
        note("no paper-check in %s yet" % log)
    # figures/ is one folder for every scale: a table is taken only if it is this scale's.
    figs = os.path.join(runs, "figures", "solid-lattice")
    for name, ours in (("fig7.csv", fig7_is_scale), ("fig11-table.csv", fig11_is_scale),
                       ("fig11-settled.csv", lambda _, p: fig11_is_scale(os.path.join(figs, "fig11-table.csv"), p))):
        src = os.path.join(figs, name)
        if not os.path.exists(src):
            note("no %s yet" % src)
        elif not ours(src, p):
            note("%s is another scale's" % src)
        else:
            shutil.copyfile(src, os.path.join(lat, name + ".tmp"))
            os.replace(os.path.join(lat, name + ".tmp"), os.path.join(lat, name))
    found = glob.glob(os.path.join(runs, "build", "run", "H0.3-*-s*"))
    found += glob.glob(os.path.join(runs, "build", "solid-lattice", "run", "H0.3-*-s*"))
    seeds = sorted({m.group(1) for f in found for m in [re.search(r"-s(\d+)$", f)] if m}, key=int)
    header, rows = solved_runs(runs, p, seeds)
    text = "".join(",".join(r) + "\n" for r in [header] + rows)
    write_atomic(os.path.join(d, "kernel-runs.csv"), text)


# --- the table ---------------------------------------------------------------------------

def parse_ours(s):
    m = re.match(r"^\s*(\d+) of (\d+) seeds", s)
    if m:
        return float(m.group(1)), float("nan"), float("nan"), int(m.group(2))
    m = re.match(r"^\s*([-0-9.eE+]+)\s*(?:\[([-0-9.eE+]+);\s*([-0-9.eE+]+)\])?\s*\((\d+) seeds?\)", s)
    if not m:
        return None
    f = lambda x: float(x) if x else float("nan")
    return f(m.group(1)), f(m.group(2)), f(m.group(3)), int(m.group(4))


def num(x):
    return "" if x is None or not math.isfinite(x) else "%.6g" % x


class Table:
    def __init__(self):
        self.rows = []

    def add(self, quantity, kernel, stat, source):
        m, lo, hi, n = stat
        self.rows.append([quantity, kernel, num(m), num(lo), num(hi), str(n), source])


def paper_check_rows(table, d):
    for kernel, path in (("continuum", os.path.join(d, "paper-check.csv")),
                         ("lattice", os.path.join(d, "lattice", "paper-check.csv"))):
        if not os.path.exists(path):
            continue
        for r in read(path):
            v = parse_ours(r["ours"])
            if v is not None:
                table.add(r["quantity"], kernel, v, os.path.relpath(path, d))


def fig7_rows(table, d):
    for kernel, path in (("continuum", os.path.join(d, "fig7.csv")), ("lattice", os.path.join(d, "lattice", "fig7.csv"))):
        if not os.path.exists(path):
            continue
        for r in read(path):
            if not r["series"].startswith("q_a/q_l varied"):
                continue
            load = r["series"].rsplit("p=", 1)[-1]
            n = int(r["seeds"])
            m = float(r["hertz_fraction"])
            se = float(r["hertz_fraction_err"]) if r["hertz_fraction_err"] else float("nan")
            h = t975(n - 1) * se
            table.add("A_Hertz/A_real at qa/qs=%g p=%s, one surface refined (cluster estimator)" % (float(r["qa_over_qs"]), load),
                      kernel, (m, m - h, m + h, n), os.path.relpath(path, d))


def fig11_rows(table, d, p):
    """The three-decade table of each kernel, and where both are there the ratio of the means,
    lattice/continuum, its interval from the two intervals' relative half-widths in quadrature
    (the surfaces are the same, so this is wider than a per-seed ratio would be)."""
    stats = {}
    for kernel, path in (("continuum", os.path.join(d, "fig11-table.csv")),
                         ("lattice", os.path.join(d, "lattice", "fig11-table.csv"))):
        if not os.path.exists(path):
            continue
        for r in read(path):
            for col in ("area_fraction", "kappa", "clusters", "hertz_fraction_cluster", "p_density_at_zero"):
                f = lambda c: float(r[c]) if r.get(c) else float("nan")
                q = "%s at qa/qs=%s qs/ql=%s p=%s (three decades)" % (col, r["qa_over_qs"], p["DECADES_QS"][0],
                                                                    p.get("DECADES_LOAD", ["0.002"])[0])
                v = (f(col), f(col + "_ci_low"), f(col + "_ci_high"), int(r[col + "_seeds"] or 0))
                stats.setdefault(q, {})[kernel] = v
                table.add(q, kernel, v, os.path.relpath(path, d))
    for q, k in stats.items():
        if "continuum" in k and "lattice" in k:
            c, l = k["continuum"], k["lattice"]
            r = l[0] / c[0]
            half = r * math.hypot((c[2] - c[1]) / 2 / c[0], (l[2] - l[1]) / 2 / l[0])
            table.add(q, "lattice/continuum", (r, r - half, r + half, min(c[3], l[3])),
                      "fig11-table.csv of both (ratio of the means)")


PAIRED = (("area_fraction", "A/A0"), ("hertz_fraction", "A_Hertz/A_real (cluster estimator)"),
          ("contact_beta", "beta over the mean contact pressure p/(A/A0)"))


def run_value(r, col):
    """A column of a kernel-runs.csv row; contact_beta is beta over the mean contact pressure."""
    if col == "contact_beta":
        return float(r["beta"]) * float(r["area_fraction"]) / float(r["mean_pressure"]) if r.get("beta") else None
    return float(r[col]) if r.get(col) else None


def continuum_from_runs_table(d):
    """Continuum area fractions by (load, qa/qs, q_s/q_l, N, seed) from DIR/runs.csv (the paper
    scale keeps its runs' table, not their folders)."""
    path = os.path.join(d, "runs.csv")
    out = {}
    if os.path.exists(path):
        for r in read(path):
            m = re.match(r"^H0\.3-N(\d+)-qs(\d+)-s(\d+)/p([0-9.]+)$", r["run"])
            if m:
                n, q, s, load = m.groups()
                out[(load, int(n) // int(q), q, n, s)] = {"area_fraction": r["area_fraction"]}
    return out


def paired_rows(table, d, p):
    path = os.path.join(d, "kernel-runs.csv")
    if not os.path.exists(path):
        return
    by = {}
    for r in read(path):
        if r.get("estimator", "cluster") in ("cluster", "", None):
            by.setdefault((r["load"], int(r["qa_over_qs"]), r["qs_over_ql"], r["n"]), {}).setdefault(r["kernel"], {})[r["seed"]] = r
    fallback = continuum_from_runs_table(d)
    for key, k in sorted(by.items(), key=lambda x: (x[0][0], -int(x[0][3]), -x[0][1])):
        load, qa, qs, n = key
        c, l = dict(k.get("continuum", {})), k.get("lattice", {})
        source = "kernel-runs.csv"
        for s in l:
            if s not in c and key + (s,) in fallback:
                c[s] = fallback[key + (s,)]
                source = "kernel-runs.csv and runs.csv"
        for col, what in PAIRED:
            if col == "contact_beta" and (qs, n) != (p["QS"][0], p["N"][0]):
                continue
            pairs = [(run_value(c[s], col), run_value(l[s], col)) for s in sorted(set(c) & set(l), key=int)]
            pairs = [x for x in pairs if x[0] is not None and x[1] is not None]
            q = "%s at qa/qs=%d qs/ql=%s N=%s p=%s (same surfaces)" % (what, qa, qs, n, load)
            if not pairs:
                # A kernel's runs without the other's: its own mean over seeds.
                for kernel, runs in (("continuum", c), ("lattice", l)):
                    v = [x for x in (run_value(r, col) for r in runs.values()) if x is not None]
                    if v:
                        table.add(q.replace(" (same surfaces)", ""), kernel, mean_ci(v), source)
                continue
            for kernel, i in (("continuum", 0), ("lattice", 1)):
                table.add(q, kernel, mean_ci([x[i] for x in pairs]), source)
            table.add(q, "lattice/continuum", mean_ci([b / a for a, b in pairs if a > 0]), source + " (per-seed ratio)")


def main(argv):
    if len(argv) == 5 and argv[0] == "collect":
        collect(argv[1], argv[2], argv[3], argv[4])
        return
    if len(argv) != 2:
        fail("usage: kernel-table.py collect SCALE RUNS LOG DIR | kernel-table.py SCALE DIR")
    p = scale_params(argv[0]) or fail("no scale %s (data/scales/%s.mk)" % (argv[0], argv[0]))
    d = argv[1]
    table = Table()
    paper_check_rows(table, d)
    fig7_rows(table, d)
    fig11_rows(table, d, p)
    paired_rows(table, d, p)
    # Kernels of one quantity side by side, in the order the quantities first appear.
    order = {}
    for r in table.rows:
        order.setdefault(r[0], len(order))
    rank = {"continuum": 0, "lattice": 1, "lattice/continuum": 2}
    table.rows.sort(key=lambda r: (order[r[0]], rank[r[1]]))
    w = csv.writer(sys.stdout, lineterminator="\n")
    w.writerow(["quantity", "kernel", "value", "ci_low", "ci_high", "seeds", "source"])
    w.writerows(table.rows)


if __name__ == "__main__":
    main(sys.argv[1:])
