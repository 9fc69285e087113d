#!/usr/bin/env bash
# Runs one test binary N times in a row and counts the passes: the stress runs behind the
# "passes N of N" figures in the docs.
#
#   scripts/stress.sh N TEST [TEST_FILTER...]
#   e.g. scripts/stress.sh 50 record_demo
#
# TEST is a test target of the workspace (a file of some crate's tests/). It is built once
# (scripts/test_binary.sh, on the shared build), then its binary runs N times with the filters
# given. Prints one line per failed run, the load average at the start and the end, and
# `passed K of N`; exits 1 unless every run passed. Failed runs' output is kept in
# $STRESS_LOG_DIR (default: a fresh temporary directory).
set -euo pipefail
n=$1
test=$2
shift 2
cd "$(dirname "$0")/.."
bin=$(scripts/test_binary.sh "$test" 2>/dev/null) || { echo "stress: no test binary named $test" >&2; exit 2; }
logs=${STRESS_LOG_DIR:-$(mktemp -d -t stress-XXXXXX)}
mkdir -p "$logs"
echo "stress: $bin, $n runs; load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
passed=0
for i in $(seq 1 "$n"); do
  if "$bin" "$@" >"$logs/run-$i.log" 2>&1; then
    passed=$((passed + 1))
    rm -f "$logs/run-$i.log"
  else
    echo "stress: run $i failed (output in $logs/run-$i.log)"
  fi
done
echo "stress: load at end: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "stress: $test passed $passed of $n"
[ "$passed" -eq "$n" ]
