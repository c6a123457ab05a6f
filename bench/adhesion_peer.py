#!/usr/bin/env python3
"""Adhesive contact of one random surface: gfmd-relax beside ContactMechanics/Adhesion.

Both codes solve the same periodic problem: a self-affine surface from gen-surface, the
elastic half-space of modulus E', the hard wall, and the exponential law of the
contact-mechanics challenge (energy per area -W exp(-g/rho)), at one approach. Each runs at a
list of tolerances. The two codes' tolerances do not mean the same thing (ContactMechanics'
gtol bounds the largest projected gradient, gfmd-relax's --tol its scaled complementarity
residual), so equal error is defined on the results: each result's error is its distance from
one tight reference (gfmd-relax at --ref-tol, at the approach of ContactMechanics' tightest
run), relative in the force and in the repulsive contact area, and the printed distance of
ContactMechanics' tightest run from that reference says how well the two codes agree on the
problem. The table printed has, per run, the code, its tolerance, the mean pressure, the
repulsive area fraction, the two errors, and the wall-clock and CPU seconds; the last lines
pair every ContactMechanics run with the fastest (in CPU seconds) gfmd-relax run whose errors
are both no larger (equal error) and give the ratios of the two times.

Usage (a venv of its own; the tools built in release):

    python3 -m venv VENV
    VENV/bin/pip install ContactMechanics Adhesion SurfaceTopography
    cargo build --release -p gfmd-cli
    VENV/bin/python bench/adhesion_peer.py                # 1024², the benchmark
    VENV/bin/python bench/adhesion_peer.py --n 256        # a quick run (about a minute)

Run it on a quiet machine: the times are those of whole solves (ContactMechanics' includes
Python's overhead but not the set-up of its system, gfmd-relax's the start of the process and
its reading and writing of files). CPU seconds are the process's (ContactMechanics) and the
child's (gfmd-relax, all its threads) user and system time: on a shared machine their ratio is
the estimate to trust, under the same nice for both.

Conventions. gfmd-relax's approach d puts the sheet's rigid position at max(h) - d with a
displacement of zero mean. ContactMechanics' gap is disp - h - offset with a periodic
half-space whose mean displacement is held by a spring (stiffness_q0, the lowest non-zero
stiffness by default); so ContactMechanics is run first at offset = d - max(h), and
gfmd-relax at the approach that ContactMechanics' tightest run reached, d - mean(disp), the
same gap field (a looser run's error in its mean displacement is part of its error). A node
is in repulsive contact in ContactMechanics where its gap is 0 (compute_nb_contact_pts; its
compute_nb_repulsive_pts, which also asks for a positive net pressure, is printed beside it);
in gfmd-relax where its repulsive pressure is (path.csv: repulsive_fraction).
"""

import argparse
import csv
import os
import resource
import subprocess
import sys
import time

import numpy as np


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=1024, help="grid size N (N x N) [1024]")
    p.add_argument("--hurst", type=float, default=0.8, help="Hurst exponent [0.8]")
    p.add_argument("--qs", type=int, default=0, help="short cut-off q_s [N/16]")
    p.add_argument("--rms-slope", type=float, default=0.1, help="rms slope [0.1]")
    p.add_argument("--seed", type=int, default=1, help="surface seed [1]")
    p.add_argument("--modulus", type=float, default=8.0 / 3.0, help="E' [8/3, lattice units]")
    p.add_argument("--work", type=float, default=0.05, help="work of adhesion W [0.05]")
    p.add_argument("--range", type=float, default=1.0, help="range rho [1]")
    p.add_argument("--approach", type=float, default=0.0,
                   help="approach d in units of the rms height [0: first touch of the highest peak]")
    p.add_argument("--cm-gtol", default="1e-4,1e-6,1e-8",
                   help="ContactMechanics' tolerances (L-BFGS-B gtol on the largest projected "
                        "force per node, divided by E' here), comma separated")
    p.add_argument("--cm-maxcor", type=int, default=3,
                   help="ContactMechanics' L-BFGS-B memory (maxcor) [3]")
    p.add_argument("--tol", default="1e-3,1e-4,1e-6,1e-8", help="gfmd-relax's --tol list")
    p.add_argument("--ref-tol", type=float, default=1e-11, help="the reference's --tol [1e-11]")
    p.add_argument("--bin", default="target/release", help="folder of the tools [target/release]")
    p.add_argument("--work-dir", default="build/bench/adhesion-peer",
                   help="where the surface and the runs go [build/bench/adhesion-peer]")
    p.add_argument("--max-iter", type=int, default=100000, help="iteration cap of both codes")
    return p.parse_args()


