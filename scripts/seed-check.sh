#!/bin/sh
# seed-check.sh LOAD=TABLE...: the Hertzian share of Fig. 7's q_s/q_l series as the mean and the
# 95 % interval over seeds (Student t on the standard error of ensemble-mean), as paper-check rows.
set -eu
est=${ESTIMATOR:-cluster}
for pair in "$@"; do
  p=${pair%%=*}; file=${pair#*=}
  awk -F, -v p="$p" -v est="$est" '
    function t95(n) { split("12.706 4.303 3.182 2.776 2.571 2.447 2.365 2.306 2.262 2.228 2.201 2.179 2.160 2.145 2.131 2.120 2.110 2.101 2.093 2.086", t, " "); return (n - 1 >= 1 && n - 1 <= 20) ? t[n - 1] : 1.96 }
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    {
      q = $(c["qa_over_qs"]); n = $(c["seeds"]); m = $(c["hertz_fraction"]); se = $(c["hertz_fraction_se"])
      ours = (n > 1 && se != "") ? sprintf("%.3f [%.3f; %.3f] (%d seeds)", m, m - t95(n) * se, m + t95(n) * se, n) : sprintf("%.3f (1 seed)", m)
      printf "A_Hertz/A_real at qa/qs=%s p=%s over seeds (%s estimator; the mean and 95%% interval),~10%% at 64; ~30%% at 2,%s,Fig. 7 q_s/q_l series\n", q, p, est, ours
    }' "$file"
done
