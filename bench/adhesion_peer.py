#!/usr/bin/env python3
"""Adhesive contact of one random surface: gfmd-relax beside ContactMechanics/Adhesion.

Both codes solve the same periodic problem: a self-affine surface from gen-surface, the
elastic half-space of modulus E', the hard wall, and the exponential law of the
contact-mechanics challenge (energy per area -W exp(-g/rho)), at one approach. Each runs at a
list of tolerances; each result's error is its distance from a reference (gfmd-relax at
--ref-tol), in the force and in the repulsive contact area. The table printed has, per run,
the code, its tolerance, the mean pressure, the repulsive area fraction, the two errors and
the wall-clock seconds; the last lines pair every ContactMechanics run with the fastest
gfmd-relax run whose errors are no larger (equal error) and give the time ratio.

Usage (a venv of its own; the tools built in release):

    python3 -m venv VENV
    VENV/bin/pip install ContactMechanics Adhesion SurfaceTopography
    cargo build --release -p gfmd-cli
    VENV/bin/python bench/adhesion_peer.py                # 1024², the benchmark
    VENV/bin/python bench/adhesion_peer.py --n 256        # a quick run (about a minute)

Run it on a quiet machine: the times are wall-clock seconds of whole solves (ContactMechanics'
includes Python's overhead, gfmd-relax's its reading and writing of files).

Conventions. gfmd-relax's approach d puts the sheet's rigid position at max(h) - d with a
displacement of zero mean. ContactMechanics' gap is disp - h - offset with a periodic
half-space whose mean displacement is held by a spring (stiffness_q0, the lowest non-zero
stiffness by default); so ContactMechanics is run first at offset = d - max(h), and
gfmd-relax at the approach that ContactMechanics actually reached, d - mean(disp), the same
gap field. A node is in repulsive contact in ContactMechanics where its
gap is 0 (compute_nb_contact_pts; its compute_nb_repulsive_pts, which also asks for a positive
net pressure, is printed beside it); in gfmd-relax where its repulsive pressure is (path.csv:
repulsive_fraction).
"""

import argparse
import csv
import os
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
    p.add_argument("--tol", default="1e-4,1e-6,1e-8", help="gfmd-relax's --tol list")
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
    """One ContactMechanics/Adhesion solve: (mean pressure, repulsive fraction, seconds,
    approach reached)."""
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
    start = time.perf_counter()
    sol = system.minimize_proxy(offset=offset, lbounds="auto",
                                options=dict(gtol=gtol * a.modulus, ftol=0, maxcor=3,
                                             maxiter=a.max_iter))
    seconds = time.perf_counter() - start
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
    return pressure, repulsive, seconds, approach - disp.mean(), sol.success


def gfmd(a, surf, approach, tol, name):
    """One gfmd-relax solve: (mean pressure, repulsive fraction, seconds)."""
    out = os.path.join(a.work_dir, name)
    start = time.perf_counter()
    run([os.path.join(a.bin, "gfmd-relax"), surf, "--approach=" + repr(float(approach)),
         "--adhesion", "exp", "--work", str(a.work), "--range", str(a.range),
         "--modulus", str(a.modulus), "--tol", str(tol), "--max-iter", str(a.max_iter),
         "-q", "-o", out])
    seconds = time.perf_counter() - start
    with open(os.path.join(out, "path.csv")) as f:
        row = list(csv.DictReader(f))[-1]
    return float(row["mean_pressure"]), float(row["repulsive_fraction"]), seconds


def main():
    a = parse_args()
    surf, heights = surface(a)
    approach = a.approach * heights.std()
    print(f"# N = {a.n}, H = {a.hurst}, rms slope {a.rms_slope}, seed {a.seed}, E' = {a.modulus}, "
          f"exp law W = {a.work}, rho = {a.range}, approach {approach:.6g}")
    rows = []
    reached = None
    for gtol in [float(t) for t in a.cm_gtol.split(",")]:
        p, area, sec, reached_d, ok = contact_mechanics(a, heights, approach, gtol)
        rows.append(["ContactMechanics", gtol, p, area, sec, ok])
        reached = reached_d if reached is None else reached
    # gfmd-relax at the approach ContactMechanics reached (its mean displacement differs from
    # 0 by its q = 0 spring); the first run's, as the loosest runs move it least.
    ref_p, ref_area, _ = gfmd(a, surf, reached, a.ref_tol, "reference")
    for tol in [float(t) for t in a.tol.split(",")]:
        p, area, sec = gfmd(a, surf, reached, tol, f"tol{tol}")
        rows.append(["gfmd-relax", tol, p, area, sec, True])
    print(f"# reference: gfmd-relax --tol {a.ref_tol} at approach {reached:.9g}: "
          f"mean pressure {ref_p:.9g}, repulsive fraction {ref_area:.9g}")
    w = csv.writer(sys.stdout)
    w.writerow(["code", "tol", "mean_pressure", "repulsive_fraction", "force_error",
                "area_error", "seconds", "converged"])
    for code, tol, p, area, sec, ok in rows:
        fe = abs(p - ref_p) / abs(ref_p)
        ae = abs(area - ref_area) / ref_area if ref_area > 0 else float("nan")
        w.writerow([code, tol, f"{p:.9g}", f"{area:.9g}", f"{fe:.3g}", f"{ae:.3g}", f"{sec:.3f}",
                    "yes" if ok else "no"])
    print("# equal error: each ContactMechanics run beside the fastest gfmd-relax run whose "
          "force and area errors are no larger")
    ours = [r for r in rows if r[0] == "gfmd-relax"]
    for code, tol, p, area, sec, _ in rows:
        if code != "ContactMechanics":
            continue
        fe, ae = abs(p - ref_p) / abs(ref_p), abs(area - ref_area) / max(ref_area, 1e-300)
        fits = [r for r in ours
                if abs(r[2] - ref_p) / abs(ref_p) <= fe and abs(r[3] - ref_area) / max(ref_area, 1e-300) <= ae]
        if fits:
            best = min(fits, key=lambda r: r[4])
            print(f"# gtol {tol:g} ({sec:.2f} s) ~ gfmd-relax --tol {best[1]:g} ({best[4]:.2f} s): "
                  f"time ratio {sec / best[4]:.1f}")
        else:
            print(f"# gtol {tol:g} ({sec:.2f} s): no gfmd-relax run as accurate in this list")


if __name__ == "__main__":
    main()
