#!/usr/bin/env bash
# A log cut at any byte (a copy interrupted, a power loss): inspect and recognize answer with
# exit 0 (a CSV cut exactly after a row is a shorter log) or the one-line error with exit 2,
# never a crash or an internal error. 64 cut points through an HDF5 log and a CSV log.
# The time is process starts, not reading: a dteach start costs ~50 ms of CPU (the dynamic loader
# and page faults of the ~70 shared libraries HDF5 and Ceres bring), about what inspecting the
# whole 400-row log costs. So each case starts dteach and nothing else (bash builtins check the
# answer), and the cases are dealt to one shard per CPU.
# usage: truncated.sh DTEACH SOURCE_DIR
set -uo pipefail
dteach=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
head -n 400 "$src/datasets/demo/demo.csv" >"$work/full.csv"
"$dteach" convert "$work/full.csv" -o "$work/full.h5" >/dev/null || { echo "FAIL: convert"; exit 1; }
cases=()
for ext in h5 csv; do
  size=$(stat -c %s "$work/full.$ext")
  for k in $(seq 0 63); do
    cut=$((size * k / 64 + k))
    [ "$cut" -ge "$size" ] && cut=$((size - 1))
    head -c "$cut" "$work/full.$ext" >"$work/cut$k.$ext"
    for cmd in inspect recognize; do cases+=("$cmd $k $ext $cut $size"); done
  done
done
# Case i of every shard-th: a FAIL line unless the answer is one of the two allowed.
run_shard() {
  local shard=$1 shards=$2 i cmd k ext cut size rc err
  for ((i = shard; i < ${#cases[@]}; i += shards)); do
    read -r cmd k ext cut size <<<"${cases[i]}"
    "$dteach" "$cmd" "$work/cut$k.$ext" >/dev/null 2>"$work/err$shard"
    rc=$?
    err=
    IFS= read -r -d '' err <"$work/err$shard"
    # One line: "dteach: error: ..." and its newline, nothing after it.
    if [ "$rc" -eq 2 ] && [[ $err == "dteach: error: "* && $err != *$'\n'?* ]]; then continue; fi
    if [ "$rc" -eq 0 ] && [ "$ext" = csv ]; then continue; fi
    echo "FAIL $cmd $ext cut at $cut of $size bytes: exit $rc: ${err:0:300}"
  done
}
shards=$(nproc)
for ((s = 0; s < shards; ++s)); do run_shard "$s" "$shards" >"$work/fails$s" & done
wait
if [ "${#cases[@]}" -ne 256 ]; then echo "FAIL: ${#cases[@]} cases, expected 256"; exit 1; fi
if cat "$work"/fails* | grep .; then exit 1; fi
echo "ok: 64 cuts of an HDF5 and a CSV log, inspect and recognize"
