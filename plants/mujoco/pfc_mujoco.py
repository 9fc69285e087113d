#!/usr/bin/env python3
"""pfc-mujoco: MuJoCo as the plant of pfc-service, over Zenoh.

Loads a pfc scenario file (sim/scenarios/*.json), builds its MuJoCo model (plant.py), starts a run
on the service with a RunRequest, and closes the loop at the scenario's control rate: it publishes
a State (q, v and each sensor's wrench from MuJoCo's contact forces), applies the Torque that
answers it over the control period, sends the scenario's events as ConfigRequests at their sim
time, and prints the same summary as `pfc-sim --json` (sim/src/runner.rs, Summary), judged on the
scenario's thresholds. Exit status: 0 when the run passed, 1 when a threshold failed, 2 on error.

    pfc-service --robot coman23 --listen tcp/127.0.0.1:7447 &
    /var/tmp/venv-mujoco/bin/python plants/mujoco/pfc_mujoco.py sim/scenarios/wall.json \\
        --connect tcp/127.0.0.1:7447 --json /tmp/wall-mujoco.json
"""

import argparse
import json
import math
import sys
import time

import mujoco
import numpy as np

import link as zlink
import plant as mplant


def percentiles(x):
    """Median, 99th percentile and largest, as sim/src/runner.rs's `percentiles`."""
    if not x:
        return {"p50": 0.0, "p99": 0.0, "max": 0.0}
    x = sorted(x)

    def at(p):
        return x[int(round((len(x) - 1) * p))]

    return {"p50": at(0.5), "p99": at(0.99), "max": x[-1]}


class Report:
    """What one control step gave (from the service's Diagnostics): rows, COM error."""

    def __init__(self):
        self.rows = []
        self.com_error = None

    def fill(self, d, com_task):
        self.rows = [
            {
                "contact": r["contact"],
                "row": r["row"],
                "supporting": r["supporting"],
                "direction": r["direction"],
                "force": r.get("target", r.get("predicted", 0.0)),
                "measured": r.get("measured"),
                "held": r.get("held", False),
            }
            for r in d["rows"]
        ]
        self.com_error = next((t["error"] for t in d["tasks"] if t["name"] == com_task), None)


class RowForces:
    """Each force-controlled row's figures, whole and held, as sim/src/runner/rows.rs's."""

    def __init__(self, force_settle):
        self.force_settle = force_settle
        self.rows = {}  # (contact, row) -> sums, in order of first appearance

    def add(self, t, report_rows, normal_of):
        held_now = {(r["contact"], r["row"]) for r in report_rows if not r["supporting"] and r["held"]}
        for key, acc in self.rows.items():
            if key not in held_now:
                acc["held_since"] = None
        for r in report_rows:
            if r["supporting"]:
                continue
            key = (r["contact"], r["row"])
            acc = self.rows.get(key)
            if acc is None:
                n = normal_of(r["contact"])
                normal = r["row"] < 3 and n is not None and abs(float(n @ np.asarray(r["direction"]))) > 0.999
                acc = self.rows[key] = {
                    "normal": bool(normal),
                    "se": 0.0,
                    "n": 0,
                    "max": 0.0,
                    "held_se": 0.0,
                    "held_n": 0,
                    "held_since": None,
                }
            if r["held"] and acc["held_since"] is None:
                acc["held_since"] = t
            if r["measured"] is None:
                continue
            e = r["measured"] - r["force"]
            acc["se"] += e * e
            acc["n"] += 1
            acc["max"] = max(acc["max"], abs(e))
            if acc["held_since"] is not None and t >= acc["held_since"] + self.force_settle:
                acc["held_se"] += e * e
                acc["held_n"] += 1

    def finish(self):
        def rms(se, n):
            return math.sqrt(se / n) if n else 0.0

        return [
            {
                "contact": c,
                "row": row,
                "normal": a["normal"],
                "rmse_n": rms(a["se"], a["n"]),
                "samples": a["n"],
                "max_error_n": a["max"],
                "held_rmse_n": rms(a["held_se"], a["held_n"]),
                "held_samples": a["held_n"],
            }
            for (c, row), a in self.rows.items()
        ]


def pooled_held(rows, which):
    se = sum(r["held_rmse_n"] ** 2 * r["held_samples"] for r in rows if which(r))
    n = sum(r["held_samples"] for r in rows if which(r))
    return (math.sqrt(se / n) if n else 0.0), n


