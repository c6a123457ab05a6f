#!/bin/sh
# paper-check.sh SLOPE N QS "FIG2_RUNS" "FIG7B_RUNS" "FIG6_RUNS": the paper's headline numbers
# beside ours, from the cached runs.
set -eu
slope=$1; n=$2; qs=$3; fig2=$4; fig7b=$5; fig6=$6
col() { awk -F, -v col="$2" 'NR==1{for(i=1;i<=NF;i++) if($i==col) c=i} NR>1{v=$c} END{print v}' "$1"; }
echo "quantity,paper,ours,where"
for r in $fig2; do
  p=${r##*/p}
  af=$(col "$r/summary.csv" area_fraction)
  kappa=$(awk -v a="$af" -v p="$p" -v g="$slope" 'BEGIN{printf "%.3f", a*(8/3)*g/p}')
  echo "kappa (Eq. 3) at p=$p,no value given,$kappa,A/A0=$af"
  echo "c (Eq. 4) at p=$p,~2,$(col "$r/hertz.csv" c),qs/ql=$qs"
  echo "small-cluster exponent at p=$p,1.5,$(col "$r/hertz.csv" small_exponent),"
  echo "large-cluster exponent at p=$p,1,$(col "$r/hertz.csv" large_exponent),"
done
for r in $fig7b; do
  q=$(echo "$r" | sed 's/.*-qs\([0-9]*\)-.*/\1/')
  echo "A_Hertz/A_real at qa/qs=$((n / q)),~10% at 64; ~30% at 2,$(col "$r/hertz.csv" hertz_fraction),qs/ql=$q"
done
for r in $fig6; do
  echo "P(h) Gaussian width,decreases with qs/ql,$(col "$r/height-dist.csv" gauss_sd),$(echo "$r" | sed 's|build/run/||; s|/p.*||')"
done
