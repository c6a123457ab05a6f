#!/usr/bin/env python3
"""The cost of one slab-decomposed cg solve on k machines, from what scripts/scaling.sh measured.

    python3 scripts/scaling-model.py data/scaling/measured.csv > data/scaling/model.csv

Per Green's function application, for an N x N grid shared by k machines with one rank each:
- memory per machine: the bytes per node that the largest measured two-rank run held (peak
  resident memory of both ranks over the nodes), times N^2 / k;
- bytes each machine sends: two all-to-alls of its band of the half spectrum (N x (N/2 + 1)
  complex doubles over k machines), all but the 1/k it keeps: 2 * 16 * N (N/2 + 1) / k * (k - 1) / k;
- compute: the measured seconds per application of one process on this machine's 2 cores at the
  largest measured grid, scaled by N^2 log N^2 and divided by k (machines like this one);
- exchange: the bytes sent over the link (10 or 100 Gb/s), not overlapped with the compute.
"""
import csv
import math
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
threads = [r for r in rows if r["layout"] == "threads"]
ranks = [r for r in rows if r["layout"] == "ranks"]
ref = max(threads, key=lambda r: int(r["n"]))
n_ref = int(ref["n"])
t_ref = float(ref["seconds_per_application"])
big = max(ranks, key=lambda r: int(r["n"]))
bytes_per_node = float(big["peak_rss_mb_per_rank"]) * 2**20 * int(big["ranks"]) / int(big["n"]) ** 2

out = csv.writer(sys.stdout, lineterminator="\n")
out.writerow(["n", "machines", "memory_gb_per_machine", "gb_sent_per_machine", "compute_s",
              "exchange_s_10gbps", "exchange_s_100gbps", "application_s_10gbps", "application_s_100gbps"])
for n in (32768, 65536):
    for k in (2, 4, 8, 16, 32, 64):
        memory = bytes_per_node * n * n / k / 1e9
        sent = 2 * 16 * n * (n // 2 + 1) / k * (k - 1) / k / 1e9
        compute = t_ref * (n * n * math.log(n * n)) / (n_ref * n_ref * math.log(n_ref * n_ref)) / k
        e10, e100 = sent / 1.25, sent / 12.5
        out.writerow([n, k, f"{memory:.1f}", f"{sent:.2f}", f"{compute:.2f}", f"{e10:.2f}", f"{e100:.3f}",
                      f"{compute + e10:.2f}", f"{compute + e100:.2f}"])
