#!/usr/bin/env python3
"""Side by side: pfc's simulator against MuJoCo, wall time per simulated millisecond.

    export CARGO_TARGET_DIR=...   # where pfc-scenario was built (default: target)
    cargo build --release --workspace --bin pfc-scenario
    nice -n 10 /var/tmp/venv-mujoco/bin/python scripts/mujoco/side_by_side.py \\
        [--rounds 7] [--dts 0.001,0.0005] [--json scripts/mujoco/side_by_side.json]

Both are timed in the same invocation, in interleaved rounds (the order alternating from one
round to the next), so that the load of a shared machine falls on both alike. Each round:

- pfc: `pfc-scenario wall` (coman23 on its 8 sole corners and a hand point against a
  frictional wall, the paper's contact stiffness 2e5 N/m and damping 1e3 N s/m, the whole
  scenario closed-loop with the controller in process), once per step size of --dts (a copy of
  the scenario with only `sim_dt` changed; `default` is the committed scenario as it is). Its
  summary's `sim_period_us` is the median wall time of the simulator's steps of one 1 ms
  control period (the controller's time excluded), i.e. per simulated ms. PFC_SCENARIO
  overrides the binary (default $CARGO_TARGET_DIR or target, then release/pfc-scenario).
- MuJoCo: `time_mujoco.time_model` (coman23, 8 sole-corner spheres on a floor, PD hold inside
  mj_step, 1 ms steps, MuJoCo's default contact settings, Euler and implicitfast; see
  time_mujoco.py), one pass of --steps individually timed `mj_step` calls after 2 s of settling;
  its median per 1 ms step. That median includes the Python call and the timer
  (`timer_overhead_ns_p50`, and about 1 us for the call), which counts against MuJoCo.

Prints each round and, per pfc step size and MuJoCo integrator, the median over rounds and the
ratio pfc / MuJoCo of those medians (1 or less: pfc as fast or faster); --json FILE writes them.
Exits 1 when the default step's ratio against MuJoCo's Euler is above 1.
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

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


def pfc_binary():
    if "PFC_SCENARIO" in os.environ:
        return os.environ["PFC_SCENARIO"]
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    return os.path.join(target, "release", "pfc-scenario")


def scenario_files(scenario, dts, tmp):
    """{label: path}: the committed scenario for "default", a copy with sim_dt changed otherwise
    (its robot path made absolute, as a relative one is taken from the file's folder)."""
    src = scenario if os.path.exists(scenario) else os.path.join(REPO, "sim", "scenarios", scenario + ".json")
    with open(src) as f:
        sc = json.load(f)
    if sc["robot"] != "coman23" and not os.path.isabs(sc["robot"]):
        sc["robot"] = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(src)), sc["robot"]))
    files = {}
    for dt in dts:
        if dt == "default":
            files[f"default ({sc['sim_dt'] * 1e3:g} ms)"] = src
            continue
        sc["sim_dt"] = float(dt)
        path = os.path.join(tmp, f"scenario_dt_{dt}.json")
        with open(path, "w") as f:
            json.dump(sc, f)
        files[f"{float(dt) * 1e3:g} ms"] = path
    return files


