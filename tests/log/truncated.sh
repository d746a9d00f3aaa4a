#!/usr/bin/env bash
# A log cut at any byte (a copy interrupted, a power loss): inspect and recognize answer with
# exit 0 (a CSV cut exactly after a row is a shorter log) or the one-line error with exit 2,
# never a crash or an internal error. 64 cut points through an HDF5 log and a CSV log.
# usage: truncated.sh DTEACH SOURCE_DIR
set -uo pipefail
dteach=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bad=0
head -n 400 "$src/datasets/demo/demo.csv" >"$work/full.csv"
"$dteach" convert "$work/full.csv" -o "$work/full.h5" >/dev/null || { echo "FAIL: convert"; exit 1; }
for ext in h5 csv; do
  size=$(stat -c %s "$work/full.$ext")
  for k in $(seq 0 63); do
    cut=$((size * k / 64 + k))
    [ "$cut" -ge "$size" ] && cut=$((size - 1))
    head -c "$cut" "$work/full.$ext" >"$work/cut.$ext"
    for cmd in inspect recognize; do
      "$dteach" "$cmd" "$work/cut.$ext" >/dev/null 2>"$work/err"
      rc=$?
      lines=$(grep -c . "$work/err")
      if [ "$rc" -eq 2 ] && [ "$lines" -eq 1 ] && grep -q '^dteach: error: ' "$work/err"; then continue; fi
      if [ "$rc" -eq 0 ] && [ "$ext" = csv ]; then continue; fi
      echo "FAIL $cmd $ext cut at $cut of $size bytes: exit $rc: $(head -c 300 "$work/err")"
      bad=1
    done
  done
done
[ "$bad" -eq 0 ] && echo "ok: 64 cuts of an HDF5 and a CSV log, inspect and recognize"
exit $bad
