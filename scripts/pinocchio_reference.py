#!/usr/bin/env python3
"""Reference values from Pinocchio for the Rust `dynamics` tests.

Run from anywhere (paths are relative to the repository root):

    python3 scripts/pinocchio_reference.py            # writes the three fixtures
    python3 scripts/pinocchio_reference.py --check    # only runs the self-checks

Needs `pin` from PyPI (Pinocchio 4.1 was used: `pip install pin`). Writes, into
`dynamics/tests/fixtures/`:

- `coman23.json`    for `dynamics/models/coman23.urdf` (pfc's built-in humanoid),
- `all_joints.json` for `dynamics/tests/models/all_joints.urdf` (every joint type),
- `coman_iit.json`  for `../shared/robots/coman/coman_no_forearms.urdf` (IIT's CoMan; skipped with
  a warning when that file is absent; only the values are committed, never that URDF).

Each model is loaded with `pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())`, gravity
[0, 0, -9.81], and evaluated at N_STATES random states drawn with `numpy.random.default_rng(seed)`:
joint positions uniform in +/-1.5 rad (prismatic +/-0.3 m), base position uniform in [-1, 1]^3,
base orientation a random unit quaternion, v and a standard normal (base included), tau standard
normal x 10 (length nv, base forces included, as ABA takes them).

Conventions of the fixtures (pfc's, which are Pinocchio's except for continuous joints):
- q = [base position (3), base quaternion x y z w (4), joint positions], v = [base linear velocity
  (3), base angular velocity (3), both in the base's LOCAL frame, joint rates].
- Joint order is Pinocchio's `model.names[2:]`: a depth-first pre-order walk of the URDF tree from
  the root link, visiting the children of each link in increasing byte order of the NAME OF THE
  JOINT leading to them (urdfdom keeps joints in a std::map keyed by name); fixed joints are
  walked through (their child links merged into the parent body) but do not appear in the list.
- A continuous joint takes ONE angle in our q (nq 1, nv 1), while Pinocchio's takes (cos, sin):
  `to_pin_q` / `from_pin_q` convert, and the fixtures store OUR q. `difference` of a continuous
  joint is Pinocchio's, i.e. the angle difference wrapped to (-pi, pi] (never reached here since
  both angles are within +/-1.5 rad).
- Spatial vectors are [linear, angular]; 6 x nv Jacobians have the linear rows first; rotation
  matrices are lists of rows. "jacobian" is LOCAL_WORLD_ALIGNED, "jacobian_local" LOCAL,
  "jacobian_world" WORLD (these two only for the frames listed in "frames_all_jacobians": all of
  them except in all_joints.json, whose 36 frames would otherwise make a 7 MB file).
  "velocity_local" is getFrameVelocity(LOCAL) [linear, angular]. "classical_acceleration" is the linear part of
  getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED) at a = 0 (i.e. J_dot q_dot of the frame
  origin), "classical_acceleration_full" the same at the state's a. "com_drift" is the COM
  acceleration at a = 0 (J_com_dot q_dot). "mass_matrix" is pin.crba, symmetrised.
- "integrate" is our-convention q of pin.integrate(q, 0.1 v); "difference" is
  pin.difference(q, q2) for the stored second configuration "q2".

The script checks itself before writing: the continuous-joint conversion (neutral configuration,
round trip, integration, and the Jacobian column of a continuous joint against a finite difference
of the frame position in OUR angle), and consistency between algorithms (rnea = M a + h,
M aba + h = tau, g = rnea(q, 0, 0)). `scripts/check_pfc_dynamics.py` imports this module.
"""

import argparse
import json
import os
import sys

import numpy as np
import pinocchio as pin

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join("dynamics", "tests", "fixtures")
GRAVITY = [0.0, 0.0, -9.81]
N_STATES = 50
DT_INTEGRATE = 0.1

