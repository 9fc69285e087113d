#!/usr/bin/env python3
"""Side by side: pfc's simulator against MuJoCo, wall time per simulated millisecond.

    cargo build --release -p pfc-sim --bin pfc-scenario
    nice -n 10 /var/tmp/venv-mujoco/bin/python scripts/mujoco/compare_speed.py [--rounds 7]

Interleaved rounds, so that the load of a shared machine falls on both alike. Each round:

- pfc: `pfc-scenario wall` (coman23 on its 8 sole corners, the paper's contact stiffness
  2e5 N/m and damping 1e3 N s/m, the scenario's sim_dt, the whole scenario closed-loop with the
  controller in process); its summary's `sim_period_us` is the median wall time of the
  simulator's steps of one 1 ms control period (the controller's time excluded), i.e. per
  simulated ms. PFC_SCENARIO overrides the binary (default $CARGO_TARGET_DIR or target,
  release/pfc-scenario).
- MuJoCo: `time_mujoco.time_model` (coman23, 8 sole-corner spheres on a floor, PD hold, Euler
  and 1 ms steps, MuJoCo's default contact settings; see time_mujoco.py), one pass of --steps
  individually timed `mj_step` calls after 2 s of settling; its median per 1 ms step.

Prints each round and the ratio pfc / MuJoCo of the medians over rounds (below 1: pfc faster);
--json FILE writes them.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

import mujoco  # noqa: E402
import time_mujoco  # noqa: E402


def pfc_binary():
    if "PFC_SCENARIO" in os.environ:
        return os.environ["PFC_SCENARIO"]
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    return os.path.join(target, "release", "pfc-scenario")


def time_pfc(binary, scenario):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "summary.json")
        run = subprocess.run(
            [binary, scenario, "--json", out], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
        )
        if run.returncode not in (0, 1):
            raise SystemExit(f"{binary} {scenario} failed ({run.returncode}): {run.stderr}")
        with open(out) as f:
            s = json.load(f)
    return {"us_per_ms": s["sim_period_us"], "sim_dt_s": s["sim_dt_s"], "passed": s["passed"]}


def time_mj(steps):
    r = time_mujoco.time_model("coman23", mujoco.mjtIntegrator.mjINT_EULER, "spheres", 2000, steps, 1)
    return {"us_per_ms": r["us_p50"], "ncon": [r.get("ncon_min"), r.get("ncon_max")]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--steps", type=int, default=5000, help="timed MuJoCo steps per round")
    ap.add_argument("--scenario", default="wall")
    ap.add_argument("--json", help="write the rounds and the ratio to this file")
    args = ap.parse_args()
    binary = pfc_binary()
    if not os.path.exists(binary):
        raise SystemExit(f"{binary} not found: cargo build --release -p pfc-sim --bin pfc-scenario")
    rounds = []
    for k in range(args.rounds):
        # Alternate which goes first, so that neither always follows the other.
        order = ("pfc", "mujoco") if k % 2 == 0 else ("mujoco", "pfc")
        r = {}
        for who in order:
            r[who] = time_pfc(binary, args.scenario) if who == "pfc" else time_mj(args.steps)
        r["ratio"] = r["pfc"]["us_per_ms"] / r["mujoco"]["us_per_ms"]
        rounds.append(r)
        print(
            f"round {k + 1}/{args.rounds}: pfc {r['pfc']['us_per_ms']:.2f} us per simulated ms "
            f"(sim_dt {r['pfc']['sim_dt_s'] * 1e3:g} ms, scenario passed: {r['pfc']['passed']}), "
            f"MuJoCo {r['mujoco']['us_per_ms']:.2f} us per 1 ms step: ratio {r['ratio']:.3f}",
            flush=True,
        )
    pfc = statistics.median(r["pfc"]["us_per_ms"] for r in rounds)
    mj = statistics.median(r["mujoco"]["us_per_ms"] for r in rounds)
    ratios = sorted(r["ratio"] for r in rounds)
    summary = {
        "what": "wall time per simulated ms: pfc-scenario wall's sim_period_us against MuJoCo mj_step p50 "
        "(coman23, 8 sole-corner contacts), interleaved rounds",
        "mujoco": mujoco.__version__,
        "cpu": time_mujoco.cpu_name(),
        "loadavg_at_end": list(os.getloadavg()),
        "python": platform.python_version(),
        "rounds": rounds,
        "pfc_us_per_ms_median": pfc,
        "mujoco_us_per_ms_median": mj,
        "ratio_of_medians": pfc / mj,
        "ratio_per_round_min_median_max": [ratios[0], statistics.median(ratios), ratios[-1]],
    }
    print(
        f"median over {len(rounds)} rounds: pfc {pfc:.2f} us, MuJoCo {mj:.2f} us per simulated ms: "
        f"ratio pfc/MuJoCo {pfc / mj:.3f} (per round {ratios[0]:.3f} .. {ratios[-1]:.3f})"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)


if __name__ == "__main__":
    main()
