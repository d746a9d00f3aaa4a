#!/usr/bin/env bash
# SIGINT / SIGTERM in the middle of a run: the process ends by that signal, and leaves neither
# its output nor a temporary file (AtomicOutput registers its temporaries for removal on a signal,
# libs/core/src/interrupt.cpp). Each command is interrupted once its temporary exists, i.e.
# while it is writing; tune writes only at the end, so it is interrupted while fitting.
# usage: interrupt.sh DTEACH SOURCE_DIR
set -uo pipefail
# Job control: without it bash starts background jobs with SIGINT ignored, and dteach keeps an
# ignored signal ignored (as under nohup), so the SIGINT cases would test nothing.
set -m
dteach=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0

# run_and_interrupt NAME SIGNAL DIR WHEN ARGS...: starts dteach ARGS in the background, waits
# (WHEN = temp: at most 60 s) for a file to appear under DIR, or WHEN seconds, sends SIGNAL, then checks
# the exit status and that DIR holds nothing new.
run_and_interrupt() {
  local name=$1 sig=$2 dir=$3 wait_temp=$4
  shift 4
  mkdir -p "$dir"
  local before
  before=$(ls -A "$dir")
  "$dteach" "$@" >/dev/null 2>&1 &
  local pid=$! i=0
  if [ "$wait_temp" = temp ]; then
    # Any file under DIR means writing has begun (a temporary, or a first output of a set).
    while [ -z "$(find "$dir" -mindepth 1 -type f -print -quit)" ] && kill -0 "$pid" 2>/dev/null; do
      sleep 0.005
      i=$((i + 1))
      [ "$i" -gt 6000 ] && break
    done
    if [ -z "$(find "$dir" -mindepth 1 -type f -print -quit)" ]; then
      echo "FAIL $name: no temporary appeared (did the run finish before it could be interrupted?)"
      fail=1
      wait "$pid"
      return
    fi
  else
    sleep "$wait_temp"
  fi
  kill -"$sig" "$pid"
  wait "$pid"
  local rc=$? expect
  expect=$((128 + $(kill -l "$sig")))
  local after
  after=$(ls -A "$dir")
  if [ "$rc" -ne "$expect" ]; then
    echo "FAIL $name: exit status $rc, expected $expect (ended by SIG$sig)"
    fail=1
  elif [ "$after" != "$before" ]; then
    echo "FAIL $name: left behind in $dir: $(comm -13 <(echo "$before") <(echo "$after") | tr '\n' ' ')"
    fail=1
  else
    echo "ok $name"
  fi
}

run_and_interrupt "synth dataset (SIGINT)" INT "$work/ds" temp \
  synth dataset --count 400 --seed 1 --threads 1 -o "$work/ds/ds.h5"
# A big input makes convert run long enough to be caught while writing: 40 logs into a directory
# of CSVs (one output set: none of them may remain), and one long CSV log into HDF5.
"$dteach" synth dataset --count 40 --seed 2 --threads 2 -o "$work/big.h5" >/dev/null || fail=1
run_and_interrupt "convert h5 -> csv directory (SIGTERM)" TERM "$work/conv" temp \
  convert "$work/big.h5" -o "$work/conv/csv/"
"$dteach" synth signals --seed 1 --duration 300 --rate 1000 -o "$work/long.csv" >/dev/null || fail=1
run_and_interrupt "convert csv -> h5 (SIGINT)" INT "$work/conv2" temp \
  convert "$work/long.csv" -o "$work/conv2/long.h5"
run_and_interrupt "tune (SIGINT)" INT "$work/tune" 1 \
  tune "$src/datasets/ci" --prior "$src/calibration/paper-dcra.yaml" --seed 1 -o "$work/tune/t.yaml"
exit $fail
