#!/bin/sh
# runs-table.sh BUILD: one row per relaxation under BUILD/run (every RUN/p<load>/summary.csv),
# as data/paper-scale/runs.csv lists them: run, seed, area fraction, iterations, operator
# applications on the run's grid, point updates, applications on the coarser grids of the
# multi-resolution start, seconds and the residual reached.
set -eu
build=$1
echo "run,seed,area_fraction,iterations,operator_applications,point_updates,coarse_applications,seconds,residual"
for f in "$build"/run/*/p*/summary.csv; do
  run=${f#"$build"/run/}; run=${run%/summary.csv}
  seed=${run%%/*}; seed=${seed##*-s}
  awk -F, -v run="$run" -v seed="$seed" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { printf "%s,%s,%.4g,%d,%.3f,%d,%.3f,%.1f,%.2e\n", run, seed, $c["area_fraction"], $c["iterations"],
        $c["operator_applications"], $c["point_updates"], $c["coarse_applications"], $c["seconds"], $c["residual"] }' "$f"
done | sort -t, -k2,2n -k1,1