def com_task_of(scenario):
    name = scenario["metrics"].get("com_task")
    if name:
        return name
    return next((t["name"] for t in scenario["stack"]["tasks"] if t.get("type") == "com"), None)


KNOWN_THRESHOLDS = {
    "normal_force_rmse_n",
    "force_rmse_n",
    "row_force_rmse_n",
    "com_rmse_mm",
    "max_force_jump_n",
    "min_force_jump_n",
    "min_corner_force_n",
    "max_foot_slip_mm",
    "allow_clipping",
}


def judge(scenario, s):
    """The verdict against `metrics.thresholds`, word for word as sim/src/runner/summary.rs's
    `judge`. MuJoCo is another plant: the scenario's `metrics.regression` (guards near what
    pfc's own simulator achieves) is not applied here."""
    th = scenario["metrics"]["thresholds"]
    unknown = set(th) - KNOWN_THRESHOLDS
    if unknown:
        raise ValueError(f"unknown thresholds {sorted(unknown)} (known: {sorted(KNOWN_THRESHOLDS)})")
    fails = s["failures"]

    def fail(ok, what):
        if not ok:
            fails.append(what)

    if th.get("normal_force_rmse_n") is not None:
        x = th["normal_force_rmse_n"]
        fail(
            s["normal_force_samples"] > 0 and s["normal_force_rmse_n"] <= x,
            f"normal-row force RMSE {s['normal_force_rmse_n']:.5f} N > {x} N (or no samples)",
        )
    if th.get("force_rmse_n") is not None:
        x = th["force_rmse_n"]
        fail(s["force_samples"] > 0 and s["force_rmse_n"] <= x, f"force RMSE {s['force_rmse_n']:.5f} N > {x} N (or no samples)")
    if th.get("row_force_rmse_n") is not None:
        x = th["row_force_rmse_n"]
        rows = s["force_rows"]
        worst = max(rows, key=lambda r: r["rmse_n"]) if rows else None
        fail(
            worst is not None and worst["rmse_n"] <= x and all(r["samples"] > 0 for r in rows),
            f"force RMSE of {worst['contact']} row {worst['row']} with its ramps {worst['rmse_n']:.4f} N > {x} N (or a row with no samples)"
            if worst is not None
            else f"no force-controlled row to hold to {x} N",
        )
    if th.get("com_rmse_mm") is not None:
        x = th["com_rmse_mm"]
        fail(s["com_samples"] > 0 and s["com_rmse_mm"] <= x, f"COM RMSE {s['com_rmse_mm']:.4f} mm > {x} mm (or no samples)")
    sensed = s["measured_periods"] > 1
    if th.get("max_force_jump_n") is not None:
        x = th["max_force_jump_n"]
        fail(sensed and s["max_force_jump_n"] <= x, f"force jump {s['max_force_jump_n']:.3f} N > {x} N (or not measured)")
    if th.get("min_force_jump_n") is not None:
        x = th["min_force_jump_n"]
        fail(sensed and s["max_force_jump_n"] >= x, f"force jump {s['max_force_jump_n']:.3f} N < {x} N (the hard switch should jump)")
    if th.get("min_corner_force_n") is not None:
        x = th["min_corner_force_n"]
        fail(sensed and s["min_corner_force_n"] >= x, f"a supporting sole corner carried {s['min_corner_force_n']:.2f} N < {x} N (or not measured)")
    if th.get("max_foot_slip_mm") is not None:
        x = th["max_foot_slip_mm"]
        fail(sensed and s["max_foot_slip_mm"] <= x, f"a supporting foot slipped {s['max_foot_slip_mm']:.3f} mm > {x} mm (or not measured)")
    c = s["clipped_steps"]
    fail(
        c == 0 or th.get("allow_clipping", False),
        f"{c} control steps applied a clipped torque (τ is not eq. (2)'s; the scenario does not allow clipping)",
    )
    nf, refused = s["non_finite_torques"], len(s["refused_events"])
    fail(nf == 0, f"{nf} control steps failed")
    fail(refused == 0, f"{refused} events refused")
    s["passed"] = not fails


