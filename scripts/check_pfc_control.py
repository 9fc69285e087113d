#!/usr/bin/env python3
"""Checks `pfc control` against the rigid-contact dynamics rebuilt with Pinocchio, to 1e-8.

    python3 scripts/check_pfc_control.py [--robot coman23|URDF] [--stack STACK.json]
        [--states STATES.json | --random N] [--seed S] [--variants] [--tol 1e-8]

Runs

    $PFC_BIN control --robot ROBOT --config STACK.json --input STATES.json

(PFC_BIN defaults to target/release/pfc, else /var/tmp/pfc-target/release/pfc), reads its JSON
from stdout ({"nq", "nv", "joint_names", "results": [{"tau", "qdd", "f_f_star", "f_s", "rows",
"constraint_damping", "clipped", ...}]}), and for every step rebuilds, with Pinocchio alone:

- M (crba) and h (nonLinearEffects) at the state's (q, v);
- J_c, one row per entry of "rows": the contact point is the model frame "frame" displaced by
  "offset" (in that frame's axes); with J_f the frame's 6 x nv Jacobian in LOCAL_WORLD_ALIGNED
  and r = R_f offset, the point's linear rows are J_lin - [r]x J_ang; a "force" row is
  direction . (J_lin - [r]x J_ang), a "moment" row direction . J_ang;
- J_c_dot q_dot, the classical acceleration at q_ddot = 0 (getFrameClassicalAcceleration, in
  LOCAL_WORLD_ALIGNED) moved to the point: a_p = a_f + alpha x r + omega x (omega x r)
  (cross-checked against an operational frame added at the point);

then solves the rigid-contact dynamics (K_d = "constraint_damping")

    [M  -J_c^T] [q_ddot]   [S^T tau - h                  ]
    [J_c    0 ] [f     ] = [-J_c_dot q_dot - K_d J_c q_dot]

and checks f = f_f* on the force-controlled rows and q_ddot = q_ddot_1 ("qdd"), and the
supporting rows' f against the predicted f_s. Errors are |pfc - kkt| / max(1, |kkt|). Torque
limits are lifted (settings "clip_to_effort_limits": false, no "max_torque") so that every step
is checked: this checks the law, not the limits; --keep-limits runs the stacks as given, and then
steps whose torques were clipped are skipped with a warning. Exits 1 on any mismatch (or if no
step could be checked), 2 if pfc fails to run.

--random N draws N states near standing (base 0.51 m up, tilted by up to 0.1 rad, joints uniform
in +/-0.4 rad, v normal with sigma 0.3) instead of reading --states. --variants also runs, on
random states, stacks derived from the first: the paper's switch configuration (two feet, the
right foot's 3 force rows controlled), a hand contact at an offset point with tilted row
directions, the Righetti baseline (mode "righetti"), and K_d = 0.

Our q/v conventions are Pinocchio's for robots without continuous joints (q = [p, quaternion
x y z w, joints], v with the base twist in the base frame); a URDF with continuous joints is
refused (pfc takes one angle per continuous joint, Pinocchio a cos/sin pair).
"""

import argparse
import copy
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMAN23 = os.path.join(ROOT, "dynamics", "models", "coman23.urdf")
DEFAULT_STACK = os.path.join(ROOT, "examples", "stacks", "two_feet_hand.json")
DEFAULT_STATES = os.path.join(ROOT, "examples", "control_states.json")


def pfc_bin():
    if os.environ.get("PFC_BIN"):
        return os.environ["PFC_BIN"]
    local = os.path.join(ROOT, "target", "release", "pfc")
    return local if os.path.exists(local) else "/var/tmp/pfc-target/release/pfc"


def load_model(robot):
    path = COMAN23 if robot == "coman23" else robot
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    if model.nq != model.nv + 1:
        sys.exit(f"{path}: has continuous joints (nq = {model.nq}, nv = {model.nv}); "
                 "pfc's q takes one angle per continuous joint, Pinocchio's a cos/sin pair")
    return model


