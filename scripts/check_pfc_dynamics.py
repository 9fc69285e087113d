#!/usr/bin/env python3
"""Checks `pfc dynamics` against Pinocchio on any URDF (free-flyer root), to 1e-9.

    python3 scripts/check_pfc_dynamics.py URDF [--states N] [--frames a,b] [--seed S] [--dry-run]

Draws N random states (as scripts/pinocchio_reference.py does: joints uniform in +/-1.5 rad,
prismatic +/-0.3 m, random base pose, v and a standard normal, tau 10 x standard normal), writes
them as `{"states": [{"q", "v", "a", "tau"}]}` in pfc's convention (q = [p, quaternion x y z w,
joints], one angle per continuous joint; v with the base twist in the base's local frame; joints
in Pinocchio's order), runs

    $PFC_BIN dynamics --robot URDF --input STATES.json --frames a,b

(PFC_BIN defaults to target/release/pfc), reads its JSON from stdout:

    {"nq", "nv", "joint_names", "frames",
     "results": [{"rnea", "h", "g", "mass_matrix", "aba", "com", "com_jacobian", "com_drift",
                  "frames": {name: {"translation", "rotation", "jacobian", "classical_acceleration"}}}]}

(same meanings as in dynamics/tests/fixtures/README.md: "jacobian" LOCAL_WORLD_ALIGNED 6 x nv with
the linear rows first, "classical_acceleration" the linear classical acceleration at a = 0, i.e.
J_dot q_dot), and compares every number with Pinocchio's: |pfc - pin| <= tol * max(1, |pin|)
(relative, absolute below 1). Prints a report; exits 1 on any mismatch, 2 if pfc fails to run.

--dry-run only draws the states and computes Pinocchio's reference (no pfc needed), writing both
into --out-dir (default: a fresh temporary directory) and printing the command it would run.

Frames: --frames, or by default the root link and up to 6 link frames whose names contain "sole",
"hand" or "wrist" (shortest names first).

A public humanoid to try besides the repository's models (`pip install example-robot-data`, 6.0.0
checked; Pinocchio 4.1 loads them with a free-flyer):
  SITE=$(python3 -c 'import site; print(site.getsitepackages()[0])')/cmeel.prefix/share/example-robot-data/robots
  $SITE/talos_data/robots/talos_reduced.urdf     32 joints, 90.3 kg, frames left_sole_link, right_sole_link
  $SITE/icub_description/robots/icub_reduced.urdf  29 joints (11 unaligned axes), frames l_sole, r_sole
  $SITE/romeo_description/urdf/romeo_small.urdf  31 joints, frames l_sole, r_sole
e.g. python3 scripts/check_pfc_dynamics.py $SITE/talos_data/robots/talos_reduced.urdf \\
         --frames left_sole_link,right_sole_link
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pinocchio_reference as ref  # noqa: E402

FIELDS = ["rnea", "h", "g", "mass_matrix", "aba", "com", "com_jacobian", "com_drift"]
FRAME_FIELDS = ["translation", "rotation", "jacobian", "classical_acceleration"]


def default_frames(robot):
    names = robot.frame_names()
    picked = [n for n in names if any(k in n for k in ("sole", "hand", "wrist"))]
    # prefer frames of links (BODY) over the fixed joints leading to them
    bodies = {f.name for f in robot.model.frames if f.type == ref.pin.FrameType.BODY}
    picked = sorted((n for n in picked if n in bodies), key=len)[:6] or [n for n in names if n in bodies][-3:]
    root = robot.model.frames[robot.model.getFrameId("root_joint") + 1].name  # root link's BODY frame
    return [root] + [n for n in picked if n != root]


class Report:
    def __init__(self, tol):
        self.tol = tol
        self.worst = {}  # field -> (largest scaled error, its state index)
        self.ratio = {}  # field -> (largest scaled error / what it may reach, its allowance)
        self.problems = []

    def compare(self, field, state, got, want, allowed=None):
        """Records the scaled error of `got` against `want`; it may reach `allowed` (default
        the tolerance)."""
        allowed = self.tol if allowed is None else allowed
        want = np.asarray(want, float)
        try:
            got = np.asarray(got, float)
        except (TypeError, ValueError):
            self.problems.append(f"state {state}: {field} is not numeric")
            return
        if got.shape != want.shape:
            self.problems.append(f"state {state}: {field} has shape {got.shape}, expected {want.shape}")
            return
        err = float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)), initial=0.0))
        if not np.all(np.isfinite(got)):
            err = float("inf")
        if field not in self.worst or err > self.worst[field][0]:
            self.worst[field] = (err, state)
        if field not in self.ratio or err / allowed > self.ratio[field][0]:
            self.ratio[field] = (err / allowed, allowed)

    def failed(self):
        return bool(self.problems) or any(r > 1.0 for r, _ in self.ratio.values())

    def print(self):
        for p in self.problems[:20]:
            print("FAIL", p)
        if len(self.problems) > 20:
            print(f"... and {len(self.problems) - 20} more problems")
        for field, (err, st) in self.worst.items():
            ratio, allowed = self.ratio[field]
            print(f"{'ok  ' if ratio <= 1.0 else 'FAIL'} {field:<45} max scaled error {err:.2e} (state {st})"
                  + (f", at most {ratio:.2f} of its allowance (10·cond(M)·eps, up to {allowed:.1e})"
                     if allowed != self.tol else ""))


def aba_allowance(want, tol):
    """What ABA's forward error may reach: a solve of `M a = tau - h` is exact to its backward
    error (about eps, checked by `aba residual`), and a backward error of eps moves the solution
    by up to cond(M)·eps. Models with tiny link inertias (iCub: cond(M) ~ 1e12) make that far
    larger than the tolerance, for Pinocchio's ABA as for pfc's; the allowance is
    max(tol, 10·cond(M)·eps), with Pinocchio's M."""
    m = np.asarray(want["mass_matrix"], float)
    return max(tol, 10.0 * np.linalg.cond(m) * np.finfo(float).eps)


