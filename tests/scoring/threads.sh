#!/usr/bin/env bash
# score --threads: the JSON, the report and stderr are byte-identical for 1 and 2 threads, also
# when logs fail: all-or-nothing reports the first bad log in log order (not the first to fail on
# some thread), --keep-going lists the skipped ones in log order.
# usage: threads.sh DTEACH SOURCE_DIR
set -uo pipefail
dteach=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
for n in 1 2; do
  "$dteach" score "$src/datasets/ci" --json - --threads "$n" >"$work/ci$n.json" 2>"$work/ci$n.txt" ||
    fail "score datasets/ci --threads $n: exit $?"
done
cmp "$work/ci1.json" "$work/ci2.json" || fail "datasets/ci JSON differs between 1 and 2 threads"
cmp "$work/ci1.txt" "$work/ci2.txt" || fail "datasets/ci report differs between 1 and 2 threads"
grep -q '"logs"' "$work/ci1.json" || fail "no logs in the JSON"

d=$work/logs
mkdir "$d"
"$dteach" synth signals --seed 3 --logs 3 --duration 60 -o "$d/a.h5" >/dev/null || fail "synth"
# No tau_ext: listed fine, refused when scored.
"$dteach" synth excitation --seed 1 --duration 5 --taps 0 -o "$d/b.h5" >/dev/null || fail "synth"
cp "$d/a.h5" "$d/c.h5"
"$dteach" synth excitation --seed 2 --duration 5 --taps 0 -o "$d/d.h5" >/dev/null || fail "synth"
for n in 1 2; do
  "$dteach" score "$d" --no-sanity --threads "$n" >"$work/bad$n.out" 2>"$work/bad$n.err"
  rc=$?
  [ "$rc" -eq 2 ] || fail "bad logs, --threads $n: exit $rc, expected 2"
  "$dteach" score "$d" --keep-going --json - --threads "$n" >"$work/kg$n.json" 2>"$work/kg$n.err" ||
    fail "--keep-going --threads $n: exit $?"
done
[ "$(grep -c . "$work/bad2.err")" -eq 1 ] || fail "not one error line: $(cat "$work/bad2.err")"
grep -q "b.h5" "$work/bad2.err" || fail "the first bad log (b.h5) is not the one named: $(cat "$work/bad2.err")"
cmp "$work/bad1.err" "$work/bad2.err" || fail "error differs between 1 and 2 threads"
cmp "$work/kg1.json" "$work/kg2.json" || fail "--keep-going JSON differs between 1 and 2 threads"
cmp "$work/kg1.err" "$work/kg2.err" || fail "--keep-going stderr differs between 1 and 2 threads"
[ "$(grep -c '^dteach: skipped: ' "$work/kg2.err")" -eq 2 ] || fail "expected 2 skipped: $(cat "$work/kg2.err")"
echo "ok"
