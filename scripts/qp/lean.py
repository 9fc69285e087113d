"""How far the COM leans towards the wall before a sole corner unloads, with and without the
constrained choice of the internal forces (issue 14).

Runs `pfc-scenario` on sim/scenarios/wall_lean.json (QP on) and wall_lean_min_torque.json (the
least-norm internal forces), each with `--series`, and reports, from the lean's start (t = 6 s),
the COM's shift along y when the first supporting sole corner carried less than 1 N, and whether
the run went on to the end. Standard library only.

    cargo build --release -p pfc-sim --bin pfc-scenario
    python3 scripts/qp/lean.py [--bin target/release/pfc-scenario] [--out lean.json]
"""

import argparse
import json
import os
import pathlib
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
LEAN_START = 6.0
CORNER_N = 1.0


def run(binary, scenario):
    with tempfile.TemporaryDirectory() as tmp:
        series = pathlib.Path(tmp) / "series.jsonl"
        summary = pathlib.Path(tmp) / "summary.json"
        p = subprocess.run(
            [binary, str(ROOT / "sim/scenarios" / f"{scenario}.json"), "--series", str(series),
             "--json", str(summary)],
            capture_output=True, text=True)
        records = [json.loads(line) for line in series.read_text().splitlines() if line.strip()]
        summ = json.loads(summary.read_text()) if summary.exists() else None
    y0 = next(r["com"][1] for r in records if r["t"] >= LEAN_START)
    first = None
    for r in records:
        if r["t"] < LEAN_START:
            continue
        low = [(n, f) for n, f in r["min_corner_forces"] if f < CORNER_N]
        if low:
            first = {"t": r["t"], "com_y_shift_mm": 1e3 * (r["com"][1] - y0), "corners": low}
            break
    last = records[-1]
    return {
        "scenario": scenario,
        "exit_code": p.returncode,
        "error": p.stderr.strip().splitlines()[-1] if p.returncode == 2 and p.stderr.strip() else None,
        "last_t": last["t"],
        "first_corner_below_1n": first,
        "largest_com_y_shift_mm": 1e3 * min(r["com"][1] - y0 for r in records if r["t"] >= LEAN_START),
        "controller_step_us_p50": summ["controller_step_us"]["p50"] if summ else None,
    }


def main():
    ap = argparse.ArgumentParser()
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    ap.add_argument("--bin", default=str(pathlib.Path(target) / "release/pfc-scenario"))
    ap.add_argument("--out")
    a = ap.parse_args()
    res = [run(a.bin, s) for s in ("wall_lean", "wall_lean_min_torque")]
    text = json.dumps(res, indent=1)
    print(text)
    if a.out:
        pathlib.Path(a.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