def run(scenario, p, ln, real_time=False, step_timeout=5.0, deadline=0.9, max_age=20, series=None):
    """The closed loop; the summary of sim/src/runner.rs's `run_with` (plus `plant`)."""
    m, d = p.model, p.data
    period = 1.0 / scenario["control_hz"]
    n_steps = int(round(scenario["duration"] * scenario["control_hz"]))
    sub = p.steps_per_control
    metrics = scenario["metrics"]
    events = sorted(scenario["events"], key=lambda e: e["t"])
    next_event = 0
    sensors = p.sensors
    ng = len(sensors)
    normals = [np.asarray(s.get("normal", [0, 0, 1.0]), dtype=float) for s in sensors]
    normals = [n / np.linalg.norm(n) for n in normals]
    sole = [bool(s.get("sole", False)) for s in sensors]
    jump_group = [not metrics["jump_sensors"] or s["name"] in metrics["jump_sensors"] for s in sensors]
    foot_start = [p.sensor_position(g) for g in range(ng)]
    com_task = com_task_of(scenario)
    n_joints = len(p.joints)

    s = {
        "scenario": scenario["name"],
        "duration_s": scenario["duration"],
        "control_hz": scenario["control_hz"],
        "sim_dt_s": scenario["sim_dt"],
        "steps": 0,
        "normal_force_rmse_n": 0.0,
        "normal_force_samples": 0,
        "force_rmse_n": 0.0,
        "force_samples": 0,
        "force_rows": [],
        "com_rmse_mm": 0.0,
        "com_samples": 0,
        "max_force_jump_n": 0.0,
        "max_force_jump_by_sensor_n": [[x["name"], 0.0] for x in sensors],
        "measured_periods": 0,
        "max_torque_jump_nm": 0.0,
        "min_corner_force_n": math.inf,
        "max_foot_slip_mm": 0.0,
        "non_finite_torques": 0,
        "clipped_steps": 0,
        "controller_step_us": None,
        "sim_period_us": 0.0,
        "realtime_factor": 0.0,
        "peak_normal_force_n": [[x["name"], 0.0] for x in sensors],
        "refused_events": [],
        "passed": False,
        "failures": [],
    }
    books = {
        "mode": "real_time" if real_time else "lock_step",
        "states": 0,
        "torques": 0,
        "holds": 0,
        "stale_torque_steps": 0,
        "fallback_steps": 0,
        "blended_steps": 0,
        "resumes": 0,
        "missing_reports": 0,
    }
    round_trip, up, down = [], [], []
    rows = RowForces(metrics["force_settle"])
    com_se, com_n = 0.0, 0
    prev_normal = [None] * ng
    prev_tau = None
    tau = np.zeros(n_joints)
    step_us, sim_us = [], []
    supporting = [False] * ng
    report = Report()
    forces, moments = p.point_forces()
    wall = time.monotonic()
    first = None
    for k in range(n_steps):
        t = k * period
        while next_event < len(events) and events[next_event]["t"] <= t + 1e-9:
            err = ln.configure(events[next_event]["change"], t)
            if err is not None:
                s["refused_events"].append(f"t = {events[next_event]['t']:.3f} s: {err}")
            next_event += 1
        wrenches = [
            {"name": name, "force": f.tolist(), "moment": mo.tolist()} for name, f, mo in p.wrenches(forces, moments)
        ]
        q, v = p.q().tolist(), p.v().tolist()
        if real_time:
            if first is None:
                first = time.monotonic()
            start = first + k * period
            wait = start - time.monotonic()
            if wait > 0:
                time.sleep(wait)
        started = time.monotonic()
        stamp = ln.publish_state(k, t, q, v, wrenches)
        books["states"] += 1
        ok = False
        if not real_time:
            torque = ln.wait(ln.torques, k, started + step_timeout)
            if torque is None or torque["seq"] != k:
                raise zlink.LinkError(f"no torque for state seq {k} within {step_timeout} s")
            got = time.monotonic()
            if torque["status"] == "ok":
                books["torques"] += 1
                tau = np.asarray(torque["tau"], dtype=float)
                s["clipped_steps"] += int(torque.get("clipped", 0) > 0)
                ok = True
                diag = ln.wait(ln.diagnostics, k, time.monotonic() + step_timeout)
                if diag is None or diag["seq"] != k:
                    books["missing_reports"] += 1
                if diag is not None:
                    report.fill(diag, com_task)
            else:
                books["holds"] += 1
        else:
            torque = ln.wait(ln.torques, k, start + deadline * period)
            got = time.monotonic()
            latest = ln.latest_ok
            if torque is not None and torque["seq"] == k and torque["status"] == "ok":
                books["torques"] += 1
                tau = np.asarray(torque["tau"], dtype=float)
                ok = True
            elif torque is not None and torque["seq"] == k:
                books["holds"] += 1
            elif latest is not None and latest["seq"] + max_age >= k:
                books["stale_torque_steps"] += 1
                tau = np.asarray(latest["tau"], dtype=float)
                ok = True
            else:
                # No torque recent enough: no torque (the robot falls; the run says why).
                books["fallback_steps"] += 1
                tau = np.zeros(n_joints)
            diag = ln.latest(ln.diagnostics)
            if diag is not None:
                report.fill(diag, com_task)
            else:
                books["missing_reports"] += 1
        if torque is not None and torque["seq"] == k:
            round_trip.append((got - started) * 1e6)
            now_us = time.time_ns() / 1000.0
            if torque.get("received_us") is not None:
                up.append(torque["received_us"] - stamp)
            if torque.get("stamp_us") is not None:
                down.append(now_us - torque["stamp_us"])
        step_us.append((time.monotonic() - started) * 1e6)
        measuring = t >= metrics["settle_time"]
        if ok:
            for g in range(ng):
                supporting[g] = any(r["contact"] == sensors[g]["name"] and r["supporting"] for r in report.rows)
            if measuring:
                names = [x["name"] for x in sensors]
                rows.add(t, report.rows, lambda c: normals[names.index(c)] if c in names else None)
                if report.com_error is not None:
                    com_se += report.com_error**2
                    com_n += 1
        else:
            s["non_finite_torques"] += 1
        if measuring:
            if prev_tau is not None:
                s["max_torque_jump_nm"] = max(s["max_torque_jump_nm"], float(np.max(np.abs(prev_tau - tau))))
            prev_tau = tau.copy()
        p.set_torque(tau)
        t0 = time.perf_counter()
        for _ in range(sub):
            mujoco.mj_step(m, d)
        sim_us.append((time.perf_counter() - t0) * 1e6)
        # MuJoCo resets the state when its accelerations blow up, and counts it.
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0 or not np.all(np.isfinite(d.qpos)):
            raise zlink.LinkError(f"MuJoCo diverged at t = {t + period:.3f} s")

        # Sensor metrics after the step.
        forces, moments = p.point_forces()
        ws = p.wrenches(forces, moments)
        if series is not None:
            rec = {
                "t": t,
                "normal_forces": [[x["name"], float(normals[g] @ ws[g][1])] for g, x in enumerate(sensors)],
                "rows": [[r["contact"], r["row"], r["supporting"], r["force"], r["measured"]] for r in report.rows],
                "com_error": report.com_error,
            }
            series.write(json.dumps(rec) + "\n")
        s["measured_periods"] += int(measuring)
        for g in range(ng):
            normal = float(normals[g] @ ws[g][1])
            s["peak_normal_force_n"][g][1] = max(s["peak_normal_force_n"][g][1], normal)
            if measuring and prev_normal[g] is not None:
                jump = abs(normal - prev_normal[g])
                by_sensor = s["max_force_jump_by_sensor_n"][g]
                by_sensor[1] = max(by_sensor[1], jump)
                if jump_group[g]:
                    s["max_force_jump_n"] = max(s["max_force_jump_n"], jump)
            prev_normal[g] = normal
            if measuring and sole[g] and supporting[g]:
                corner = min(np.linalg.norm(forces[i]) for i, sg in enumerate(p.sphere_sensor) if sg == g)
                s["min_corner_force_n"] = min(s["min_corner_force_n"], float(corner))
                drift = p.sensor_position(g) - foot_start[g]
                s["max_foot_slip_mm"] = max(s["max_foot_slip_mm"], 1e3 * math.hypot(drift[0], drift[1]))
    wall_s = time.monotonic() - wall
    s["steps"] = n_steps
    s["force_rows"] = rows.finish()
    s["force_rmse_n"], s["force_samples"] = pooled_held(s["force_rows"], lambda r: True)
    s["normal_force_rmse_n"], s["normal_force_samples"] = pooled_held(s["force_rows"], lambda r: r["normal"])
    s["com_samples"] = com_n
    s["com_rmse_mm"] = 1e3 * math.sqrt(com_se / com_n) if com_n else 0.0
    if s["min_corner_force_n"] == math.inf:
        s["min_corner_force_n"] = 0.0
    s["controller_step_us"] = percentiles(step_us)
    s["sim_period_us"] = percentiles(sim_us)["p50"]
    s["realtime_factor"] = scenario["duration"] / wall_s
    books["round_trip_us"] = percentiles(round_trip)
    books["up_us"] = percentiles(up)
    books["down_us"] = percentiles(down)
    books["loop_hz"] = (books["states"] - 1) / wall_s if books["states"] > 1 else 0.0
    s["link"] = books
    judge(scenario, s)
    return s


