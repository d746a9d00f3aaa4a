#!/usr/bin/env bash
# A directory of logs a user really has: a good one, a CSV cut mid-line, an HDF5 file cut
# mid-chunk, a zero-length file, and a good one whose name is not UTF-8. score is all-or-nothing
# by default (exit 2, one line naming the first bad file); with --keep-going it reports each bad
# one on stderr (one line each) and scores the others, and the JSON lists what it skipped.
# usage: keep_going.sh DTEACH SOURCE_DIR
set -uo pipefail
dteach=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
d=$work/logs
mkdir "$d"
cp "$src/datasets/demo/demo.csv" "$d/a-good.csv"
cp "$src/datasets/demo/demo.labels.csv" "$d/a-good.labels.csv"
# Cut in the middle of a data line, half-way through the file.
head -c 1300007 "$src/datasets/demo/demo.csv" >"$d/b-cut.csv"
"$dteach" convert "$src/datasets/demo/demo.csv" -o "$work/demo.h5" >/dev/null || fail "convert"
size=$(stat -c %s "$work/demo.h5")
head -c $((size / 2)) "$work/demo.h5" >"$d/c-cut.h5"
: >"$d/d-empty.csv"
odd=$(printf 'e-\xff\xfename')
cp "$src/datasets/demo/demo.csv" "$d/$odd.csv"
cp "$src/datasets/demo/demo.labels.csv" "$d/$odd.labels.csv"

err=$("$dteach" score "$d" 2>&1 >/dev/null); rc=$?
[ "$rc" -eq 2 ] || fail "without --keep-going: exit $rc, expected 2"
[ "$(printf '%s\n' "$err" | grep -c .)" -eq 1 ] || fail "without --keep-going: not one line: $err"
printf '%s' "$err" | grep -Eq "b-cut.csv|c-cut.h5|d-empty.csv" || fail "without --keep-going: no bad file is named: $err"

out=$("$dteach" score "$d" --keep-going --json "$work/s.json" 2>"$work/err"); rc=$?
[ "$rc" -eq 0 ] || fail "--keep-going: exit $rc: $(cat "$work/err")"
skipped=$(grep -c '^dteach: skipped: ' "$work/err")
[ "$skipped" -eq 3 ] || fail "--keep-going: $skipped 'skipped' lines, expected 3: $(cat "$work/err")"
[ "$(grep -vc '^dteach: skipped: ' "$work/err")" -eq 0 ] || fail "--keep-going: stray stderr: $(cat "$work/err")"
for f in b-cut.csv c-cut.h5 d-empty.csv; do
  grep -q "$f" "$work/err" || fail "--keep-going: $f not reported"
done
grep -q "dteach score: 2 logs" <<<"$out" || fail "--keep-going: expected 2 logs scored: $out"
grep -q "skipped (unreadable, --keep-going): 3" <<<"$out" || fail "--keep-going: report lacks the skipped count"
n=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(len(d['skipped']), len(d['logs']))" "$work/s.json") \
  || fail "JSON unreadable"
[ "$n" = "3 2" ] || fail "JSON: skipped/logs = $n, expected 3 2"
# The two good logs are the same data: their totals are twice one log's.
one=$("$dteach" score "$d/a-good.csv" --json - 2>/dev/null | python3 -c "import json,sys; print(json.load(sys.stdin)['total']['tp'])")
two=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['total']['tp'])" "$work/s.json")
[ "$two" -eq $((2 * one)) ] || fail "TP of the kept logs $two, expected 2 x $one"
echo "ok: all-or-nothing by default, 3 of 5 files skipped with --keep-going, 2 scored"
