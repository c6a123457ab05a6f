#!/bin/sh
# model-check.sh FIG8_DIR FIG9_DIR MODELS_DIR TAG_0.3 TAG_0.8: GFMD (mean and 95 % interval over
# seeds, Student t) beside GW, BGT and Persson at each load of Fig. 8 and 9, as rows of the
# paper-check table: quantity,paper,ours,where.
set -eu
fig8=$1; fig9=$2; models=$3; tag3=$4; tag8=$5
for h in 0.3 0.8; do
  if [ "$h" = 0.3 ]; then tag=$tag3; else tag=$tag8; fi
  # Column values of a models table at one load, by model: "gw=..;bgt=..;persson=..".
  awk -F, -v h="$h" -v models="$models/H$tag.csv" '
    function t95(n) { split("12.706 4.303 3.182 2.776 2.571 2.447 2.365 2.306 2.262 2.228 2.201 2.179 2.160 2.145 2.131 2.120 2.110 2.101 2.093 2.086", t, " "); return (n - 1 >= 1 && n - 1 <= 20) ? t[n - 1] : 1.96 }
    function ci(m, se, n) { return (n > 1 && se != "") ? sprintf("%.3f [%.3f; %.3f] (%d seeds)", m, m - t95(n) * se, m + t95(n) * se, n) : sprintf("%.3f (1 seed)", m) }
    BEGIN {
      while ((getline line < models) > 0) {
        split(line, f, ",")
        if (f[1] == "model") { for (i = 1; i <= length(f); i++) col[f[i]] = i; continue }
        key = f[1] SUBSEP (f[col["mean_pressure"]] + 0)
        kappa[key] = f[col["kappa"]]; cpa[key] = f[col["contacts_per_area"]]
      }
    }
    FNR == 1 { for (i = 1; i <= NF; i++) c[FILENAME, $i] = i; next }
    FILENAME ~ /fig8/ {
      p = $(c[FILENAME, "load"]) + 0; n = $(c[FILENAME, "seeds"])
      k = ci($(c[FILENAME, "kappa"]), $(c[FILENAME, "kappa_se"]), n)
      printf "kappa at H=%s p=%s: GFMD against models,no value given,%s,", h, p, k
      m = sprintf("GW %.3f", kappa["gw" SUBSEP p])
      if (("bgt" SUBSEP p) in kappa) m = m sprintf("; BGT %.3f; Persson %.3f", kappa["bgt" SUBSEP p], kappa["persson" SUBSEP p])
      else m = m "; BGT and Persson as at H=0.3 (they depend on the rms slope only)"
      print m
    }
    FILENAME ~ /fig9/ {
      p = $(c[FILENAME, "load"]) + 0; n = $(c[FILENAME, "seeds"])
      printf "contacts per area at H=%s p=%s (1/a^2): GFMD against GW,no value given,%s,GW %s\n", h, p, \
        ci($(c[FILENAME, "contacts_per_area"]) * 1e6, $(c[FILENAME, "contacts_per_area_se"]) * 1e6, n) " x1e-6", sprintf("%.3f x1e-6", cpa["gw" SUBSEP p] * 1e6)
    }' "$fig8/gfmd-H$h.csv" "$fig9/gfmd-H$h.csv"
done
