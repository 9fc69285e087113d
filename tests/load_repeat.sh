#!/bin/sh
# The load test (tests/tests/load.rs) N times in a row (default 20) with its defaults or the
# PFC_LOAD_* in the environment: one line per run (passed or failed, missed deadlines, the
# round trip's p99, the writers' rate, the machine's busy and stolen share, the service's CPU
# per step, the load average), then the count. The JSON and log of each run stay in
# $PFC_REPEAT_OUT (default /tmp/pfc-load-repeat). Needs jq.
#
#   tests/load_repeat.sh 20
set -u
n=${1:-20}
out=${PFC_REPEAT_OUT:-/tmp/pfc-load-repeat}
mkdir -p "$out"
test=fifty_watchers_and_ten_writers_at_100_hz_while_the_loop_runs_at_1_khz
# Built once; then the test's binary runs itself, so that a build beside (another cargo in the
# same target directory) does not hold the runs back on cargo's lock.
bin=$("$(dirname "$0")/../scripts/test_binary.sh" load 2>"$out/build.log") || { cat "$out/build.log"; exit 1; }
passed=0
for i in $(seq 1 "$n"); do
    rm -f "$out/$i.json"
    if PFC_LOAD_JSON="$out/$i.json" "$bin" --exact "$test" --ignored --nocapture \
        >"$out/$i.log" 2>&1; then
        verdict=passed
        passed=$((passed + 1))
    else
        verdict=FAILED
    fi
    why=$(grep -m1 -A1 'panicked at' "$out/$i.log" | tail -1 | cut -c1-100)
    line=$(jq -r '"missed \(.loop.missed_fraction * 1000 | round / 10) %, round trip p99 \(.loop.round_trip_p99_us | floor) µs, \(.requests.per_s | floor) requests/s, busy \(.machine.busy), steal \(.machine.steal), service \(.cpu_us_per_step.service) µs/step, load \(.loadavg | split(" ") | .[0])"' "$out/$i.json" 2>/dev/null)
    echo "run $i: $verdict; ${line:-no figures}${why:+; $why}"
done
echo "passed $passed of $n"
echo "by the hypervisor's steal over the run (sorted):"
for i in $(seq 1 "$n"); do
    [ -f "$out/$i.json" ] && jq -r '"\(.machine.steal) \(.loop.missed_fraction)"' "$out/$i.json"
done | sort -n | awk '{ printf "  steal %.1f %%: missed %.1f %%\n", $1 * 100, $2 * 100 }'
