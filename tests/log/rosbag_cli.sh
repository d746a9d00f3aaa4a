#!/usr/bin/env bash
# ROS 2 bags end to end (docs/formats.md "ROS 2 bags"): the session make_bags.mjs / make_db3.py
# wrote as CSV (the reference), HDF5 (converted from it), MCAP bags (none / lz4 / zstd chunks,
# indexed or streamed, big-endian CDR) and a sqlite3 bag gives the same events from
# `dteach recognize --json` and the same scores from `dteach score --json` with the labels
# sidecar beside each bag; the README example; each malformed bag refused on one line.
#   rosbag_cli.sh DTEACH FIXTURES
set -euo pipefail
dteach=$1 fx=$2
s=$fx/session b=$fx/bad
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
py=/usr/bin/python3

events() {  # the events of every log, without file names
  "$dteach" recognize "$1" --json - 2> "$tmp/err" |
    $py -c 'import json,sys; print(json.dumps([l["events"] for l in json.load(sys.stdin)["logs"]], sort_keys=True))'
}
scores() {  # the score totals, without file names
  "$dteach" score "$1" --json - 2> "$tmp/err" |
    $py -c '
import json, sys
d = json.load(sys.stdin)
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in ("file", "log", "path", "files")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
print(json.dumps(strip(d), sort_keys=True))'
}

# The README example: a bag directory to HDF5, labels from the sidecar beside the bag.
"$dteach" convert "$s/bag_zstd/" -o "$tmp/session.h5"
"$dteach" convert "$s/session.csv" -o "$tmp/reference.h5"

want_events=$(events "$s/session.csv")
want_scores=$(scores "$s/session.csv")
[[ "$want_events" == *'"outcome": "recognized"'* ]] || fail "the reference session has no recognised double tap"
[[ "$want_scores" == *'"tp": '* || "$want_scores" == *'"TP"'* || -n "$want_scores" ]] || fail "no scores"
n=0
for input in "$tmp/reference.h5" "$tmp/session.h5" "$s/bag_none" "$s/bag_lz4" "$s/bag_zstd/" \
             "$s/nosummary.mcap" "$s/bigendian.mcap" "$s/bag_db3"; do
  got=$(events "$input") || fail "recognize $input: $(cat "$tmp/err")"
  [[ "$got" == "$want_events" ]] || fail "recognize $input: events differ from the CSV's"
  got=$(scores "$input") || fail "score $input: $(cat "$tmp/err")"
  [[ "$got" == "$want_scores" ]] || fail "score $input: scores differ from the CSV's"
  n=$((n + 1))
done
echo "identical events and scores from $n inputs"

# tune records what it read by hash: for a bag directory its metadata.yaml and storage file (it
# tried to hash the directory and failed with "error reading file ... to hash it").
"$dteach" tune "$s/bag_zstd" "$s/bag_none" --fix t1,t2 --starts 1 --val 0.5 -o "$tmp/tuned.yaml" --no-sanity \
  > /dev/null 2> "$tmp/err" || fail "tune a bag directory: $(cat "$tmp/err")"
grep -q 'bag_zstd/metadata.yaml' "$tmp/tuned.yaml" || fail "tune: the bag's metadata.yaml is not in the provenance"
grep -q 'bag_zstd/bag_zstd_0.mcap' "$tmp/tuned.yaml" || fail "tune: the bag's storage file is not in the provenance"

# A bag converts to CSV too, and --topic / --time reach the reader.
"$dteach" convert "$s/bag_db3" -o "$tmp/js.csv" --topic /joint_states --time receive
grep -q '^# ros_topic: /joint_states$' "$tmp/js.csv" || fail "convert --topic: $(head -12 "$tmp/js.csv")"
grep -q '^# ros_time: receive time$' "$tmp/js.csv" || fail "convert --time receive"
# Not `head | grep -q`: under pipefail, head dies of SIGPIPE once grep has its match.
grep -q '^t,q1,.*,tau_J7$' <(head -20 "$tmp/js.csv") || fail "a JointState log has q, dq and tau_J"
inspected=$("$dteach" inspect "$s/bag_zstd" --json -) || fail "inspect $s/bag_zstd"
grep -q '"format": "rosbag"' <<<"$inspected" || fail "inspect format"

