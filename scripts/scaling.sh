#!/usr/bin/env bash
# One solve per grid, in one process on 2 threads and on 2 MPI ranks of 1 thread each:
# seconds per Green's function application (from the history, iterations 1 to last), the share
# of the solve spent in the all-to-alls, and the peak memory of each process.
#
#   scripts/scaling.sh OUT.csv N1 N2 ...      (make mpi first; needs mpirun)
#   SOLVER=bccg TOL=1e-6 scripts/scaling.sh OUT.csv N1 ...
#   LAYOUTS=ranks scripts/scaling.sh OUT.csv N1 ...   (the two-rank runs only)
#
# Each grid's surface is H = 0.3, q_l = 1, q_s = 64, rms slope 0.031 (the paper's), solved at
# p̄ = 0.002 in lattice units (E' = 8/3) by SOLVER (default cg) to TOL (default 1e-2: the time
# per application does not depend on the tolerance). Run it on a quiet machine.
set -euo pipefail
out=$1; shift
B=${MPI_BIN:-target/mpi/release}
work=${WORK:-build/scaling}
solver=${SOLVER:-cg}
tol=${TOL:-1e-2}
layouts=${LAYOUTS:-threads ranks}
mkdir -p "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "n,solver,tol,layout,ranks,threads,applications,seconds,seconds_per_application,exchange_share,peak_rss_mb_per_rank" > "$out"

# The history's seconds per application between iteration 1 and the last.
per_application() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
           NR == 3 { t0 = $c["seconds"]; a0 = $c["applications"] }
           { t = $c["seconds"]; a = $c["applications"] }
           END { printf "%.6g", (t - t0) / (a - a0) }' "$1"
}
column() { awk -F, -v k="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == k) c = i; next } { print $c }' "$1"; }

for n in "$@"; do
  s="$work/s$n.npy"
  [ -f "$s" ] || "$B/gen-surface" --n "$n" --hurst 0.3 --qs 64 --rms-slope 0.031 --seed 1 -o "$s"
  for layout in $layouts; do
    run="$work/$solver-$layout-$n"
    rm -rf "$run" "$run.rss"
    if [ $layout = threads ]; then
      RAYON_NUM_THREADS=2 /usr/bin/time -a -o "$run.rss" -f "%M" \
        "$B/gfmd-relax" "$s" --pressure 0.002 --solver "$solver" --tol "$tol" -q -o "$run" --history "$run.csv"
      ranks=1 threads=2
    else
      RAYON_NUM_THREADS=1 mpirun --oversubscribe -np 2 -x RAYON_NUM_THREADS \
        /usr/bin/time -a -o "$run.rss" -f "%M" \
        "$B/gfmd-relax" "$s" --pressure 0.002 --solver "$solver" --tol "$tol" -q -o "$run" --history "$run.csv"
      ranks=2 threads=1
    fi
    secs=$(column "$run/summary.csv" seconds)
    apps=$(column "$run/summary.csv" operator_applications)
    exch=$(column "$run/summary.csv" exchange_seconds)
    share=$(awk -v e="${exch:-0}" -v s="$secs" 'BEGIN { printf "%.3f", (e == "" ? 0 : e) / s }')
    rss=$(sort -n "$run.rss" | tail -1 | awk '{ printf "%.0f", $1 / 1024 }')
    echo "$n,$solver,$tol,$layout,$ranks,$threads,$apps,$secs,$(per_application "$run.csv"),$share,$rss" >> "$out"
    tail -1 "$out"
  done
done