def frame_id(model, name):
    for kind in (pin.FrameType.BODY, pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT,
                 pin.FrameType.OP_FRAME):
        if model.existFrame(name, kind):
            return model.getFrameId(name, kind)
    raise KeyError(f"Pinocchio's model has no frame '{name}'")


def skew(r):
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def random_states(model, n, rng):
    states = []
    for _ in range(n):
        q = pin.neutral(model)
        q[:3] = [0.01 * rng.normal(), 0.01 * rng.normal(), 0.51]
        rot = pin.rpy.rpyToMatrix(*(0.1 * rng.uniform(-1, 1, 3)))
        q[3:7] = pin.Quaternion(rot).coeffs()  # x y z w
        q[7:] = rng.uniform(-0.4, 0.4, model.nq - 7)
        v = 0.3 * rng.normal(size=model.nv)
        states.append({"q": q.tolist(), "v": v.tolist()})
    return {"states": states}


def variants(stack):
    """Stacks derived from `stack` (see the module doc)."""
    base = {k: v for k, v in stack.items() if k != "contacts"}
    settings = stack.get("settings", {})
    out = []
    switch = copy.deepcopy(base)
    switch["contacts"] = [
        {"name": "l_foot", "frame": "l_sole", "kind": "surface"},
        {"name": "r_foot", "frame": "r_sole", "kind": "surface",
         "force_control": [{"row": 0, "target": 2.0}, {"row": 1, "target": -1.0},
                           {"row": 2, "target": 100.0}]},
    ]
    out.append(("switch: right foot 3 force rows", switch))
    offset = copy.deepcopy(stack)
    c, s = np.cos(0.3), np.sin(0.3)
    offset["contacts"] = [x for x in offset["contacts"] if x["name"] != "r_hand"] + [
        {"name": "r_hand", "frame": {"link": "r_hand", "offset": [0.02, -0.015, -0.03]},
         "kind": "point", "directions": [[0.0, c, s], [1.0, 0.0, 0.0], [0.0, -s, c]],
         "force_control": [{"row": 0, "target": 20.0}, {"row": 1, "target": 1.5}]},
        {"name": "l_elbow", "frame": {"link": "l_hand", "offset": [0.0, 0.01, 0.12]},
         "kind": "point", "normal": [0.0, -1.0, 0.2],
         "force_control": [{"row": 0, "target": 8.0}]},
    ]
    out.append(("offset contacts with tilted directions", offset))
    righetti = copy.deepcopy(stack)
    righetti["settings"] = dict(settings, mode="righetti")
    out.append(("righetti baseline", righetti))
    undamped = copy.deepcopy(stack)
    undamped["settings"] = dict(settings, constraint_damping=0.0)
    out.append(("K_d = 0", undamped))
    return out


def run_pfc(robot, stack, states, workdir, tag):
    stack_path = os.path.join(workdir, f"stack-{tag}.json")
    states_path = os.path.join(workdir, f"states-{tag}.json")
    with open(stack_path, "w") as f:
        json.dump(stack, f)
    with open(states_path, "w") as f:
        json.dump(states, f)
    cmd = [pfc_bin(), "control", "--robot", robot, "--config", stack_path, "--input", states_path]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        print(f"pfc failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr}", file=sys.stderr)
        sys.exit(2)
    return json.loads(proc.stdout)


class Worst:
    def __init__(self):
        self.values = {}

    def add(self, key, err, where):
        if key not in self.values or err > self.values[key][0]:
            self.values[key] = (err, where)


