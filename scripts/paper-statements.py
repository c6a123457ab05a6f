#!/usr/bin/env python3
"""The paper's statements on P(A_c), P(h) and the Hertzian share, compared from committed tables.

    scripts/paper-statements.py SCALE DIR > DIR/paper-statements.csv
    scripts/paper-statements.py collect SCALE BUILD OUT [SEEDS...]

SCALE is `quick` or `paper` (its data/scales/SCALE.mk gives N, q_s/q_l and the sweeps). The
first form reads only files in DIR (data/quick-scale or data/paper-scale) and prints one row per
comparison: quantity, the paper's words, ours as "mean [95 % interval] (n seeds)", how it was
computed, and the numbers again as columns (value, ci_low, ci_high, seeds). The second gathers,
from a build folder of `make figures` at SCALE, the per-seed tables the first one reads from
OUT/per-seed/ when they are there: each seed's P(A_c) of the Fig. 4 and Fig. 5 runs (made here
by cluster-stats from the run's labels and pressures, which `make figures` pools but does not
keep per seed) and each seed's P(h) of the Fig. 6 runs.

Estimators (the same at both scales, so that they can be set side by side):
- tail exponent tau of P(A_c) ~ A_c^-tau: a straight line through ln P against ln A_c over the
  bins with A_c >= lambda_s^2 (the plateau ends near A* ~ 0.3 lambda_s^2) and P > 0.
  Per seed: weighted by the bin's cluster count; the interval is Student's t over the seeds.
  Pooled (fig4.csv, fig5.csv): weighted by 1/(relative s.e. over seeds)^2; the interval is
  t(seeds - 1) times the slope's standard error propagated from the per-bin spread over seeds
  (bins taken as independent).
- P(h) centre: the fitted Gaussian's mean (cluster-stats fits the sample's mean and spread).
  Per seed from each run's height-dist.csv; pooled recovered from fig6.csv's gauss_density.
- Gaussian misfit: the share of P(h)'s weight the Gaussian misplaces, (1/2) sum |P - G| dh.
- A_linear/A_real = 1 - A_Hertzian/A_real (cluster estimator) from paper-check.csv.
- the share against the roughness ratio at equal q_a/q_s: fig11-table.csv (q_s/q_l = 1024)
  minus fig10-H0.3-p<DECADES_LOAD>.csv (q_s/q_l = CONV_QS), Welch's interval.
Python's standard library only.
"""

import csv
import math
import os
import re
import subprocess
import sys
import tempfile

from seed_stats import ROOT, mean_ci, read, scale_params, t975


def fail(msg, code=2):
    sys.stderr.write("paper-statements: error: %s\n" % msg)
    sys.exit(code)


def line_fit(xs, ys, ws):
    """Weighted least squares y = a + b x: (b, standard error of b from the weights as 1/var)."""
    sw = sum(ws)
    xm = sum(w * x for w, x in zip(ws, xs)) / sw
    ym = sum(w * y for w, y in zip(ws, ys)) / sw
    sxx = sum(w * (x - xm) ** 2 for w, x in zip(ws, xs))
    b = sum(w * (x - xm) * (y - ym) for w, x, y in zip(ws, xs, ys)) / sxx
    return b, math.sqrt(1.0 / sxx)


def fmt(m, lo, hi, n, digits=3):
    g = lambda x: "%.*g" % (digits, x)
    if n == 0 or not math.isfinite(m):
        return "no value"
    count = "%d seed%s" % (n, "" if n == 1 else "s")
    if not math.isfinite(lo):
        return "%s (%s)" % (g(m), count)
    return "%s [%s; %s] (%s)" % (g(m), g(lo), g(hi), count)


class Table:
    def __init__(self):
        self.rows = []

    def add(self, quantity, paper, stat, where):
        m, lo, hi, n = stat
        num = lambda x: "" if not math.isfinite(x) else "%.6g" % x
        self.rows.append([quantity, paper, fmt(m, lo, hi, n), where, num(m), num(lo), num(hi), str(n)])

    def write(self, out):
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["quantity", "paper", "ours", "where", "value", "ci_low", "ci_high", "seeds"])
        w.writerows(self.rows)


