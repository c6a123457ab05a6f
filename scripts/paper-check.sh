#!/bin/sh
# paper-check.sh SLOPE N QS CROSSOVER2 CROSSOVER3 GFMD08 MODELS WIDTHS LOAD=ESTIMATORS...: the
# paper's headline numbers beside ours. Ours are means over the seeds with their 95 % interval
# (Student t on the standard error over seeds, from ensemble-mean's tables):
#   CROSSOVER2  hertz.csv fits over seeds against the load (Fig. 2's runs), one row per estimator
#   CROSSOVER3  the same against q_s/q_l (Fig. 3's runs)
#   GFMD08      Fig. 8's GFMD table of H = 0.3 (A/A0 and kappa per load)
#   MODELS      asperity-model's table of the H = 0.3 surface (Nayak's summit radius)
#   WIDTHS      the Gaussian width of P(h) per H and q_s/q_l (Fig. 6's runs)
#   ESTIMATORS  the Fig. 7 q_s/q_l series, every estimator, at one load
# $ESTIMATOR (default cluster) is the estimator quoted first; the others follow it. The eq4
# estimator takes A* from the paper's Eq. 4, A_c*/A_real (q_s/q_l)² ∼ c with c ≈ 2, so its c is
# 2 by construction and is not compared; its Hertzian share is, at every load of Fig. 2 and at
# the load whose contact is nearest the paper's Fig. 3 (A_real/A0 = 0.145).
set -eu
slope=$1; n=$2; qs=$3; cross2=$4; cross3=$5; gfmd=$6; models=$7; widths=$8; shift 8
est=${ESTIMATOR:-cluster}
others=$(for e in cluster binned split eq4; do [ "$e" = "$est" ] || printf '%s ' "$e"; done)
# The estimators whose c is a measurement (eq4's is the c it was given).
fit_est=$est; [ "$est" = eq4 ] && fit_est=cluster
fit_others=$(for e in cluster binned split; do [ "$e" = "$fit_est" ] || printf '%s ' "$e"; done)
# The paper's share at the discretisation of Fig. 2's runs, where it gives one (Sec. III D).
ratio=$((n / qs))
paper_share=""; [ "$ratio" = 64 ] && paper_share="≈10% at qa/qs = 64 (Sec. III D; no load given)"
eq4_note="eq4: A* = 2 A_real (q_l/q_s)^2 of Eq. 4"
# value FILE COLUMN [KEY=VALUE ...]: "mean [low; high] (n seeds)" of COLUMN in the first row
# whose KEY columns hold VALUE ("mean (1 seed)" without an interval).
value() {
  file=$1; column=$2; shift 2
  awk -F, -v col="$column" -v conds="$*" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; k = split(conds, cs, " "); next }
    {
      for (j = 1; j <= k; j++) { split(cs[j], kv, "="); if ($(c[kv[1]]) != kv[2]) next }
      m = $(c[col]); s = $(c["seeds"])
      lo = ((col "_ci_low") in c) ? $(c[col "_ci_low"]) : ""; hi = ((col "_ci_high") in c) ? $(c[col "_ci_high"]) : ""
      if (m == "") print "no value"
      else if (col == "resolved") printf "%d of %d seeds\n", m * s + 0.5, s
      else if (lo == "") printf "%.3g (%d seed)\n", m, s
      else printf "%.3g [%.3g; %.3g] (%d seeds)\n", m, lo, hi, s
      exit
    }' "$file"
}
# Nayak's mean summit radius (the gw rows of the models table).
radius=$(awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="summit_radius") c=i} NR>1 && $1=="gw" {v=$c} END{print v}' "$models")
echo "quantity,paper,ours,where"
# Which estimator leads, and the measured reason to prefer one: the mean width of the 95 %
# interval over seeds of the Hertzian share, relative to the share, over the Fig. 7 rows.
widths_by_estimator=$(for pair in "$@"; do cat "${pair#*=}"; done | awk -F, '
  $1 == "qa_over_qs" { for (i = 1; i <= NF; i++) c[$i] = i; next }
  { m = $(c["hertz_fraction"]); lo = $(c["hertz_fraction_ci_low"]); hi = $(c["hertz_fraction_ci_high"]); e = $(c["estimator"])
    if (m > 0 && lo != "") { w[e] += (hi - lo) / m; k[e]++ } }
  END { for (e in w) printf "%s %.2f; ", e, w[e] / k[e] }')
echo "estimator of A* and the Hertzian share,,$est (alternatives beside it in every row),mean relative width of the 95% interval over seeds of the share: $widths_by_estimator"
for p in $(awk -F, 'NR>1 && !seen[$1]++ {print $1}' "$cross2"); do
  echo "A/A0 at p=$p,,$(value "$gfmd" area_fraction load=$p),Fig. 2 runs H=0.3 qs/ql=$qs"
  echo "kappa (Eq. 3) at p=$p,no value given,$(value "$gfmd" kappa load=$p),kappa = (A/A0) E' g / p"
  echo "c (Eq. 4) at p=$p ($fit_est estimator),c ≈ 2,$(value "$cross2" c load=$p estimator=$fit_est),$(for e in $fit_others; do printf '%s %s; ' "$e" "$(value "$cross2" c load=$p estimator=$e)"; done)"
  # A Hertzian asperity of Nayak's radius R at the mean contact pressure p/(A/A0) = E'g/kappa:
  # a = 3 pi R g / (4 kappa), A* = pi a^2 (README, "A* against theory").
  kappa=$(awk -F, -v p="$p" 'NR==1{for(i=1;i<=NF;i++) c[$i]=i; next} $(c["load"])==p {print $(c["kappa"]); exit}' "$gfmd")
  predicted=$(awk -v r="$radius" -v g="$slope" -v k="$kappa" -v n="$n" -v q="$qs" 'BEGIN{pi=atan2(0,-1); if (k == "") exit; a=3*pi*r*g/(4*k); l=n/q; printf "%.3g (R = %.1f a and the mean kappa)", pi*a*a/(l*l), r}')
  echo "A*/lambda_s^2 at p=$p ($est estimator),no value given,$(value "$cross2" a_star_over_lambda_s2 load=$p estimator=$est),predicted $predicted"
  echo "small-cluster exponent at p=$p ($est estimator),3/2 (L_c ~ A_c^{3/2}),$(value "$cross2" small_exponent load=$p estimator=$est),"
  echo "large-cluster exponent at p=$p ($est estimator),1 (L_c ~ A_c),$(value "$cross2" large_exponent load=$p estimator=$est),"
  echo "share of seeds whose small branch is resolved at p=$p,,$(value "$cross2" resolved load=$p estimator=$est),a decade and exponent within 1.5 ± 0.15"
  for e in $est $others; do
    echo "A_Hertz/A_real at p=$p qa/qs=$ratio ($e estimator),$paper_share,$(value "$cross2" hertz_fraction load=$p estimator=$e),Fig. 2 runs H=0.3 qs/ql=$qs$([ "$e" = eq4 ] && echo "; $eq4_note")"
  done
done
# The load of Fig. 2's runs whose mean A/A0 is nearest the paper's Fig. 3 (A_real/A0 = 0.145):
# the runs as they are, not interpolated between loads.
fig3_load=$(for p in $(awk -F, 'NR>1 && !seen[$1]++ {print $1}' "$cross2"); do
  awk -F, -v p="$p" 'NR==1{for(i=1;i<=NF;i++) c[$i]=i; next} $(c["load"])==p {d=$(c["area_fraction"])-0.145; print (d<0?-d:d), p; exit}' "$gfmd"
done | sort -g | awk 'NR==1{print $2}')
if [ -n "$fig3_load" ]; then
  loads=$(awk -F, 'NR>1 && !seen[$1]++ {printf "%s ", $1}' "$cross2")
  fig7_at=$(for pair in "$@"; do if [ "${pair%%=*}" = "$fig3_load" ]; then echo "; the Fig. 7 rows at p=$fig3_load give it against qa/qs"; fi; done)
  echo "load whose contact is nearest the paper's Fig. 3,A_real/A0 = 0.145 (Fig. 3 caption),p=$fig3_load: A/A0 = $(value "$gfmd" area_fraction load=$fig3_load),the nearest by mean A/A0 of the Fig. 2 loads ${loads% } (picked and not interpolated)"
  for e in $est $others; do
    echo "A_Hertz/A_real at the Fig. 3 contact (p=$fig3_load) qa/qs=$ratio ($e estimator),$paper_share,$(value "$cross2" hertz_fraction load=$fig3_load estimator=$e),Fig. 2 runs H=0.3 qs/ql=$qs$([ "$e" = eq4 ] && echo "; $eq4_note")$fig7_at"
  done
fi
for q in $(awk -F, 'NR>1 && !seen[$1]++ {print $1}' "$cross3"); do
  echo "c (Eq. 4) at qs/ql=$q ($fit_est estimator),c ≈ 2,$(value "$cross3" c qs_over_ql=$q estimator=$fit_est),Fig. 3 runs"
done
for pair in "$@"; do
  pl=${pair%%=*}; file=${pair#*=}
  for qa in $(awk -F, 'NR>1 && !seen[$1]++ {print $1}' "$file"); do
    case $qa in 64) paper="≈10% at qa/qs = 64";; 2) paper="≈30% at qa/qs = 2 (expected to decrease with resolution)";; *) paper="";; esac
    echo "A_Hertz/A_real at qa/qs=$qa p=$pl ($est estimator),$paper,$(value "$file" hertz_fraction qa_over_qs=$qa estimator=$est),$(for e in $others; do printf '%s %s; ' "$e" "$(value "$file" hertz_fraction qa_over_qs=$qa estimator=$e)"; done)Fig. 7 q_s/q_l series"
  done
done
awk -F, 'NR==1{for(i=1;i<=NF;i++) c[$i]=i; next} {print $(c["H"]) "," $(c["qs_over_ql"])}' "$widths" | while IFS=, read -r h q; do
  echo "P(h) Gaussian width at H=$h qs/ql=$q,the width of the distribution shows inverse proportionality with q_s/q_l,$(value "$widths" gauss_sd H=$h qs_over_ql=$q),"
done
