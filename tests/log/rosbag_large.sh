#!/usr/bin/env bash
# A large ROS 2 bag (make_bags.mjs large: zstd chunks of 4 MB, FrankaState at 1 kHz) converts to
# HDF5 with bounded memory: the peak RSS of `dteach convert` (GNU time's "Maximum resident set
# size") stays under 100 MB while the bag is several times that.
#   rosbag_large.sh DTEACH SOURCE_DIR WORKDIR [MB=200]
set -euo pipefail
dteach=$1 src=$2 work=$3 mb=${4:-200}
rm -rf "$work"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
messages=$(node "$src/tests/log/rosbag/make_bags.mjs" large "$work/big.mcap" "$mb")
size=$(stat -c %s "$work/big.mcap")
# --no-sanity: the generated angles are noise, not a Panda's configuration.
/usr/bin/time -v "$dteach" convert "$work/big.mcap" -o "$work/big.h5" --no-sanity 2> "$work/time.txt"
rss_kb=$(sed -n 's/^\s*Maximum resident set size (kbytes): //p' "$work/time.txt")
samples=$("$dteach" inspect "$work/big.h5" --json - --no-sanity | /usr/bin/python3 -c \
  'import json,sys; print(json.load(sys.stdin)[0]["samples"])')
echo "bag $((size / 1048576)) MB, $messages messages -> $samples samples, peak RSS $((rss_kb / 1024)) MB"
[[ $samples == "$messages" ]] || { echo "FAIL: $samples samples, expected $messages" >&2; exit 1; }
[[ $size -gt $((mb * 1048576 * 9 / 10)) ]] || { echo "FAIL: the bag is only $size bytes" >&2; exit 1; }
[[ $rss_kb -lt 102400 ]] || { echo "FAIL: peak RSS $rss_kb kB >= 100 MB" >&2; exit 1; }