# --- P(A_c) tail -------------------------------------------------------------------------

def pooled_tail(rows, area_min):
    """(tau, low, high, seeds) of a pooled P(A_c) series (fig4/fig5 rows)."""
    xs, ys, ws = [], [], []
    seeds = int(rows[0]["seeds"])
    for r in rows:
        a, d, e = float(r["area"]), float(r["density"]), float(r["density_err"] or "nan")
        if a >= area_min and d > 0 and e > 0:
            xs.append(math.log(a))
            ys.append(math.log(d))
            ws.append((d / e) ** 2)
    if len(xs) < 3:
        return float("nan"), float("nan"), float("nan"), 0, 0
    b, se = line_fit(xs, ys, ws)
    h = t975(seeds - 1) * se
    return -b, -b - h, -b + h, seeds, len(xs)


# Where the tail fits start, in units of lambda_s^2: 1, and a factor 4 either side to show how
# much the exponent of a curved tail depends on it.
FIT_STARTS = (1, 0.25, 4)


def difference(a, b):
    """a - b of two pooled fits (mean, low, high, seeds, ...), their errors added in quadrature."""
    if not (a[3] and b[3]):
        return float("nan"), float("nan"), float("nan"), 0
    se = math.hypot((a[2] - a[0]) / t975(a[3] - 1), (b[2] - b[0]) / t975(b[3] - 1))
    h = t975(min(a[3], b[3]) - 1) * se
    d = a[0] - b[0]
    return d, d - h, d + h, min(a[3], b[3])


def seed_tail(rows, area_min):
    """tau of one seed's P(A_c) (area-dist rows with counts), or None below three bins."""
    pts = [(math.log(float(r["area"])), math.log(float(r["density"])), float(r["count"]))
           for r in rows if float(r["area"]) >= area_min and float(r["count"]) > 0]
    if len(pts) < 3:
        return None
    b, _ = line_fit(*zip(*pts))
    return -b


def series(rows, key="series"):
    out = {}
    for r in rows:
        out.setdefault(r[key], []).append(r)
    return out


