#!/usr/bin/env bash
# Logs in the layouts people have (tests/log/foreign_logs.py writes them with Python's csv module
# from one simulated log): each is recognized with the same events as the native log with one
# option, scored with the same counts, converted with its mapping recorded, and each unit
# mistake is refused or warned with a message naming the cause.
#   foreign_cli.sh DTEACH SRC
set -euo pipefail
D=$1; SRC=$2
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
"$D" synth dataset --count 1 --seed 5 --duration 20 -o sim.h5 > /dev/null
"$D" convert sim.h5 -o native.csv
python3 "$SRC/tests/log/foreign_logs.py" native.csv out

events() {  # recognized events as "joint t_decided" lines, t shifted by $2
  python3 -c '
import json, sys
shift = float(sys.argv[1])
for l in json.load(sys.stdin)["logs"]:
    for e in l["events"]:
        if e["outcome"] == "recognized":
            print(e["joint"], "%.3f" % (e["t_decided"] - shift))' "$1"
}
"$D" recognize native.csv --json - | events 0 > native.events
[ -s native.events ] || fail "the native log has no recognized double tap to compare"
check_same() {  # name shift args...
  local name=$1 shift_s=$2; shift 2
  "$D" recognize "$@" --json - | events "$shift_s" > "$name.events" || fail "$name: recognize failed"
  diff native.events "$name.events" > /dev/null || fail "$name: events differ: $(paste -sd' ' "$name.events") vs $(paste -sd' ' native.events)"
}
check_same libfranka 3600 out/libfranka.csv --columns libfranka
check_same libfranka_old 3600 out/libfranka_old.csv --columns libfranka
check_same franka_ros 0 out/franka_ros.csv --columns franka_ros
check_same logger 0 out/logger.csv --columns out/logger_columns.yaml

# score: the same counts as the native log (labels moved with the times)
counts() { python3 -c 'import json,sys; t=json.load(sys.stdin)["total"]; print(t["tp"], t["fp"], t["fn"])'; }
"$D" score native.csv --json - 2>/dev/null | counts > native.counts
"$D" score out/libfranka.csv --columns libfranka --json - 2>/dev/null | counts > libfranka.counts
diff native.counts libfranka.counts > /dev/null || fail "score counts differ: $(cat libfranka.counts) vs $(cat native.counts)"

# the JointState export: readable with its preset, effort as tau_J
"$D" inspect out/joint_states.csv --columns joint_states > js.txt
grep -q "tau_J" js.txt || fail "joint_states: no tau_J in inspect"

# without a map: refused, naming the preset
set +e
msg=$("$D" recognize out/libfranka.csv 2>&1); rc=$?
set -e
[ $rc -eq 2 ] || fail "unmapped libfranka file: exit $rc"
grep -q "87 unknown columns 'time', 'success_rate'" <<<"$msg" || fail "unmapped: $msg"
grep -q "read it with --columns libfranka" <<<"$msg" || fail "unmapped: no preset named: $msg"

# unit mistakes
expect_error() {  # pattern command...
  local pattern=$1; shift
  set +e; msg=$("$@" 2>&1); rc=$?; set -e
  [ $rc -eq 2 ] || fail "$*: exit $rc, expected 2 ($msg)"
  grep -q -- "$pattern" <<<"$msg" || fail "$*: no '$pattern' in: $msg"
  # One line, as every error: the first finding, how many more, and where they are listed.
  [ "$(grep -c . <<<"$msg")" -eq 1 ] || fail "$*: not one line: $msg"
}
expect_error "the timestamps look like ms, not s" "$D" recognize out/ms_as_s.csv
expect_error "the angles look like degrees" "$D" score out/degrees.csv
expect_error "(and [0-9]* more findings; --no-sanity skips the checks)$" "$D" score out/degrees.csv
expect_error "the timestamps look like ms" "$D" convert out/ms_as_s.csv -o bad.h5
[ ! -e bad.h5 ] || fail "convert wrote an output despite the error"
# --no-sanity lets it through; inspect shows the finding and goes on
"$D" recognize out/ms_as_s.csv --no-sanity > /dev/null || fail "--no-sanity"
"$D" inspect out/ms_as_s.csv > insp.txt 2> insp.err || fail "inspect stopped on a sanity finding"
grep -q "dteach: error: .*look like ms" insp.err || fail "inspect: $(cat insp.err)"
# an all-zero tau_ext is a warning
python3 - native.csv zero.csv <<'PY'
import sys
out = open(sys.argv[2], "w")
cols = None
for line in open(sys.argv[1]):
    if line.startswith("#"):
        out.write(line); continue
    cells = line.rstrip("\n").split(",")
    if cols is None:
        cols = [i for i, c in enumerate(cells) if c.startswith("tau_ext") and not c.startswith("tau_ext_true")]
    else:
        for i in cols: cells[i] = "0"
    out.write(",".join(cells) + "\n")
PY
"$D" recognize zero.csv > /dev/null 2> zero.err || fail "zero tau_ext: refused"
grep -q "dteach: warning: .*tau_ext is exactly 0 on joints 1, 2, 3, 4, 5, 6, 7" zero.err || fail "zero: $(cat zero.err)"

# import keeps the mapping in the metadata; the native export reads back without a map
"$D" convert out/libfranka.csv --columns libfranka -o franka.h5
"$D" convert franka.h5 -o franka_native.csv
grep -q "^# dteach_columns: {time: {column: 'time', unit: ms, origin: keep}, angles: rad, robot: 'panda', q: {pattern: 'state.q\[{j}\]', first_index: 0, sign: 1}" franka_native.csv \
  || fail "convert: the mapping is not in the metadata: $(grep '^#' franka_native.csv)"
"$D" recognize franka_native.csv --json - | events 3600 > roundtrip.events
diff native.events roundtrip.events > /dev/null || fail "round trip: events differ"
# score warns when a log has no labels, naming the sidecar it looked for
"$D" score out/franka_ros.csv --columns franka_ros > /dev/null 2> nolabels.err || true
grep -q "dteach: warning: .*no labels (none in the file and no '.*franka_ros.labels.csv' beside it)" nolabels.err || fail "no-labels warning: $(cat nolabels.err)"
echo "foreign logs: ok"