# Malformed bags: exit 2 and one line naming the file and the place.
expect_error() {  # expect_error INPUT SUBSTRING [ARGS...]
  local input=$1 want=$2
  shift 2
  set +e
  timeout 60 "$dteach" inspect "$input" "$@" > /dev/null 2> "$tmp/err"  # a hang fails (rc 124)
  local rc=$?
  set -e
  [[ $rc == 2 ]] || fail "inspect $input: exit $rc, expected 2: $(cat "$tmp/err")"
  [[ $(wc -l < "$tmp/err") == 1 ]] || fail "inspect $input: not one line: $(cat "$tmp/err")"
  grep -qF -- "$want" "$tmp/err" || fail "inspect $input: expected '$want' in: $(cat "$tmp/err")"
}
expect_error "$b/crc.mcap" "dteach: error: file '$b/crc.mcap', offset "
expect_error "$b/crc.mcap" ": chunk: chunk CRC mismatch: the records' CRC-32 is 0x"
expect_error "$b/compression.mcap" "chunk: unknown chunk compression 'brotli' (expected none, lz4 or zstd)"
expect_error "$b/schema.mcap" "does not match the declared type sensor_msgs/msg/JointState: field 3 is 'float32[] position', expected 'float64[] position'"
expect_error "$b/nostorage" "bag '$b/nostorage': storage file '$b/nostorage/nostorage_0.mcap' named by metadata.yaml (relative_file_paths) does not exist"
expect_error "$b/missingjoint.mcap" "JointState names lack the robot's joint panda_joint4"
expect_error "$b/doublejoint.mcap" "JointState names give the robot's joint panda_joint2 twice (entries 0 and "
# A receive time that is not INTEGER nanoseconds: sqlite converts it without a word (a REAL 1e30
# became INT64_MAX, a log of 7.5e9 s; text that is not a number became 0).
for value in 1e30 "'12 ns'"; do
  rm -rf "$tmp/typed_db3" && cp -r "$s/bag_db3" "$tmp/typed_db3"
  id=$($py - "$tmp/typed_db3/bag_db3_0.db3" "$value" <<'PY'
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
(row,) = con.execute("SELECT m.id FROM messages m JOIN topics t ON m.topic_id = t.id "
                     "WHERE t.name = '/joint_states' ORDER BY m.id LIMIT 1 OFFSET 5").fetchone()
con.execute(f"UPDATE messages SET timestamp = {sys.argv[2]} WHERE id = ?", (row,))
con.commit()
print(row)
PY
)
  kind=$([[ $value == 1e30 ]] && echo "a REAL" || echo "TEXT")
  expect_error "$tmp/typed_db3" "messages row id $id: timestamp is $kind, expected INTEGER nanoseconds" --topic /joint_states --time receive
done
# A bag directory and its own storage file are the same data, given twice.
expect_error "$s/bag_zstd" "file '$s/bag_zstd/bag_zstd_0.mcap' is also given as '$s/bag_zstd'" "$s/bag_zstd/bag_zstd_0.mcap"
# A FIFO where a bag's metadata.yaml or storage file should be is refused, not opened (opening
# it waited for a writer: the run hung).
mkdir -p "$tmp/fifo_meta" "$tmp/fifo_store"
cp "$s/bag_zstd/"*.mcap "$tmp/fifo_meta/"
mkfifo "$tmp/fifo_meta/metadata.yaml"
expect_error "$tmp/fifo_meta" "file '$tmp/fifo_meta/metadata.yaml': not a regular file"
cp "$s/bag_zstd/metadata.yaml" "$tmp/fifo_store/"
for f in "$s/bag_zstd/"*.mcap; do mkfifo "$tmp/fifo_store/$(basename "$f")"; done
expect_error "$tmp/fifo_store" "named by metadata.yaml (relative_file_paths) is not a regular file"
expect_error "$b/twotopics.mcap" "2 sensor_msgs/msg/JointState topics; choose one with --topic (candidates: '/joint_states'"
expect_error "$s/bag_zstd" "no topic '/tf' in the bag (topics: '/franka_robot_state_broadcaster/robot_state' (franka_msgs/msg/FrankaState, 4001 messages)" --topic /tf

# A recording cut short: every complete message before the cut, and a warning.
"$dteach" convert "$b/truncated.mcap" -o "$tmp/cut.csv" --no-sanity 2> "$tmp/err"
grep -q "^dteach: warning: file '$b/truncated.mcap': truncated at byte " "$tmp/err" ||
  fail "truncated: no warning: $(cat "$tmp/err")"
rows=$(grep -c '^[0-9]' "$tmp/cut.csv")
[[ $rows -gt 60 && $rows -lt 120 ]] || fail "truncated: $rows samples, expected 61..119"
echo "malformed bags refused; the truncated bag read to its cut ($rows of 120 samples)"