def tail_rows(table, d, p, per_seed):
    n = int(p["N"][0])
    qs = int(p["QS"][0])
    fig4 = series(read(os.path.join(d, "fig4.csv")))
    fig5 = series(read(os.path.join(d, "fig5.csv")))
    paper_h = "higher H: \"the exponent of the power law shifted to smaller numbers in absolute units\""
    paper_q = "\"Variations in the roughness ratio did not affect significantly the exponent\""
    lam2 = (n / qs) ** 2
    for k in FIT_STARTS:
        start = "A_c >= %s lambda_s^2" % k if k != 1 else "A_c >= lambda_s^2"
        pooled = {}
        for h in ("0.3", "0.8"):
            t = pooled_tail(fig4["H=" + h], k * lam2)
            pooled[h] = t
            if k == 1:
                table.add("P(A_c) tail exponent at H=%s qs/ql=%d p=%s (pooled)" % (h, qs, p["P1"][0]), paper_h, t[:4],
                          "fig4.csv; %d bins with %s = %g a^2; interval from the per-bin s.e. over seeds" % (t[4], start, lam2))
        table.add("P(A_c) tail exponent H=0.8 minus H=0.3 (pooled; fit from %s)" % start, paper_h,
                  difference(pooled["0.8"], pooled["0.3"]), "fig4.csv; negative: the H=0.8 tail is shallower")
        pooled = {}
        for q in p["QS_SWEEP"]:
            lq = (n / int(q)) ** 2
            t = pooled_tail(fig5["qs/ql=" + q], k * lq)
            pooled[q] = t
            if k == 1:
                table.add("P(A_c) tail exponent at H=0.3 qs/ql=%s p=%s (pooled)" % (q, p["P_FIG3"][0]), paper_q, t[:4],
                          "fig5.csv; %d bins with %s = %g a^2; interval from the per-bin s.e. over seeds" % (t[4], start, lq))
        lo, hi = p["QS_SWEEP"][0], p["QS_SWEEP"][-1]
        table.add("P(A_c) tail exponent qs/ql=%s minus qs/ql=%s (pooled; fit from %s)" % (hi, lo, start), paper_q,
                  difference(pooled[hi], pooled[lo]), "fig5.csv")
    if not per_seed:
        return
    runs = {}
    for r in per_seed:
        runs.setdefault((r["H"], r["qs_over_ql"], r["load"], r["seed"]), []).append(r)

    def taus(h, q, load, area_min):
        return {s: seed_tail(rows, area_min) for (hh, qq, ll, s), rows in runs.items()
                if (hh, qq, ll) == (h, q, load)}
    by_h = {}
    for h in ("0.3", "0.8"):
        by_h[h] = taus(h, str(qs), p["P1"][0], lam2)
        v = [x for x in by_h[h].values() if x is not None]
        table.add("P(A_c) tail exponent at H=%s qs/ql=%d p=%s (per seed)" % (h, qs, p["P1"][0]), paper_h, mean_ci(v),
                  "per-seed/area-dist.csv; one fit a seed over A_c >= lambda_s^2 (seeds with 3 bins or more)")
    pairs = [by_h["0.8"][s] - by_h["0.3"][s] for s in by_h["0.3"]
             if by_h["0.3"][s] is not None and by_h["0.8"].get(s) is not None]
    table.add("P(A_c) tail exponent H=0.8 minus H=0.3 (per seed; paired)", paper_h, mean_ci(pairs),
              "per-seed/area-dist.csv; the two surfaces of a seed share their random draws")
    for q in p["QS_SWEEP"]:
        v = [x for x in taus("0.3", q, p["P_FIG3"][0], (n / int(q)) ** 2).values() if x is not None]
        table.add("P(A_c) tail exponent at H=0.3 qs/ql=%s p=%s (per seed)" % (q, p["P_FIG3"][0]), paper_q, mean_ci(v),
                  "per-seed/area-dist.csv; one fit a seed over A_c >= lambda_s^2 (seeds with 3 bins or more)")


# --- P(h) --------------------------------------------------------------------------------

def gauss_from_density(rows):
    """Mean and sd of the Gaussian whose density rows' gauss_density holds (a parabola in ln)."""
    pts = [(float(r["h"]), math.log(float(r["gauss_density"]))) for r in rows if r.get("gauss_density")]
    x0 = sum(x for x, _ in pts) / len(pts)
    # Least squares y = c0 + c1 u + c2 u^2, u = x - x0, by the 3x3 normal equations.
    s = [sum((x - x0) ** k for x, _ in pts) for k in range(5)]
    t = [sum(y * (x - x0) ** k for x, y in pts) for k in range(3)]
    a = [[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]]
    c = solve3(a, t)
    return x0 - c[1] / (2 * c[2]), math.sqrt(-1.0 / (2 * c[2]))


def solve3(a, b):
    m = [row[:] + [v] for row, v in zip(a, b)]
    for i in range(3):
        k = max(range(i, 3), key=lambda r: abs(m[r][i]))
        m[i], m[k] = m[k], m[i]
        for r in range(3):
            if r != i:
                f = m[r][i] / m[i][i]
                m[r] = [x - f * y for x, y in zip(m[r], m[i])]
    return [m[i][3] / m[i][i] for i in range(3)]


def misfit(rows):
    """(1/2) sum |P - G| dh of density rows, and its s.e. from density_err (pooled rows)."""
    hs = [float(r["h"]) for r in rows]
    dh = (hs[-1] - hs[0]) / (len(hs) - 1)
    m = 0.5 * sum(abs(float(r["density"]) - float(r["gauss_density"] or 0)) for r in rows) * dh
    errs = [float(r.get("density_err") or r.get("density_se") or 0) for r in rows]
    return m, 0.5 * dh * math.sqrt(sum(e * e for e in errs))


