#!/usr/bin/env bash
# Every kind of output under a file size limit (ulimit -f, SIGXFSZ as the shell leaves it: dteach
# ignores it so that the write fails with EFBIG; it ended the run, temporaries left): exit 2 with
# one line naming the output asked for (never a temporary's name) and why, no crash (HDF5 1.10
# crashed at exit after its write failed, as on a full disk: the writer's reservation compares
# the limit), nothing left behind. Runs anywhere: no mount, no privilege.
# usage: size_limit.sh DTEACH SOURCE_DIR
set -uo pipefail
dteach=$1
src=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir" || exit 1
fail=0
kib=20
check() {  # check NAME OUTPUT WHY -- COMMAND...
  local name=$1 out=$2 why=$3
  shift 4
  local err rc
  err=$(trap - XFSZ; ulimit -f "$kib"; "$dteach" "$@" 2>&1 >/dev/null)
  rc=$?
  local bad=0
  if [ "$rc" -ne 2 ] || [ "$(grep -c . <<<"$err")" -ne 1 ]; then
    echo "FAIL $name: expected exit 2 and one line, got exit $rc: $err"; bad=1
  fi
  if ! grep -qF -- "'$out'" <<<"$err" || ! grep -qF -- "$why" <<<"$err" || grep -q "tmp-" <<<"$err"; then
    echo "FAIL $name: expected '$out' and '$why', no temporary, in: $err"; bad=1
  fi
  local left
  left=$(ls -A | grep -v '^ok$')
  if [ -n "$left" ]; then
    echo "FAIL $name: left behind: $left"; bad=1
    ls -A | grep -v '^ok$' | xargs -r rm -rf
  fi
  if [ "$bad" -eq 0 ]; then echo "ok $name"; else fail=1; fi
}
limit="file size limit (ulimit -f) of 20 KiB"
check "synth signals" s.h5 "$limit" -- synth signals --seed 1 --duration 120 -o s.h5
check "synth dataset" ds.h5 "$limit" -- synth dataset --count 2 --seed 1 --duration 5 -o ds.h5
check "convert to HDF5" c.h5 "$limit" -- convert "$src/datasets/demo/demo.csv" -o c.h5
check teach t/log.h5 "$limit" -- teach "$src/datasets/scenarios/teach-example.yaml" -o t
check "synth signals to CSV" sd/signals_000.csv "File too large" -- synth signals --seed 1 --duration 120 -o sd/
check "recognize --json" r.json "File too large" -- recognize "$src/datasets/ci" --json r.json
# No room at all: HDF5's own create met the limit (two extra lines from the library).
kib=0
check "synth signals, limit 0" s.h5 "file size limit (ulimit -f) of 0 KiB" -- synth signals --seed 1 -o s.h5
check "convert to CSV, limit 0" d/sim_000000.csv "File too large" -- convert "$src/datasets/ci/sim.h5" -o d/
exit $fail
