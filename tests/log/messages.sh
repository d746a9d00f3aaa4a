#!/usr/bin/env bash
# Messages stay one readable line whatever the file holds: a 10 MB header cell is shortened, and
# control bytes (ESC, CR, NUL) from the file are escaped, not copied (a NUL used to cut the
# message, a CR to overwrite it on a terminal).
# usage: messages.sh DTEACH
set -uo pipefail
dteach=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
python3 - "$work" <<'PY'
import sys
w = sys.argv[1]
rows = "0,0,0,0\n0.01,0,0,0\n"
open(f"{w}/huge.csv", "w").write("t,q1,dq1," + "x" * 10_000_000 + "\n" + rows)
open(f"{w}/big.csv", "w").write("t,q1,dq1," + "x" * 500_000 + "\n" + rows)  # under the line limit
open(f"{w}/ctrl.csv", "wb").write(b"t,q1,dq1,tau\x1b[31m\r\x00ext1\n" + rows.encode())
open(f"{w}/cell.csv", "wb").write(b"t,q1,dq1,tau_ext1\n0,0,0,0\n0.01,0,\x1b\x00" + b"9" * 5000 + b",0\n")
PY
for f in huge big ctrl cell; do
  "$dteach" inspect "$work/$f.csv" 2>"$work/err" >/dev/null
  rc=$?
  raw=$(cat "$work/err")
  [ "$rc" -eq 2 ] || fail "$f: exit $rc, expected 2"
  len=${#raw}
  [ "$len" -lt 600 ] || fail "$f: message of $len characters"
  [ "$(printf '%s\n' "$raw" | wc -l)" -eq 1 ] || fail "$f: not one line: $raw"
  # No control byte other than the final newline survives.
  all=$(wc -c <"$work/err")
  clean=$(LC_ALL=C tr -d '\000-\011\013-\037\177' <"$work/err" | wc -c)
  [ "$all" -eq "$clean" ] || fail "$f: $((all - clean)) control bytes in the message: $raw"
  grep -q "$f.csv" <<<"$raw" || fail "$f: the file is not named: $raw"
  echo "ok $f: $raw"
done