def height_rows(table, d, p, per_seed):
    fig6 = series(read(os.path.join(d, "fig6.csv")))
    paper_c = "\"the center of the distribution shifts to higher values of h when q_s/q_l is decreased\""
    paper_g = "\"the excellent description that a Gaussian function provides\""
    qs6 = p["QS_FIG6"]
    load = p["P_FIG3"][0]
    for h in ("0.3", "0.8"):
        centres = {}
        for q in qs6:
            rows = fig6["H=%s qs/ql=%s" % (h, q)]
            seeds = int(rows[0]["seeds"])
            mu, _ = gauss_from_density(rows)
            # s.e. of the histogram's mean from the per-bin s.e. (delta method, bins independent)
            hs = [float(r["h"]) for r in rows]
            dh = (hs[-1] - hs[0]) / (len(hs) - 1)
            se = dh * math.sqrt(sum(((x - mu) * float(r["density_err"])) ** 2 for x, r in zip(hs, rows)))
            t = t975(seeds - 1)
            table.add("P(h) centre at H=%s qs/ql=%s p=%s (pooled)" % (h, q, load), paper_c, (mu, mu - t * se, mu + t * se, seeds),
                      "fig6.csv: the pooled Gaussian's mean (h in a); interval from the per-bin s.e. over seeds")
            centres[q] = (mu, mu - t * se, mu + t * se, seeds)
            m, mse = misfit(rows)
            table.add("P(h) Gaussian misfit at H=%s qs/ql=%s p=%s (pooled)" % (h, q, load), paper_g, (m, max(0.0, m - t * mse), m + t * mse, seeds),
                      "fig6.csv: (1/2) sum |P - Gauss| dh, the share of the weight the Gaussian misplaces")
        lo, hi = qs6[0], qs6[-1]
        table.add("P(h) centre at qs/ql=%s minus at qs/ql=%s H=%s (pooled)" % (lo, hi, h), paper_c,
                  difference(centres[lo], centres[hi]), "fig6.csv; positive: the centre is higher at the smaller q_s/q_l")
    if not per_seed:
        return
    runs = {}
    for r in per_seed:
        runs.setdefault((r["H"], r["qs_over_ql"], r["seed"]), []).append(r)
    for h in ("0.3", "0.8"):
        centres = {}
        for q in qs6:
            keys = sorted(k for k in runs if k[:2] == (h, q))
            centres[q] = {k[2]: float(runs[k][0]["gauss_mean"]) for k in keys}
            table.add("P(h) centre at H=%s qs/ql=%s p=%s (per seed)" % (h, q, load), paper_c, mean_ci(centres[q].values()),
                      "per-seed/height-dist.csv: gauss_mean (h in a)")
            table.add("P(h) Gaussian misfit at H=%s qs/ql=%s p=%s (per seed)" % (h, q, load), paper_g,
                      mean_ci([misfit(runs[k])[0] for k in keys]),
                      "per-seed/height-dist.csv: (1/2) sum |P - Gauss| dh of each seed's own fit")
        lo, hi = qs6[0], qs6[-1]
        diff = [centres[lo][s] - centres[hi][s] for s in centres[lo] if s in centres[hi]]
        table.add("P(h) centre at qs/ql=%s minus at qs/ql=%s H=%s (per seed; paired)" % (lo, hi, h), paper_c, mean_ci(diff),
                  "per-seed/height-dist.csv; positive: the centre is higher at the smaller q_s/q_l")


# --- Conclusions: A_linear and the share with more decades ----------------------------------

def parse_ours(s):
    m = re.match(r"^\s*([-0-9.eE+]+)\s*(?:\[([-0-9.eE+]+);\s*([-0-9.eE+]+)\])?\s*\((\d+) seeds?\)", s)
    if not m:
        return None
    f = lambda x: float(x) if x else float("nan")
    return f(m.group(1)), f(m.group(2)), f(m.group(3)), int(m.group(4))