# name: (URDF path relative to the repository root, frames checked (None: every frame except
# universe), frames that also get "jacobian_local" and "jacobian_world" (None: all of them; a
# subset for all_joints keeps its fixture under 4 MB), seed)
ROBOTS = {
    "coman23": (
        "dynamics/models/coman23.urdf",
        ["l_sole", "r_sole", "r_sole_front_left", "l_hand", "r_hand", "WaistYaw", "RKneeSag", "pelvis"],
        None,
        23,
    ),
    "all_joints": (
        "dynamics/tests/models/all_joints.urdf",
        None,
        ["base", "z_spine", "head_camera", "wrist_frame", "hip_cross", "knee_housing", "toe_tip"],
        11,
    ),
    "coman_iit": (
        "../shared/robots/coman/coman_no_forearms.urdf",
        ["l_sole", "r_sole", "l_foot_upper_right_link", "RElbj", "base_link", "torso"],
        None,
        2013,
    ),
}

# Pinocchio joint short names of the continuous ("unbounded") revolute joints: nq 2, nv 1.
_UNBOUNDED = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


class Robot:
    """A Pinocchio model with a free-flyer root, and the map between our q and Pinocchio's."""

    def __init__(self, urdf_path):
        self.model = pin.buildModelFromUrdf(urdf_path, pin.JointModelFreeFlyer())
        grav = self.model.gravity
        grav.linear = np.array(GRAVITY)
        grav.angular = np.zeros(3)
        self.model.gravity = grav
        assert np.array_equal(self.model.gravity.linear, GRAVITY)
        self.data = self.model.createData()
        m = self.model
        assert m.names[1] == "root_joint" and m.joints[1].shortname() == "JointModelFreeFlyer"
        self.joint_names = list(m.names[2:])
        self.nv = m.nv
        # (our idx_q, pin idx_q, kind) for every joint after the free-flyer
        self.slots = []
        iq = 7
        for j in m.joints[2:]:
            kind = j.shortname()
            assert j.nv == 1, f"unsupported joint {kind}"
            if kind in _UNBOUNDED:
                assert j.nq == 2
                self.slots.append((iq, j.idx_q, "continuous"))
            else:
                assert j.nq == 1, kind
                self.slots.append((iq, j.idx_q, "prismatic" if kind in _PRISMATIC else "revolute"))
            iq += 1
        self.nq = iq  # our nq
        assert self.nq == m.nq - sum(1 for s in self.slots if s[2] == "continuous")

    def to_pin_q(self, q):
        q = np.asarray(q, float)
        qp = np.zeros(self.model.nq)
        qp[:7] = q[:7]
        for iq, ip, kind in self.slots:
            if kind == "continuous":
                qp[ip], qp[ip + 1] = np.cos(q[iq]), np.sin(q[iq])
            else:
                qp[ip] = q[iq]
        return qp

    def from_pin_q(self, qp, near=None):
        """Our q from Pinocchio's; continuous angles unwrapped to be nearest to `near` if given."""
        q = np.zeros(self.nq)
        q[:7] = qp[:7]
        for iq, ip, kind in self.slots:
            if kind == "continuous":
                th = np.arctan2(qp[ip + 1], qp[ip])
                if near is not None:
                    th += 2 * np.pi * np.round((near[iq] - th) / (2 * np.pi))
                q[iq] = th
            else:
                q[iq] = qp[ip]
        return q

    def random_q(self, rng):
        q = np.zeros(self.nq)
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        quat = rng.standard_normal(4)
        q[3:7] = quat / np.linalg.norm(quat)
        for iq, _, kind in self.slots:
            q[iq] = rng.uniform(-0.3, 0.3) if kind == "prismatic" else rng.uniform(-1.5, 1.5)
        return q

    def frame_names(self):
        return [f.name for f in self.model.frames if f.name != "universe"]

    def frame_id(self, name):
        assert self.model.existFrame(name), f"no frame {name}"
        fid = self.model.getFrameId(name)
        assert sum(1 for f in self.model.frames if f.name == name) == 1, f"ambiguous frame {name}"
        return fid


def random_states(robot, n, seed):
    """n states {"q", "v", "a", "tau", "q2"} in our convention, from default_rng(seed)."""
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(n):
        q = robot.random_q(rng)
        v = rng.standard_normal(robot.nv)
        a = rng.standard_normal(robot.nv)
        tau = 10.0 * rng.standard_normal(robot.nv)
        q2 = robot.random_q(rng)
        states.append({"q": q, "v": v, "a": a, "tau": tau, "q2": q2})
    return states