def aba_residual(want, state, a):
    """The backward error of pfc's ABA with Pinocchio's M and h:
    |M a - (tau - h)|_inf / (|M|_inf |a|_inf + |tau - h|_inf)."""
    m = np.asarray(want["mass_matrix"], float)
    b = np.asarray(state["tau"], float) - np.asarray(want["h"], float)
    a = np.asarray(a, float)
    inf = lambda x: np.linalg.norm(x, np.inf)  # noqa: E731
    return [inf(m @ a - b) / (inf(m) * inf(a) + inf(b))]


def check(urdf, n_states=20, frames=None, seed=0, tol=1e-9, out_dir=None, dry_run=False, verbose=True):
    """Runs `pfc dynamics` on `n_states` random states of `urdf` and compares it with Pinocchio.

    Returns a dict: "status" ("pass", "fail", "error" when pfc did not run, "dry-run"), "nq",
    "nv", "frames", "worst" ({field: max scaled error}), "problems", "warnings" (what pfc printed
    as warnings on stderr), "pinocchio" (its version)."""
    log = print if verbose else (lambda *a, **k: None)
    robot = ref.Robot(urdf)
    frames = frames or default_frames(robot)
    for name in frames:
        robot.frame_id(name)
    states = ref.random_states(robot, n_states, seed)
    inputs = {"states": [{k: ref._vec(st[k]) for k in ("q", "v", "a", "tau")} for st in states]}
    want = [ref.reference(robot, st, frames, full=False) for st in states]

    out_dir = out_dir or tempfile.mkdtemp(prefix="pfc_check_")
    os.makedirs(out_dir, exist_ok=True)
    states_path = os.path.join(out_dir, "states.json")
    with open(states_path, "w") as fh:
        json.dump(inputs, fh)
    with open(os.path.join(out_dir, "reference.json"), "w") as fh:
        json.dump({"nq": robot.nq, "nv": robot.nv, "joint_names": robot.joint_names, "frames": frames,
                   "results": want}, fh)

    pfc = os.environ.get("PFC_BIN", "target/release/pfc")
    cmd = [pfc, "dynamics", "--robot", urdf, "--input", states_path, "--frames", ",".join(frames)]
    log(f"{urdf}: nq {robot.nq} nv {robot.nv}, {len(robot.joint_names)} joints, "
        f"{n_states} states, frames {','.join(frames)}")
    log(f"states and Pinocchio reference in {out_dir}")
    out = {"nq": robot.nq, "nv": robot.nv, "frames": frames, "worst": {}, "problems": [],
           "warnings": [], "pinocchio": ref.pin.__version__}
    if dry_run:
        log("dry run; would run: " + " ".join(cmd))
        return {**out, "status": "dry-run"}

    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as e:
        log(f"FAIL cannot run {pfc}: {e}")
        return {**out, "status": "error", "problems": [f"cannot run {pfc}: {e}"]}
    out["warnings"] = [line.split("warning: ", 1)[1] for line in proc.stderr.splitlines() if "warning: " in line]
    if proc.returncode != 0:
        log(f"FAIL {' '.join(cmd)} exited with {proc.returncode}:\n{proc.stderr}")
        return {**out, "status": "error", "problems": [proc.stderr.strip()]}
    try:
        got = json.loads(proc.stdout)
    except json.JSONDecodeError as e:
        log(f"FAIL pfc's output is not JSON: {e}")
        return {**out, "status": "error", "problems": [f"output is not JSON: {e}"]}

    rep = Report(tol)
    for key, value in (("nq", robot.nq), ("nv", robot.nv), ("joint_names", robot.joint_names), ("frames", frames)):
        if got.get(key) != value:
            rep.problems.append(f"{key}: pfc {got.get(key)!r}, Pinocchio {value!r}")
    results = got.get("results", [])
    if len(results) != len(want):
        rep.problems.append(f"{len(results)} results for {len(want)} states")
    for i, (g, w) in enumerate(zip(results, want)):
        for field in FIELDS:
            if field not in g:
                rep.problems.append(f"state {i}: {field} missing")
                continue
            rep.compare(field, i, g[field], w[field], aba_allowance(w, tol) if field == "aba" else None)
        if "aba" in g:
            rep.compare("aba residual", i, aba_residual(w, inputs["states"][i], g["aba"]), [0.0], 1e-14)
        for name in frames:
            gf = g.get("frames", {}).get(name)
            if gf is None:
                rep.problems.append(f"state {i}: frame {name} missing")
                continue
            for field in FRAME_FIELDS:
                if field not in gf:
                    rep.problems.append(f"state {i}: frame {name}: {field} missing")
                    continue
                rep.compare(f"frames.{name}.{field}", i, gf[field], w["frames"][name][field])
    if verbose:
        rep.print()
    out["worst"] = {field: err for field, (err, _) in rep.worst.items()}
    out["of_allowance"] = {field: r for field, (r, a) in rep.ratio.items() if a != tol}
    out["problems"] = rep.problems
    if rep.failed():
        log(f"FAIL: pfc dynamics differs from Pinocchio {ref.pin.__version__} (tolerance {tol:g})")
        return {**out, "status": "fail"}
    log(f"PASS: pfc dynamics matches Pinocchio {ref.pin.__version__} within {tol:g} on {len(want)} states")
    return {**out, "status": "pass"}


def main():
    ap = argparse.ArgumentParser(description="Check `pfc dynamics` against Pinocchio.")
    ap.add_argument("urdf")
    ap.add_argument("--states", type=int, default=20, help="number of random states (default 20)")
    ap.add_argument("--frames", help="comma-separated frame names (default: soles, hands, root link)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--dry-run", action="store_true", help="only generate the states and Pinocchio's reference")
    ap.add_argument("--out-dir", help="where to write states.json and reference.json (default: a temp dir)")
    args = ap.parse_args()
    frames = args.frames.split(",") if args.frames else None
    result = check(args.urdf, args.states, frames, args.seed, args.tol, args.out_dir, args.dry_run)
    return {"pass": 0, "dry-run": 0, "fail": 1, "error": 2}[result["status"]]


if __name__ == "__main__":
    sys.exit(main())