def width_rows(table, d, p):
    """The ratio of P(h)'s Gaussian width at the two roughness ratios of Fig. 6 (paper-check.csv),
    its interval from the two intervals (relative errors in quadrature)."""
    paper_w = "\"the width of the distribution shows inverse proportionality with q_s/q_l\""
    widths = {}
    for r in read(os.path.join(d, "paper-check.csv")):
        m = re.match(r"^P\(h\) Gaussian width at H=([0-9.]+) qs/ql=(\d+)$", r["quantity"])
        v = parse_ours(r["ours"]) if m else None
        if v:
            widths[(m.group(1), m.group(2))] = v
    lo, hi = p["QS_FIG6"][0], p["QS_FIG6"][-1]
    for h in ("0.3", "0.8"):
        a, b = widths.get((h, lo)), widths.get((h, hi))
        if not (a and b):
            continue
        rel = lambda v: (v[2] - v[1]) / 2 / t975(v[3] - 1) / v[0]
        r = a[0] / b[0]
        half = t975(min(a[3], b[3]) - 1) * r * math.hypot(rel(a), rel(b))
        table.add("P(h) width at qs/ql=%s over qs/ql=%s H=%s" % (lo, hi, h), paper_w + " (ratio %g)" % (int(hi) / int(lo)),
                  (r, r - half, r + half, min(a[3], b[3])), "P(h) Gaussian width rows of paper-check.csv")