def _rows(mat):
    return [list(map(float, r)) for r in np.asarray(mat)]


def _vec(x):
    return list(map(float, np.asarray(x).ravel()))


def reference(robot, state, frames, full=True, frames_all_jacobians=None):
    """Pinocchio's values for one state (our convention in, our convention out).

    full=False gives only the fields of `pfc dynamics`' output."""
    if frames_all_jacobians is None:
        frames_all_jacobians = frames
    m, d = robot.model, robot.data
    q, v, a, tau = (np.asarray(state[k], float) for k in ("q", "v", "a", "tau"))
    qp = robot.to_pin_q(q)
    z = np.zeros(m.nv)
    out = {}
    out["rnea"] = _vec(pin.rnea(m, d, qp, v, a))
    out["h"] = _vec(pin.nonLinearEffects(m, d, qp, v))
    out["g"] = _vec(pin.computeGeneralizedGravity(m, d, qp))
    M = pin.crba(m, d, qp).copy()
    M = np.triu(M) + np.triu(M, 1).T
    out["mass_matrix"] = _rows(M)
    out["aba"] = _vec(pin.aba(m, d, qp, v, tau))
    out["com"] = _vec(pin.centerOfMass(m, d, qp))
    pin.centerOfMass(m, d, qp, v)
    out["com_velocity"] = _vec(d.vcom[0])
    out["com_jacobian"] = _rows(pin.jacobianCenterOfMass(m, d, qp))
    pin.centerOfMass(m, d, qp, v, z)
    out["com_drift"] = _vec(d.acom[0])
    if full:
        qi = pin.integrate(m, qp, v * DT_INTEGRATE)
        near = q.copy()
        for iq, _, kind in robot.slots:
            near[iq] = q[iq] + DT_INTEGRATE * v[iq - 1]
        out["integrate"] = _vec(robot.from_pin_q(qi, near=near))
        out["difference"] = _vec(pin.difference(m, qp, robot.to_pin_q(state["q2"])))

    fr = {}
    fids = {name: robot.frame_id(name) for name in frames}
    # placements and Jacobians
    pin.computeJointJacobians(m, d, qp)
    pin.updateFramePlacements(m, d)
    for name, fid in fids.items():
        o = d.oMf[fid]
        e = {"translation": _vec(o.translation), "rotation": _rows(o.rotation)}
        e["jacobian"] = _rows(pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED))
        if full and name in frames_all_jacobians:
            e["jacobian_local"] = _rows(pin.getFrameJacobian(m, d, fid, pin.LOCAL))
            e["jacobian_world"] = _rows(pin.getFrameJacobian(m, d, fid, pin.WORLD))
        fr[name] = e
    # velocities and classical accelerations at a = 0 (J_dot q_dot)
    pin.forwardKinematics(m, d, qp, v, z)
    for name, fid in fids.items():
        if full:
            fr[name]["velocity_local"] = _vec(pin.getFrameVelocity(m, d, fid, pin.LOCAL).vector)
        fr[name]["classical_acceleration"] = _vec(
            pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear)
    if full:
        pin.forwardKinematics(m, d, qp, v, a)
        for name, fid in fids.items():
            fr[name]["classical_acceleration_full"] = _vec(
                pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear)
    out["frames"] = fr
    return out