def time_pfc(binary, path, tmp):
    out = os.path.join(tmp, "summary.json")
    run = subprocess.run([binary, path, "--json", out], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if run.returncode not in (0, 1):
        raise SystemExit(f"{binary} {path} failed ({run.returncode}): {run.stderr}")
    with open(out) as f:
        s = json.load(f)
    keep = ("force_rmse_n", "com_rmse_mm", "max_force_jump_n", "min_corner_force_n", "max_foot_slip_mm")
    return {"us_per_ms": s["sim_period_us"], "sim_dt_s": s["sim_dt_s"], "passed": s["passed"],
            **{k: s.get(k) for k in keep}}


def time_mj(integrator, steps):
    r = time_mujoco.time_model("coman23", INTEGRATORS[integrator], "spheres", 2000, steps, 1)
    return {"us_per_ms": r["us_p50"], "ncon": [r["ncon_min"], r["ncon_max"]],
            "timer_overhead_ns_p50": r["timer_overhead_ns_p50"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--steps", type=int, default=5000, help="timed MuJoCo steps per round")
    ap.add_argument("--scenario", default="wall", help="a built-in scenario name or a scenario file")
    ap.add_argument("--dts", default="default,0.0005",
                    help="pfc step sizes, s, comma-separated ('default': the scenario's own)")
    ap.add_argument("--integrators", default="euler,implicitfast", help="MuJoCo integrators")
    ap.add_argument("--json", help="write the rounds, medians and ratios to this file")
    args = ap.parse_args()
    binary = pfc_binary()
    if not os.path.exists(binary):
        raise SystemExit(f"{binary} not found: cargo build --release --workspace --bin pfc-scenario")
    integrators = args.integrators.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        files = scenario_files(args.scenario, args.dts.split(","), tmp)
        jobs = [("pfc", label) for label in files] + [("mujoco", i) for i in integrators]
        rounds = []
        for k in range(args.rounds):
            order = jobs if k % 2 == 0 else jobs[::-1]
            r = {"pfc": {}, "mujoco": {}}
            for who, what in order:
                if who == "pfc":
                    r["pfc"][what] = time_pfc(binary, files[what], tmp)
                else:
                    r["mujoco"][what] = time_mj(what, args.steps)
            rounds.append(r)
            cells = [f"pfc {lab} {x['us_per_ms']:.2f}" for lab, x in r["pfc"].items()]
            cells += [f"MuJoCo {i} {x['us_per_ms']:.2f}" for i, x in r["mujoco"].items()]
            print(f"round {k + 1}/{args.rounds} (us per simulated ms): " + ", ".join(cells), flush=True)
    med = {
        "pfc": {lab: statistics.median(r["pfc"][lab]["us_per_ms"] for r in rounds) for lab in files},
        "mujoco": {i: statistics.median(r["mujoco"][i]["us_per_ms"] for r in rounds) for i in integrators},
    }
    ratios = {f"pfc {lab} / MuJoCo {i}": med["pfc"][lab] / med["mujoco"][i] for lab in files for i in integrators}
    table = []
    for lab in files:
        last = rounds[-1]["pfc"][lab]
        table.append({"pfc_step": lab, "pfc_us_per_sim_ms_p50": med["pfc"][lab],
                      "scenario_passed": all(r["pfc"][lab]["passed"] for r in rounds),
                      **{f"ratio_vs_mujoco_{i}": med["pfc"][lab] / med["mujoco"][i] for i in integrators},
                      **{k: last[k] for k in last if k not in ("us_per_ms", "passed")}})
    summary = {
        "what": "wall time per simulated ms: pfc-scenario's sim_period_us (the sim's steps of one 1 ms control "
        "period, median over the run) against MuJoCo's mj_step p50 per 1 ms step (coman23, 8 sole-corner "
        "spheres, PD hold), interleaved rounds; medians over rounds",
        "command": "python " + " ".join(sys.argv),
        "scenario": args.scenario,
        "mujoco": mujoco.__version__,
        "cpu": time_mujoco.cpu_name(),
        "ncpu": os.cpu_count(),
        "loadavg_at_end": list(os.getloadavg()),
        "python": platform.python_version(),
        "median_us_per_sim_ms": med,
        "ratios_pfc_over_mujoco": ratios,
        "table": table,
        "rounds": rounds,
    }
    print("\nmedian over", len(rounds), "rounds, us per simulated ms:")
    for lab in files:
        cells = ", ".join(f"/ MuJoCo {i} {med['mujoco'][i]:.2f} = {med['pfc'][lab] / med['mujoco'][i]:.3f}"
                          for i in integrators)
        print(f"  pfc {lab:16s} {med['pfc'][lab]:6.2f}  {cells}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
            f.write("\n")
        print(f"wrote {args.json}")
    first = next(iter(files))
    return 0 if med["pfc"][first] <= med["mujoco"][integrators[0]] else 1


if __name__ == "__main__":
    sys.exit(main())
