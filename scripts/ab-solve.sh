#!/bin/bash
# ab-solve.sh A_BIN B_BIN SURFACE.npy [ROUNDS] [LOADS]: time two builds' gfmd-relax on one
# surface in turn, so that the machine's drift falls on both. Each round first times one
# Green's function application (B's gfmd-bench --parts), then solves every load with A, then
# with B, each with --history. One CSV row per solve: the application's ms, the time to the
# last history row, and that time over the applications the iterations made (from the first
# row, and from the third). A_BIN and B_BIN are folders holding gfmd-relax (and gfmd-bench).
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: ab-solve.sh A_BIN B_BIN SURFACE.npy [ROUNDS] [LOADS]" >&2; exit 2; }
a=$1; b=$2; surface=$3; rounds=${4:-3}; loads=${5:-0.002 0.006}
n=$(head -c 200 "$surface" | grep -ao "shape': ([0-9]*" | grep -o "[0-9]*$") \
  || { echo "ab-solve.sh: error: cannot read the shape of $surface" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "binary,round,pressure,application_ms,last_row_s,iterations_over_ffts,from_third_over_ffts"
for round in $(seq 1 "$rounds"); do
  app=$("$b/gfmd-bench" --parts "$n" --repeat 1 | tail -1 | cut -d, -f3)
  for bin in "$a" "$b"; do
    for p in $loads; do
      "$bin/gfmd-relax" "$surface" --pressure "$p" -o "$work/run" -q --history "$work/h.csv"
      awk -F, -v bin="$bin" -v p="$p" -v app="$app" -v r="$round" '
        NR==2 {s0=$2; a0=$5} NR==4 {s2=$2; a2=$5} {s=$2; a=$5}
        END {printf "%s,%d,%s,%.1f,%.2f,%.3f,%.3f\n", bin, r, p, app, s, (s-s0)/((a-a0)*app/1000), (s-s2)/((a-a2)*app/1000)}' "$work/h.csv"
    done
  done
done