def main():
    ap = argparse.ArgumentParser(description="MuJoCo as the plant of pfc-service, over Zenoh")
    ap.add_argument("scenario", help="a scenario file (sim/scenarios/*.json)")
    ap.add_argument("--connect", action="append", default=[], help="Zenoh endpoint to connect to (repeatable)")
    ap.add_argument("--listen", action="append", default=[], help="Zenoh endpoint to listen on (repeatable)")
    ap.add_argument("--mode", default="peer", choices=["peer", "client"])
    ap.add_argument("--prefix", help="key prefix (default pfc/<URDF robot name>)")
    ap.add_argument("--real-time", action="store_true", help="pace the loop at the control rate (default: lock-step)")
    ap.add_argument("--json", help="write the summary here")
    ap.add_argument("--series", help="write the per-step normal forces and rows here (JSON lines)")
    ap.add_argument("--contact", default="paper", choices=["paper", "default"], help="contact settings (README.md)")
    ap.add_argument("--solimp", default="0.9,0.95,0.001,0.5,2", help="contact impedance: dmin,dmax,width,mid,power")
    ap.add_argument("--cone", default="elliptic", choices=["pyramidal", "elliptic"])
    ap.add_argument("--impratio", type=float, default=10.0, help="frictional-to-normal impedance ratio")
    ap.add_argument("--noslip", type=int, default=0, help="noslip solver iterations (0: off)")
    ap.add_argument("--integrator", default="implicitfast", choices=["euler", "implicitfast", "implicit", "rk4"])
    # MuJoCo's own step, not the scenario's sim_dt: pfc's simulator steps 1 ms (its implicit
    # contacts converge there), MuJoCo's soft contacts with the paper's stiffness were set up and
    # measured at 0.5 ms (README.md).
    ap.add_argument("--dt", type=float, default=0.0005, help="MuJoCo timestep, s (default 0.5 ms)")
    ap.add_argument("--radius", type=float, default=mplant.SPHERE_RADIUS, help="contact sphere radius, m")
    ap.add_argument("--connect-timeout", type=float, default=20.0)
    ap.add_argument(
        "--no-low-latency",
        action="store_true",
        help="zenoh's ordinary transport (by default its low-latency one, as pfc-service's)",
    )
    args = ap.parse_args()

    try:
        scenario = mplant.load_scenario(args.scenario)
        mplant.SPHERE_RADIUS = args.radius
        if args.dt:
            scenario["sim_dt"] = args.dt
        settings = mplant.ContactSettings(
            mode=args.contact,
            solimp=tuple(float(x) for x in args.solimp.split(",")),
            cone=args.cone,
            impratio=args.impratio,
            noslip_iterations=args.noslip,
        )
        p = mplant.build(scenario, settings, args.integrator)
        prefix = args.prefix or f"pfc/{p.robot}"
        connect = args.connect or ([] if args.listen else ["tcp/127.0.0.1:7447"])
        ln = zlink.Link(prefix, connect, args.listen, args.mode, low_latency=not args.no_low_latency)
        try:
            ln.wait_for_service(args.connect_timeout)
            ln.start_run(p.robot, p.q(), p.v(), scenario["stack"], args.connect_timeout)
            series = open(args.series, "w") if args.series else None
            try:
                summary = run(scenario, p, ln, real_time=args.real_time, series=series)
            finally:
                if series is not None:
                    series.close()
        finally:
            ln.close()
    except (zlink.LinkError, OSError, KeyError, ValueError) as e:
        print(f"pfc-mujoco: error: {e}", file=sys.stderr)
        return 2
    summary["plant"] = {
        "engine": "mujoco",
        "version": mujoco.__version__,
        "integrator": args.integrator,
        "timestep_s": float(p.model.opt.timestep),
        "cone": args.cone,
        "impratio": args.impratio,
        "noslip_iterations": args.noslip,
        "contact": args.contact,
        "solimp": list(settings.solimp),
        "solref_first_pair": p.model.pair_solref[0].tolist() if p.model.npair else None,
        "sphere_radius_m": mplant.SPHERE_RADIUS,
    }
    text = json.dumps(summary, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    return 0 if summary["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
