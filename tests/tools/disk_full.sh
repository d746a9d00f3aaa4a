#!/usr/bin/env bash
# Every command that writes HDF5 (convert, the four synth commands, teach) on a full disk: exit 2
# with one 'No space left on device' line, no crash (the HDF5 library used to segfault at exit
# after a failed close), and nothing left behind (no partial output, no temporary file).
# Needs to mount a small tmpfs (root, or a user namespace); exits 77 (skipped) where it cannot.
# usage: disk_full.sh DTEACH SOURCE_DIR
set -uo pipefail
dteach=$1
src=$2
mnt=$(mktemp -d)
cleanup() { umount "$mnt" 2>/dev/null; rmdir "$mnt" 2>/dev/null; }
trap cleanup EXIT
if ! mount -t tmpfs -o size=24m tmpfs "$mnt" 2>/dev/null; then
  echo "disk_full: cannot mount a tmpfs here (needs root); skipped"
  exit 77
fi
fail=0
# fill FREE_KB: leaves about that much free space on the tmpfs.
fill() {
  rm -f "$mnt/filler"
  local avail
  avail=$(df -k --output=avail "$mnt" | tail -1)
  head -c $(((avail - $1) * 1024)) /dev/zero >"$mnt/filler"
}
check() {
  local name=$1 out=$2
  shift 2
  local err rc lines bad=0
  err=$("$dteach" "$@" 2>&1 >/dev/null)
  rc=$?
  lines=$(printf '%s\n' "$err" | grep -c .)
  if [ "$rc" -ne 2 ] || [ "$lines" -ne 1 ] || ! grep -q "^dteach: error: .*No space left on device" <<<"$err"; then
    echo "FAIL $name: expected exit 2 and one 'No space left on device' line, got exit $rc: $err"
    bad=1
  fi
  local left
  left=$(cd "$mnt" && ls -A | grep -v '^filler$')
  if [ -n "$left" ]; then
    echo "FAIL $name: left behind in the full directory: $left"
    bad=1
    (cd "$mnt" && ls -A | grep -v '^filler$' | xargs -r rm -rf)
  fi
  if [ "$bad" -eq 0 ]; then echo "ok $name"; else fail=1; fi
}
# ~300 KB free: the writer's first reservation fails (no HDF5 write has happened yet).
fill 300
check convert "$mnt/demo.h5" convert "$src/datasets/demo/demo.csv" -o "$mnt/demo.h5"
check "synth signals" "$mnt/s.h5" synth signals --seed 1 -o "$mnt/s.h5"
check "synth scenario" "$mnt/sc.h5" synth scenario "$src/datasets/scenarios/paper-section3c.yaml" --seed 1 -o "$mnt/sc.h5"
check "synth dataset" "$mnt/ds.h5" synth dataset --count 2 --seed 1 --duration 10 -o "$mnt/ds.h5"
check "synth excitation" "$mnt/ex.h5" synth excitation --seed 1 --duration 10 -o "$mnt/ex.h5"
check teach "$mnt/teach" teach "$src/datasets/scenarios/teach-example.yaml" -o "$mnt/teach"
# ~9 MB free: the file is created and the first logs written; a later block's reservation fails.
fill 9000
check "synth dataset (mid-file)" "$mnt/ds.h5" synth dataset --count 12 --seed 1 --duration 20 -o "$mnt/ds.h5"
exit $fail
