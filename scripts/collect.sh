#!/bin/sh
# collect.sh OUT HEADER COLUMN KEY=FILE...: one row "KEY,<value of COLUMN in the last row of FILE>"
# per argument, under HEADER. Used to gather one number per run into a figure's table. In a table
# with an `estimator` column (hertz.csv) only the rows of $ESTIMATOR (default cluster) count.
set -eu
out=$1; header=$2; column=$3; shift 3
tmp="$out.tmp$$"
echo "$header" > "$tmp"
for pair in "$@"; do
  key=${pair%%=*}; file=${pair#*=}
  value=$(awk -F, -v col="$column" -v est="${ESTIMATOR:-cluster}" 'NR==1{for(i=1;i<=NF;i++) {if($i==col) c=i; if($i=="estimator") e=i}} NR>1 && c && (!e || $e==est) {v=$c} END{if(!c) exit 1; print v}' "$file") \
    || { echo "collect.sh: error: no column $column in $file" >&2; rm -f "$tmp"; exit 2; }
  echo "$key,$value" >> "$tmp"
done
mv "$tmp" "$out"