def self_check(robot, states, frames):
    """Checks the continuous-joint conversion and the consistency between algorithms."""
    m, d = robot.model, robot.data
    # neutral configuration: every joint angle 0, identity quaternion
    qn = robot.from_pin_q(pin.neutral(m))
    expect = np.zeros(robot.nq)
    expect[6] = 1.0
    assert np.array_equal(qn, expect), qn
    assert np.allclose(robot.to_pin_q(qn), pin.neutral(m), atol=0, rtol=0)
    cont = [s for s in robot.slots if s[2] == "continuous"]
    for st in states[:10]:
        q, v = st["q"], st["v"]
        qp = robot.to_pin_q(q)
        assert np.allclose(robot.from_pin_q(qp), q, atol=1e-15, rtol=0)
        # integration of a continuous joint adds v dt to OUR angle
        qi = robot.from_pin_q(pin.integrate(m, qp, v * DT_INTEGRATE), near=q)
        for iq, _, _ in cont:
            assert abs(qi[iq] - (q[iq] + DT_INTEGRATE * v[iq - 1])) < 1e-12
        # the Jacobian column of each continuous joint is d(frame position)/d(OUR angle)
        pin.computeJointJacobians(m, d, qp)
        pin.updateFramePlacements(m, d)
        for name in frames:
            fid = robot.frame_id(name)
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            for iq, _, _ in cont:
                iv = iq - 1
                eps = 1e-6
                pos = []
                for sgn in (1, -1):
                    qe = q.copy()
                    qe[iq] += sgn * eps
                    pin.framesForwardKinematics(m, d, robot.to_pin_q(qe))
                    pos.append(d.oMf[fid].translation.copy())
                fd = (pos[0] - pos[1]) / (2 * eps)
                assert np.allclose(fd, J[:3, iv], atol=1e-8), (name, fd, J[:3, iv])
            pin.computeJointJacobians(m, d, qp)
            pin.updateFramePlacements(m, d)
        # algorithms agree with each other
        a, tau = st["a"], st["tau"]
        M = pin.crba(m, d, qp).copy()
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(m, d, qp, v).copy()
        assert np.allclose(pin.rnea(m, d, qp, v, a), M @ a + h, atol=1e-9, rtol=1e-9)
        assert np.allclose(M @ pin.aba(m, d, qp, v, tau) + h, tau, atol=1e-8, rtol=1e-9)
        z = np.zeros(m.nv)
        assert np.allclose(pin.computeGeneralizedGravity(m, d, qp), pin.rnea(m, d, qp, z, z), atol=1e-12)
    # continuous joints take one coordinate in our q
    assert robot.nq == 7 + len(robot.joint_names)


def fixture(name, n_states=N_STATES):
    urdf_rel, frames, frames_all_jac, seed = ROBOTS[name]
    path = os.path.normpath(os.path.join(REPO, urdf_rel))
    if not os.path.exists(path):
        return None
    robot = Robot(path)
    if frames is None:
        frames = robot.frame_names()
    if frames_all_jac is None:
        frames_all_jac = frames
    states = random_states(robot, n_states, seed)
    self_check(robot, states, frames)
    out_states = []
    for st in states:
        entry = {k: _vec(st[k]) for k in ("q", "v", "a", "tau")}
        entry.update(reference(robot, st, frames, full=True, frames_all_jacobians=frames_all_jac))
        entry["q2"] = _vec(st["q2"])
        out_states.append(entry)
    return {
        "generator": "scripts/pinocchio_reference.py",
        "pinocchio_version": pin.__version__,
        "robot": name,
        "urdf": urdf_rel,
        "seed": seed,
        "nq": robot.nq,
        "nv": robot.nv,
        "gravity": GRAVITY,
        "joint_names": robot.joint_names,
        "frames": frames,
        "frames_all_jacobians": frames_all_jac,
        "total_mass": float(sum(i.mass for i in robot.model.inertias)),
        "states": out_states,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="only run the self-checks, write nothing")
    ap.add_argument("--robots", default=",".join(ROBOTS), help="comma-separated subset of " + ",".join(ROBOTS))
    args = ap.parse_args()
    for name in args.robots.split(","):
        fx = fixture(name, n_states=10 if args.check else N_STATES)
        if fx is None:
            print(f"warning: {ROBOTS[name][0]} not found, {name} skipped", file=sys.stderr)
            continue
        print(f"{name}: nq {fx['nq']} nv {fx['nv']} mass {fx['total_mass']:.4f} kg, "
              f"{len(fx['frames'])} frames, joints {' '.join(fx['joint_names'])}")
        if args.check:
            continue
        out = os.path.join(REPO, FIXTURES, name + ".json")
        os.makedirs(os.path.dirname(out), exist_ok=True)
        with open(out, "w") as fh:
            json.dump(fx, fh, separators=(",", ":"))
            fh.write("\n")
        print(f"  wrote {os.path.relpath(out, REPO)} ({os.path.getsize(out) / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