def check(model, doc, states, tol, label, worst):
    """Returns (steps checked, steps skipped, problems)."""
    data = model.createData()
    nv, n = model.nv, model.nv - 6
    problems = []
    if doc["nq"] != model.nq or doc["nv"] != nv:
        return 0, 0, [f"{label}: nq/nv {doc['nq']}/{doc['nv']} vs Pinocchio {model.nq}/{nv}"]
    if doc["joint_names"] != list(model.names[2:]):
        return 0, 0, [f"{label}: joint order differs from Pinocchio's"]
    checked = skipped = 0
    for k, (res, st) in enumerate(zip(doc["results"], states["states"])):
        where = f"{label}, state {k}"
        if res["clipped"]:
            print(f"warning: {where}: {res['clipped']} torques clipped, not checked")
            skipped += 1
            continue
        q, v = np.array(st["q"]), np.array(st["v"])
        tau, qdd1 = np.array(res["tau"]), np.array(res["qdd"])
        rows = res["rows"]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, v, np.zeros(nv))
        pin.updateFramePlacements(model, data)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        kc = len(rows)
        J = np.zeros((kc, nv))
        drift = np.zeros(kc)
        for r, row in enumerate(rows):
            fid = frame_id(model, row["frame"])
            Jf = pin.getFrameJacobian(model, data, fid, lwa)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, lwa)
            vel = pin.getFrameVelocity(model, data, fid, lwa)
            R = data.oMf[fid].rotation
            off = R @ np.array(row["offset"])
            J_lin = Jf[:3] - skew(off) @ Jf[3:]
            a_lin = acc.linear + np.cross(acc.angular, off) + np.cross(vel.angular, np.cross(vel.angular, off))
            d = np.array(row["direction"])
            if row["kind"] == "force":
                J[r], drift[r] = d @ J_lin, d @ a_lin
            else:
                J[r], drift[r] = d @ Jf[3:], d @ acc.angular
        kd = res["constraint_damping"]
        kkt = np.zeros((nv + kc, nv + kc))
        kkt[:nv, :nv] = M
        kkt[:nv, nv:] = -J.T
        kkt[nv:, :nv] = J
        rhs = np.concatenate([np.concatenate([np.zeros(6), tau]) - h, -drift - kd * (J @ v)])
        if np.linalg.matrix_rank(J) < kc:
            problems.append(f"{where}: J_c ({kc} rows) is rank-deficient; f is not unique")
            continue
        sol = np.linalg.solve(kkt, rhs)
        qdd, f = sol[:nv], sol[nv:]
        scale = lambda ref: np.maximum(1.0, np.abs(ref))  # noqa: E731
        e_qdd = np.max(np.abs(qdd - qdd1) / scale(qdd))
        worst.add("qdd", e_qdd, where)
        ff = [r for r, row in enumerate(rows) if row["mode"] == "force_controlled"]
        fs = [r for r, row in enumerate(rows) if row["mode"] == "supporting"]
        f_star = np.array(res["f_f_star"])
        if len(f_star) != len(ff) or len(res["f_s"]) != len(fs):
            problems.append(f"{where}: f_f_star/f_s lengths do not match the row modes")
            continue
        if not np.allclose([rows[r]["force"] for r in ff], f_star, rtol=0, atol=0) or \
                not np.allclose([rows[r]["force"] for r in fs], res["f_s"], rtol=0, atol=0):
            problems.append(f"{where}: rows[].force disagrees with f_f_star/f_s")
        e_ff = np.max(np.abs(f[ff] - f_star) / scale(f[ff])) if ff else 0.0
        e_fs = np.max(np.abs(f[fs] - np.array(res["f_s"])) / scale(f[fs])) if fs else 0.0
        worst.add("f_f", e_ff, where)
        worst.add("f_s", e_fs, where)
        if e_qdd > tol:
            problems.append(f"{where}: q_ddot differs from q_ddot_1 by {e_qdd:.3e}")
        if e_ff > tol:
            problems.append(f"{where}: f_f differs from f_f* by {e_ff:.3e}")
        if e_fs > tol:
            problems.append(f"{where}: predicted f_s differs from the KKT's by {e_fs:.3e}")
        checked += 1
    return checked, skipped, problems


