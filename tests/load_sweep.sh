#!/bin/sh
# The load test (tests/tests/load.rs) over watchers = 0, 10, 25, 50 (10 writers at 100 Hz
# each), the watchers and writers connected to the service directly and through a router; one
# JSON per run in $PFC_SWEEP_OUT (default /tmp/pfc-load-sweep), then a markdown table of the
# service's cost per control step and the loop's missed deadlines. Needs jq.
#
#   tests/load_sweep.sh            # 3 s runs
#   PFC_LOAD_SECS=5 PFC_LOAD_NICE=10 tests/load_sweep.sh
#
# Every run records the load average it ran at; the deadline assertion is off
# (PFC_LOAD_MAX_MISSED=1), the correctness assertions are not.
set -eu
out=${PFC_SWEEP_OUT:-/tmp/pfc-load-sweep}
mkdir -p "$out"
test=fifty_watchers_and_ten_writers_at_100_hz_while_the_loop_runs_at_1_khz
# Built once; then the test's binary runs itself (a build beside does not hold it on cargo's lock).
bin=$("$(dirname "$0")/../scripts/test_binary.sh" load 2>"$out/build.log") || { cat "$out/build.log"; exit 1; }
for via in ${PFC_SWEEP_VIA:-direct router}; do
    for w in ${PFC_SWEEP_WATCHERS:-0 10 25 50}; do
        echo "load sweep: $via, $w watchers" >&2
        rm -f "$out/$via-$w.json"
        PFC_LOAD_VIA=$via PFC_LOAD_WATCHERS=$w PFC_LOAD_MAX_MISSED=1 \
            PFC_LOAD_JSON="$out/$via-$w.json" \
            "$bin" --exact "$test" --ignored --nocapture \
            >"$out/$via-$w.log" 2>&1 || echo "load sweep: $via, $w watchers failed: $out/$via-$w.log" >&2
    done
done
echo "| via | watchers | service CPU µs/step | service tcp bytes/step (÷ diagnostics size) | router CPU µs/step | clients CPU µs/step | sim process CPU µs/step | control step p50 / p99 µs | round trip p50 / p99 µs | missed deadlines | machine busy / steal | load average |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for via in ${PFC_SWEEP_VIA:-direct router}; do
    for w in ${PFC_SWEEP_WATCHERS:-0 10 25 50}; do
        f="$out/$via-$w.json"
        [ -f "$f" ] || { echo "| $via | $w | (failed) |||||||||"; continue; }
        jq -r '"| \(.via) | \(.watchers) | \(.cpu_us_per_step.service) | \(.service_tcp.bytes_per_step) (\(.service_tcp.diagnostics_per_step // "-")) | \(.cpu_us_per_step.router // "-") | \(.cpu_us_per_step.clients) | \(.cpu_us_per_step.sim) | \(.loop.control_step_p50_us | floor) / \(.loop.control_step_p99_us | floor) | \(.loop.round_trip_p50_us | floor) / \(.loop.round_trip_p99_us | floor) | \(.loop.missed_deadlines) of \(.loop.steps) (\(.loop.missed_fraction * 1000 | round / 10) %) | \(.machine.busy) / \(.machine.steal) | \(.loadavg | split(" ") | .[0:3] | join(" ")) |"' "$f"
    done
done