def conclusion_rows(table, d, p):
    paper_l = "\"A_linear/A_real ≈ 70% of the contact region\" (up to three decades)"
    check = read(os.path.join(d, "paper-check.csv"))
    qs = int(p["QS"][0])
    for r in check:
        m = re.match(r"^A_Hertz/A_real at qa/qs=(\d+) p=([0-9.]+) \(cluster estimator\)$", r["quantity"])
        if not m:
            continue
        v = parse_ours(r["ours"])
        if v is None:
            continue
        qa = int(m.group(1))
        table.add("A_linear/A_real at qa/qs=%d qs/ql=%d p=%s" % (qa, int(p["N"][0]) // qa, m.group(2)), paper_l,
                  (1 - v[0], 1 - v[2], 1 - v[1], v[3]), "1 - A_Hertz/A_real of paper-check.csv (Fig. 7 q_s/q_l series)")
    dec = read(os.path.join(d, "fig11-table.csv"))
    dq = p["DECADES_QS"][0]
    for r in dec:
        v = [float(r["hertz_fraction_cluster" + s] or "nan") for s in ("", "_ci_low", "_ci_high")]
        table.add("A_linear/A_real at qa/qs=%s qs/ql=%s p=%s" % (r["qa_over_qs"], dq, p["DECADES_LOAD"][0]), paper_l,
                  (1 - v[0], 1 - v[2], 1 - v[1], int(r["hertz_fraction_cluster_seeds"])),
                  "1 - hertz_fraction_cluster of fig11-table.csv (three decades)")
    paper_r = "\"a sustained increase in the number of clusters that belong to the Hertzian region\""
    ref = {r["qa_over_qs"]: r for r in read(os.path.join(d, "fig10-H0.3-p%s.csv" % p["DECADES_LOAD"][0]))}
    cq = p["CONV_QS"][0]
    for r in dec:
        q = r["qa_over_qs"]
        if q not in ref:
            continue
        a, b = ref[q], r
        col = "hertz_fraction_cluster"
        ma, mb = float(a[col]), float(b[col])
        na, nb = int(a[col + "_seeds"]), int(b[col + "_seeds"])
        sa = float(a[col + "_se"]) if a[col + "_se"] else float("nan")
        sb = float(b[col + "_se"]) if b[col + "_se"] else float("nan")
        dlt = mb - ma
        if na > 1 and nb > 1:
            se = math.hypot(sa, sb)
            dof = se ** 4 / (sa ** 4 / (na - 1) + sb ** 4 / (nb - 1))
            h = t975(dof) * se
            stat = (dlt, dlt - h, dlt + h, min(na, nb))
        elif na > 1:
            # One seed at DECADES_QS: the prediction interval of one more surface drawn with the
            # spread over seeds at CONV_QS, sd sqrt(1 + 1/na) = se sqrt(na + 1).
            h = t975(na - 1) * sa * math.sqrt(na + 1)
            stat = (dlt, dlt - h, dlt + h, 1)
        else:
            stat = (dlt, float("nan"), float("nan"), 1)
        table.add("A_Hertz/A_real at qa/qs=%s: qs/ql=%s minus qs/ql=%s (p=%s H=0.3)" % (q, dq, cq, p["DECADES_LOAD"][0]),
                  paper_r, stat,
                  "fig11-table.csv minus fig10-H0.3-p%s.csv, cluster estimator; Welch interval (one seed at qs/ql=%s: "
                  "prediction interval of one surface)" % (p["DECADES_LOAD"][0], dq))


# --- collect -----------------------------------------------------------------------------

def collect(scale, build, out, seeds):
    p = scale_params(scale) or fail("no scale %s (data/scales/%s.mk)" % (scale, scale))
    n = p["N"][0]
    bin_dir = os.environ.get("BIN", os.path.join(ROOT, "target", "release"))
    tool = os.path.join(bin_dir, "cluster-stats")
    if not os.access(tool, os.X_OK):
        fail("no %s (set BIN to the folder of the tools)" % tool)
    os.makedirs(os.path.join(out, "per-seed"), exist_ok=True)
    area_runs = [("0.3", p["QS"][0], p["P1"][0]), ("0.8", p["QS"][0], p["P1"][0])]
    area_runs += [("0.3", q, p["P_FIG3"][0]) for q in p["QS_SWEEP"]]
    rows, header = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for h, q, load in sorted(set(area_runs)):
            for s in seeds:
                run = os.path.join(build, "run", "H%s-N%s-qs%s-s%s" % (h, n, q, s), "p" + load)
                labels = os.path.join(run, "labels.npy")
                if not os.path.exists(labels):
                    fail("no %s: run `make figures SCALE=%s` first" % (labels, scale))
                dist = os.path.join(tmp, "area-dist.csv")
                subprocess.run([tool, labels, os.path.join(run, "pressure.npy"), "--area-dist", dist], check=True)
                with open(dist, newline="") as f:
                    r = csv.reader(f)
                    hd = next(r)
                    header = header or ["H", "qs_over_ql", "load", "seed"] + hd
                    rows += [[h, q, load, s] + line for line in r]
    write_csv(os.path.join(out, "per-seed", "area-dist.csv"), header, rows)
    rows, header = [], None
    for h in ("0.3", "0.8"):
        for q in p["QS_FIG6"]:
            for s in seeds:
                f = os.path.join(build, "run", "H%s-N%s-qs%s-s%s" % (h, n, q, s), "p" + p["P_FIG3"][0], "height-dist.csv")
                if not os.path.exists(f):
                    fail("no %s: run `make figures SCALE=%s` first" % (f, scale))
                with open(f, newline="") as fh:
                    r = csv.reader(fh)
                    hd = next(r)
                    header = header or ["H", "qs_over_ql", "load", "seed"] + hd
                    rows += [[h, q, p["P_FIG3"][0], s] + line for line in r]
    write_csv(os.path.join(out, "per-seed", "height-dist.csv"), header, rows)


def write_csv(path, header, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    os.replace(tmp, path)


def main(argv):
    if len(argv) >= 4 and argv[0] == "collect":
        seeds = argv[4:] or [str(s) for s in range(1, 9)]
        collect(argv[1], argv[2], argv[3], seeds)
        return
    if len(argv) != 2:
        fail("usage: paper-statements.py SCALE DIR | collect SCALE BUILD OUT [SEEDS...]")
    p = scale_params(argv[0]) or fail("no scale %s (data/scales/%s.mk)" % (argv[0], argv[0]))
    d = argv[1]
    for f in ("fig4.csv", "fig5.csv", "fig6.csv", "paper-check.csv", "fig11-table.csv"):
        if not os.path.exists(os.path.join(d, f)):
            fail("no %s in %s" % (f, d))
    area = os.path.join(d, "per-seed", "area-dist.csv")
    heights = os.path.join(d, "per-seed", "height-dist.csv")
    table = Table()
    tail_rows(table, d, p, read(area) if os.path.exists(area) else None)
    height_rows(table, d, p, read(heights) if os.path.exists(heights) else None)
    width_rows(table, d, p)
    conclusion_rows(table, d, p)
    table.write(sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1:])