def check_offset_formula(model, docs_states):
    """The point's J and J_dot q_dot by the formula against an operational frame at the point."""
    worst = 0.0
    for doc, states in docs_states:
        for res, st in zip(doc["results"], states["states"]):
            for row in res["rows"]:
                if not any(row["offset"]):
                    continue
                m = model.copy()
                fid = frame_id(m, row["frame"])
                parent = m.frames[fid]
                placement = parent.placement * pin.SE3(np.eye(3), np.array(row["offset"]))
                new = m.addFrame(pin.Frame("check_point", parent.parentJoint, fid, placement,
                                           pin.FrameType.OP_FRAME))
                dm = m.createData()
                q, v = np.array(st["q"]), np.array(st["v"])
                pin.computeJointJacobians(m, dm, q)
                pin.forwardKinematics(m, dm, q, v, np.zeros(m.nv))
                pin.updateFramePlacements(m, dm)
                lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                Jp = pin.getFrameJacobian(m, dm, new, lwa)[:3]
                ap = pin.getFrameClassicalAcceleration(m, dm, new, lwa).linear
                Jf = pin.getFrameJacobian(m, dm, fid, lwa)
                acc = pin.getFrameClassicalAcceleration(m, dm, fid, lwa)
                w = pin.getFrameVelocity(m, dm, fid, lwa).angular
                off = dm.oMf[fid].rotation @ np.array(row["offset"])
                J_lin = Jf[:3] - skew(off) @ Jf[3:]
                a_lin = acc.linear + np.cross(acc.angular, off) + np.cross(w, np.cross(w, off))
                worst = max(worst, np.max(np.abs(J_lin - Jp)), np.max(np.abs(a_lin - ap)))
            break  # one state per document is enough
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="coman23")
    ap.add_argument("--stack", default=DEFAULT_STACK)
    ap.add_argument("--states", default=None, help=f"default: {os.path.relpath(DEFAULT_STATES, ROOT)}")
    ap.add_argument("--random", type=int, default=0, metavar="N")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variants", action="store_true")
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--keep-limits", action="store_true",
                    help="keep the stack's torque limits (clipped steps are skipped)")
    args = ap.parse_args()

    model = load_model(args.robot)
    rng = np.random.default_rng(args.seed)
    with open(args.stack) as f:
        stack = json.load(f)
    if args.random:
        states = random_states(model, args.random, rng)
        label = f"{os.path.basename(args.stack)}, {args.random} random states"
    else:
        path = args.states or DEFAULT_STATES
        with open(path) as f:
            states = json.load(f)
        label = f"{os.path.basename(args.stack)} on {os.path.basename(path)}"
    runs = [(label, stack, states)]
    if args.variants:
        vstates = random_states(model, max(args.random, 5), rng)
        runs += [(name, s, vstates) for name, s in variants(stack)]

    if not args.keep_limits:
        for _, s, _ in runs:
            settings = s.setdefault("settings", {})
            settings["clip_to_effort_limits"] = False
            settings.pop("max_torque", None)
    worst = Worst()
    problems, checked, skipped, docs = [], 0, 0, []
    with tempfile.TemporaryDirectory(prefix="check-pfc-control-") as tmp:
        for i, (name, s, st) in enumerate(runs):
            doc = run_pfc(args.robot, s, st, tmp, i)
            docs.append((doc, st))
            c, sk, p = check(model, doc, st, args.tol, name, worst)
            print(f"{name}: {c} steps checked, {sk} skipped, "
                  f"{sum(len(r['rows']) for r in doc['results'])} contact rows")
            checked, skipped, problems = checked + c, skipped + sk, problems + p
    offset_err = check_offset_formula(model, docs)
    print(f"offset formula vs an operational frame at the point: {offset_err:.2e}")
    if offset_err > 1e-10:
        problems.append(f"the offset formula disagrees with Pinocchio's own frame by {offset_err:.2e}")
    for key, what in [("f_f", "|f_f - f_f*| (force-controlled rows)"),
                      ("qdd", "|q_ddot - q_ddot_1|"),
                      ("f_s", "|f_s(KKT) - predicted f_s| (supporting rows)")]:
        if key in worst.values:
            err, where = worst.values[key]
            print(f"worst {what}: {err:.3e}  ({where})")
    if checked == 0:
        problems.append("no step could be checked")
    if problems:
        print(f"MISMATCH ({len(problems)}):")
        for p in problems[:20]:
            print("  " + p)
        sys.exit(1)
    print(f"OK: {checked} steps within {args.tol:g}")


if __name__ == "__main__":
    main()
