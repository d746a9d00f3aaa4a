#!/usr/bin/env bash
# Makes the ROS 2 bag fixtures of the log tests in OUT (the build tree, never committed): a
# labelled session from `dteach synth signals`, written by make_bags.mjs (@mcap/core, @foxglove/cdr)
# as MCAP bags (none / lz4 / zstd chunks, with and without summary, big-endian CDR) and by
# make_db3.py (Python's sqlite3) as a sqlite3 bag; the malformed bags; the CDR payloads.
#   fixtures.sh DTEACH SOURCE_DIR OUT
set -euo pipefail
dteach=$1 src=$2 out=$3
here="$src/tests/log/rosbag"
if [[ ! -d "$src/scripts/npm/node_modules/@mcap/core" ]]; then
  echo "fixtures.sh: $src/scripts/npm/node_modules lacks @mcap/core; run scripts/setup" >&2
  exit 1
fi
rm -rf "$out"
mkdir -p "$out/native"
# 40 s at 100 Hz with double taps, single taps, pseudo double taps, a push and teaching.
"$dteach" synth signals --seed 3 --duration 40 -o "$out/native/s.csv" > /dev/null
node "$here/make_bags.mjs" session "$out/native/s.csv" "$out/session"
/usr/bin/python3 "$here/make_db3.py" "$out/session/messages.bin" "$out/session/bag_db3.metadata.yaml" \
  "$out/session/bag_db3"
rm "$out/session/messages.bin" "$out/session/messages.bin.topics.json" "$out/session/bag_db3.metadata.yaml"
node "$here/make_bags.mjs" bad "$out/bad"
node "$here/make_bags.mjs" cdr "$out/cdr"
