#!/usr/bin/env bash
# The table `make measured` prints: contact area, clusters, the Hertzian share with its 95 %
# interval, and the band of length scales the results rest on (from the map's pixel, or the
# filter's wavelength, up to the map's size), beside the CSVs it names. A scanning-probe map
# imported without a tip radius gets a one-line warning.
#
#   scripts/measured-summary.sh IMPORT_DIR RUN_DIR FIGURE
#
# The user's values come from the environment make exports (MEASURED_FILE, MEASURED_PRESSURE,
# MEASURED_MODULUS, MEASURED_TIP_RADIUS, MEASURED_AFM_FORMATS) and are only ever printed.
set -euo pipefail
mdir=$1 run=$2 fig=$3
side=$mdir/surf.json

# The first value of a JSON key in a file of the sidecar's layout (one key a line).
json() { sed -n "s/^ *\"$2\": *\"\{0,1\}\([^\",]*\)\"\{0,1\},\{0,1\}$/\1/p" "$1" | head -n 1; }
# The column NAME of a CSV's first data row (or of the row whose first column is ROW).
col() {
  awk -F, -v name="$2" -v row="${3:-}" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; next }
    c && (row == "" || $1 == row) { print $c; exit }' "$1"
}
# A length in metres with the SI prefix that puts it between 1 and 1000.
length() {
  awk -v v="$1" -v u="$2" 'BEGIN {
    if (u != "m") { printf "%.4g %s", v, u; exit }
    split("1e-12 pm 1e-9 nm 1e-6 µm 1e-3 mm 1 m", p, " ")
    s = 1; n = "m"
    for (i = 1; i < 10; i += 2) if (v >= p[i] * 0.9999) { s = p[i]; n = p[i + 1] }
    printf "%.4g %s", v / s, n }'
}

unit=$(json "$side" unit)
dx=$(json "$side" dx) dy=$(json "$side" dy) nx=$(json "$side" nx) ny=$(json "$side" ny)
format=$(json "$side" format)
filter=$(sed -n '/^      "filter": {/,/^      }/p' "$side")
wavelength=$(printf '%s\n' "$filter" | sed -n 's/^ *"wavelength": *\([^,]*\),\{0,1\}$/\1/p')
size=$(awk -v a="$nx" -v b="$dx" -v c="$ny" -v d="$dy" 'BEGIN { x = a * b; y = c * d; print (x > y ? x : y) }')
if [ -n "$wavelength" ]; then
  if [ -n "${MEASURED_TIP_RADIUS:-}" ]; then
    from="$(length "$wavelength" "$unit") (the reliability cutoff of a tip of radius $MEASURED_TIP_RADIUS $unit)"
  else
    from="$(length "$wavelength" "$unit") (the low-pass wavelength)"
  fi
elif [ -n "${MEASURED_TIP_RADIUS:-}" ]; then
  from="$(length "$dx" "$unit") (the map's pixel: the tip resolves every scale)"
else
  from="$(length "$dx" "$unit") (the map's pixel)"
fi

area=$(col "$run/summary.csv" area_fraction)
nodes=$(col "$run/summary.csv" contact_nodes)
clusters=$(awk -F, 'NR > 1 { n++ } END { print n + 0 }' "$run/clusters.csv")
large=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "nodes") c = i; next } $c >= 4 { n++ } END { print n + 0 }' "$run/clusters.csv")
if [ -s "$run/hertz.csv" ]; then
  hertz=$(awk -v f="$(col "$run/hertz.csv" hertz_fraction cluster)" -v lo="$(col "$run/hertz.csv" ci_low cluster)" \
    -v hi="$(col "$run/hertz.csv" ci_high cluster)" 'BEGIN { printf "%.1f %% (95 %% interval %.1f – %.1f %%)", 100 * f, 100 * lo, 100 * hi }')
else
  hertz="not fitted: $(sed 's/^hertz-fraction: error: //' "$run/hertz.log" 2>/dev/null | head -n 1)"
fi

printf 'make measured: %s (%s) at %s Pa, E'"'"' = %s Pa\n' "$(basename -- "$MEASURED_FILE")" "$format" \
  "$MEASURED_PRESSURE" "$MEASURED_MODULUS"
awk -v a="$area" -v n="$nodes" 'BEGIN { printf "  %-16s %.4g %% of the map (%d nodes)\n", "contact area", 100 * a, n }'
printf '  %-16s %s (%s of 4 nodes or more)\n' clusters "$clusters" "$large"
printf '  %-16s %s\n' "Hertzian share" "$hertz"
printf '  %-16s %s to %s (the map'"'"'s size)\n' band "$from" "$(length "$size" "$unit")"
printf '  %-16s %s\n' tables "$run/: summary.csv, clusters.csv, hertz.csv"
printf '  %-16s %s\n' map "$fig"
case " ${MEASURED_AFM_FORMATS:-} " in
  *" $format "*)
    if [ -z "${MEASURED_TIP_RADIUS:-}" ]; then
      echo "make measured: warning: a scanning-probe map ($format) without a tip radius: the results include scales the tip cannot resolve; TIP_RADIUS=R (in $unit) filters at the reliability cutoff" >&2
    fi ;;
esac
