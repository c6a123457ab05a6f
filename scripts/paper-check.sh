#!/bin/sh
# paper-check.sh SLOPE N QS "FIG2_RUNS" "FIG7B_RUNS" "FIG6_RUNS" MODELS: the paper's headline
# numbers beside ours, from the cached runs; MODELS is asperity-model's table of the H = 0.3 surface.
set -eu
slope=$1; n=$2; qs=$3; fig2=$4; fig7b=$5; fig6=$6; models=$7
# col FILE COLUMN [ESTIMATOR]: the column's value in the last row (of that estimator, default
# cluster, where the table has an estimator column).
col() { awk -F, -v col="$2" -v est="${3:-cluster}" 'NR==1{for(i=1;i<=NF;i++) {if($i==col) c=i; if($i=="estimator") e=i}} NR>1 && (!e || $e==est) {v=$c} END{print v}' "$1"; }
# share FILE: the Hertzian share by every estimator with its bootstrap interval.
share() {
  for e in cluster binned split; do
    printf '%s %s [%s; %s]%s' "$e" "$(col "$1" hertz_fraction $e | cut -c1-5)" "$(col "$1" ci_low $e | cut -c1-5)" "$(col "$1" ci_high $e | cut -c1-5)" "$([ $e = split ] || echo '; ')"
  done
}
# Nayak's mean summit radius (the gw rows of the models table, which have no estimator column).
radius=$(awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="summit_radius") c=i} NR>1 && $1=="gw" {v=$c} END{print v}' "$models")
echo "quantity,paper,ours,where"
for r in $fig2; do
  p=${r##*/p}
  af=$(col "$r/summary.csv" area_fraction)
  kappa=$(awk -v a="$af" -v p="$p" -v g="$slope" 'BEGIN{printf "%.3f", a*(8/3)*g/p}')
  echo "kappa (Eq. 3) at p=$p,no value given,$kappa,A/A0=$af"
  echo "c (Eq. 4) at p=$p,~2,$(col "$r/hertz.csv" c),qs/ql=$qs"
  kappa_run=$(col "$r/summary.csv" kappa)
  echo "A* at p=$p (nodes): measured against a Hertz asperity of Nayak's radius at the mean contact pressure,no value given,$(col "$r/hertz.csv" a_star | cut -c1-7),$(awk -v r="$radius" -v g="$slope" -v k="$kappa_run" 'BEGIN{pi=atan2(0,-1); a=3*pi*r*g/(4*k); printf "predicted %.0f with the measured kappa %.3f (R = %.1f)", pi*a*a, k, r}')"
  echo "small-cluster exponent at p=$p,1.5,$(col "$r/hertz.csv" small_exponent),"
  echo "large-cluster exponent at p=$p,1,$(col "$r/hertz.csv" large_exponent),"
done
for r in $fig7b; do
  q=$(echo "$r" | sed 's/.*-qs\([0-9]*\)-.*/\1/'); pl=${r##*/p}
  echo "A_Hertz/A_real at qa/qs=$((n / q)) p=$pl,~10% at 64; ~30% at 2,$(col "$r/hertz.csv" hertz_fraction),qs/ql=$q"
  echo "A_Hertz/A_real at qa/qs=$((n / q)) p=$pl by estimator [bootstrap 95%],~10% at 64; ~30% at 2,$(share "$r/hertz.csv"),A*/lambda_s^2 = $(col "$r/hertz.csv" a_star_over_lambda_s2 | cut -c1-5) (cluster); resolved $(col "$r/hertz.csv" resolved)"
done
for r in $fig6; do
  echo "P(h) Gaussian width,decreases with qs/ql,$(col "$r/height-dist.csv" gauss_sd),$(echo "$r" | sed 's|build/run/||; s|/p.*||')"
done
