#!/usr/bin/env python3
"""The cost of one slab-decomposed solve on k machines, per solver, from what scripts/scaling.sh
measured.

    python3 scripts/scaling-model.py data/scaling/measured.csv > data/scaling/model.csv

Per Green's function application, for an N x N grid shared by k machines with one rank each, for
each solver measured:
- memory per machine: what every rank holds whole, the point-response table (a quarter of the
  field, 8 (N/2 + 1)^2 bytes), plus the rest, which goes by the band: the bytes per node of the
  band that the largest measured two-rank run held beside its table (peak resident memory of a
  rank less the table, over N^2/2 nodes), times N^2 / k;
- bytes each machine sends: two all-to-alls of its band of the half spectrum (N x (N/2 + 1)
  complex doubles over k machines), all but the 1/k it keeps: 2 * 16 * N (N/2 + 1) / k * (k - 1) / k;
- compute: the measured seconds per application of one process on this machine's 2 cores at the
  largest measured grid whose side is a power of two (as 32768 and 65536 are: other sides
  transform more slowly per node), scaled by N^2 log N^2 and divided by k (machines like this
  one);
- exchange: the bytes sent over the link (10 or 100 Gb/s), not overlapped with the compute.
"""
import csv
import math
import sys


def table_bytes(n):
    return 8 * (n // 2 + 1) ** 2


rows = list(csv.DictReader(open(sys.argv[1])))
out = csv.writer(sys.stdout, lineterminator="\n")
out.writerow(["solver", "n", "machines", "memory_gb_per_machine", "gb_sent_per_machine", "compute_s",
              "exchange_s_10gbps", "exchange_s_100gbps", "application_s_10gbps", "application_s_100gbps"])
for solver in sorted({r["solver"] for r in rows}):
    mine = [r for r in rows if r["solver"] == solver]
    powers_of_two = [r for r in mine if r["layout"] == "threads" and int(r["n"]) & (int(r["n"]) - 1) == 0]
    ref = max(powers_of_two, key=lambda r: int(r["n"]))
    n_ref, t_ref = int(ref["n"]), float(ref["seconds_per_application"])
    big = max((r for r in mine if r["layout"] == "ranks"), key=lambda r: int(r["n"]))
    n_big, ranks = int(big["n"]), int(big["ranks"])
    rank_bytes = float(big["peak_rss_mb_per_rank"]) * 2**20
    band_bytes_per_node = (rank_bytes - table_bytes(n_big)) * ranks / n_big**2
    for n in (32768, 65536):
        for k in (2, 4, 8, 16, 32, 64):
            memory = (band_bytes_per_node * n * n / k + table_bytes(n)) / 1e9
            sent = 2 * 16 * n * (n // 2 + 1) / k * (k - 1) / k / 1e9
            compute = t_ref * (n * n * math.log(n * n)) / (n_ref * n_ref * math.log(n_ref * n_ref)) / k
            e10, e100 = sent / 1.25, sent / 12.5
            out.writerow([solver, n, k, f"{memory:.1f}", f"{sent:.2f}", f"{compute:.2f}", f"{e10:.2f}",
                          f"{e100:.3f}", f"{compute + e10:.2f}", f"{compute + e100:.2f}"])