def run(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"adhesion_peer: {' '.join(cmd)} failed ({out.returncode}): {out.stderr.strip()}")
    return out


def surface(a):
    os.makedirs(a.work_dir, exist_ok=True)
    qs = a.qs or a.n // 16
    path = os.path.join(a.work_dir, f"surf-N{a.n}-H{a.hurst}-qs{qs}-g{a.rms_slope}-s{a.seed}.npy")
    if not os.path.exists(path):
        run([os.path.join(a.bin, "gen-surface"), "--n", str(a.n), "--hurst", str(a.hurst),
             "--ql", "1", "--qs", str(qs), "--rms-slope", str(a.rms_slope),
             "--seed", str(a.seed), "-o", path])
    return path, np.load(path)


def contact_mechanics(a, heights, approach, gtol):
    """One ContactMechanics/Adhesion solve: (mean pressure, repulsive fraction, wall-clock and
    CPU seconds, approach reached, converged)."""
    from Adhesion.Interactions import Exponential
    from Adhesion.System import BoundedSmoothContactSystem, make_system
    from ContactMechanics import PeriodicFFTElasticHalfSpace
    from SurfaceTopography import Topography

    n = heights.shape[0]
    topo = Topography(heights, physical_sizes=(float(n), float(n)), periodic=True)
    substrate = PeriodicFFTElasticHalfSpace((n, n), a.modulus, physical_sizes=(float(n), float(n)))
    system = make_system(interaction=Exponential(a.work, a.range), surface=topo,
                         substrate=substrate, system_class=BoundedSmoothContactSystem)
    offset = approach - heights.max()
    start, cpu = time.perf_counter(), time.process_time()
    sol = system.minimize_proxy(offset=offset, lbounds="auto",
                                options=dict(gtol=gtol * a.modulus, ftol=0, maxcor=a.cm_maxcor,
                                             maxiter=a.max_iter))
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    if not sol.success:
        print(f"# ContactMechanics gtol {gtol}: not converged ({sol.message})", file=sys.stderr)
    disp = sol.x.reshape((n, n))
    system.evaluate(disp, offset, forces=True)
    pressure = system.compute_normal_force() / (n * n)
    # In contact where the gap is zero (the hard wall carries a repulsive part there), as
    # gfmd-relax counts repulsive_fraction; ContactMechanics' own compute_nb_repulsive_pts
    # counts only the nodes where the net pressure (repulsion less the attraction at zero gap)
    # is positive, and is printed beside it.
    repulsive = system.compute_nb_contact_pts() / (n * n)
    net = system.compute_nb_repulsive_pts() / (n * n)
    print(f"# ContactMechanics gtol {gtol}: gap-zero fraction {repulsive:.6g}, net-repulsive "
          f"fraction {net:.6g}, iterations {sol.nit}", file=sys.stderr)
    return pressure, repulsive, seconds, cpu, approach - disp.mean(), sol.success


