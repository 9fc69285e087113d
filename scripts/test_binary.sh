#!/bin/sh
# Builds one test target of the workspace (on the shared build) and prints its binary's path,
# so that a script can run the binary itself, many times, without cargo's lock:
#
#   bin=$(scripts/test_binary.sh load) || exit 1
#
# Used by scripts/stress.sh, tests/load_repeat.sh and tests/load_sweep.sh. Build errors go to
# stderr; exits 1 if there is no such test binary.
set -eu
test=$1
cd "$(dirname "$0")/.."
bin=$(cargo test --release --workspace --test "$test" --no-run --message-format=json |
  python3 -c 'import json,sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == sys.argv[1] and m["profile"]["test"]:
        print(m["executable"])' "$test" | tail -1)
[ -n "$bin" ] || { echo "test_binary: no test binary named $test" >&2; exit 1; }
echo "$bin"