def gfmd(a, surf, approach, tol, name):
    """One gfmd-relax solve: (mean pressure, repulsive fraction, wall-clock and CPU seconds)."""
    out = os.path.join(a.work_dir, name)
    start, cpu = time.perf_counter(), children_cpu()
    run([os.path.join(a.bin, "gfmd-relax"), surf, "--approach=" + repr(float(approach)),
         "--adhesion", "exp", "--work", str(a.work), "--range", str(a.range),
         "--modulus", str(a.modulus), "--tol", str(tol), "--max-iter", str(a.max_iter),
         "-q", "-o", out])
    seconds, cpu = time.perf_counter() - start, children_cpu() - cpu
    with open(os.path.join(out, "path.csv")) as f:
        row = list(csv.DictReader(f))[-1]
    return float(row["mean_pressure"]), float(row["repulsive_fraction"]), seconds, cpu


def children_cpu():
    """User and system CPU seconds of the finished child processes."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main():
    a = parse_args()
    surf, heights = surface(a)
    approach = a.approach * heights.std()
    print(f"# N = {a.n}, H = {a.hurst}, rms slope {a.rms_slope}, seed {a.seed}, E' = {a.modulus}, "
          f"exp law W = {a.work}, rho = {a.range}, approach {approach:.6g}")
    rows = []
    gtols = sorted(float(t) for t in a.cm_gtol.split(","))
    reached = None
    for gtol in gtols:
        p, area, sec, cpu, reached_d, ok = contact_mechanics(a, heights, approach, gtol)
        rows.append(["ContactMechanics", gtol, p, area, sec, cpu, ok])
        reached = reached_d if reached is None else reached
    # gfmd-relax at the approach ContactMechanics reached (its mean displacement sits on its
    # q = 0 spring): that of the tightest run, the nearest to its exact solution, so that a
    # looser run's error in the mean displacement counts as the error it is.
    ref_p, ref_area, _, _ = gfmd(a, surf, reached, a.ref_tol, "reference")
    for tol in sorted((float(t) for t in a.tol.split(",")), reverse=True):
        p, area, sec, cpu = gfmd(a, surf, reached, tol, f"tol{tol}")
        rows.append(["gfmd-relax", tol, p, area, sec, cpu, True])
    print(f"# reference: gfmd-relax --tol {a.ref_tol} at approach {reached:.9g}: "
          f"mean pressure {ref_p:.9g}, repulsive fraction {ref_area:.9g}")

    def errors(r):
        return abs(r[2] - ref_p) / abs(ref_p), abs(r[3] - ref_area) / max(ref_area, 1e-300)

    w = csv.writer(sys.stdout)
    w.writerow(["code", "tol", "mean_pressure", "repulsive_fraction", "force_error",
                "area_error", "seconds", "cpu_seconds", "converged"])
    for r in rows:
        fe, ae = errors(r)
        w.writerow([r[0], r[1], f"{r[2]:.9g}", f"{r[3]:.9g}", f"{fe:.3g}", f"{ae:.3g}",
                    f"{r[4]:.3f}", f"{r[5]:.3f}", "yes" if r[6] else "no"])
    print("# equal error: each ContactMechanics run beside the fastest gfmd-relax run whose "
          "force and area errors are no larger; ratios of wall-clock and of CPU seconds")
    ours = [r for r in rows if r[0] == "gfmd-relax"]
    for r in rows:
        if r[0] != "ContactMechanics":
            continue
        fe, ae = errors(r)
        fits = [o for o in ours if errors(o)[0] <= fe and errors(o)[1] <= ae]
        if fits:
            best = min(fits, key=lambda o: o[5])
            print(f"# gtol {r[1]:g} ({r[4]:.2f} s, {r[5]:.2f} CPU s) ~ gfmd-relax --tol "
                  f"{best[1]:g} ({best[4]:.2f} s, {best[5]:.2f} CPU s): time ratio "
                  f"{r[4] / best[4]:.1f}, CPU ratio {r[5] / best[5]:.1f}")
        else:
            print(f"# gtol {r[1]:g} ({r[4]:.2f} s): no gfmd-relax run as accurate in this list")


if __name__ == "__main__":
    main()
