#!/usr/bin/env python3
"""Time one TSID control step for a humanoid standing on both feet.

Setup and run (see README.md beside this file):

    python3 -m venv /var/tmp/venv-tsid
    nice -n 19 /var/tmp/venv-tsid/bin/pip install -r scripts/tsid/requirements.txt
    nice -n 10 /var/tmp/venv-tsid/bin/python scripts/tsid/time_tsid.py

Writes scripts/tsid/result.json (--out to change; --steps N, default 5000; --robots to choose).
OMP_NUM_THREADS=1 is set by the script itself before TSID and Pinocchio are imported.

Formulation, the same for every robot (as in TSID's biped demo exercizes/tsid_biped.py, less the
tasks of weight 0 and the swing-foot tasks):
- tsid.RobotWrapper(urdf, package_dirs, pin.JointModelFreeFlyer(), False);
- tsid.InverseDynamicsFormulationAccForce (variables: v_dot (nv) and 2 x 12 corner forces);
- two tsid.Contact6d (C++ tsid::contacts::Contact6d, TSID's "ContactSixd"; 4 corner
  points each, normal +z), added with addRigidContact(contact, w_forceRef = 1e-5), i.e. as hard
  constraints at priority 0 (12 equality rows), friction pyramids and normal-force bounds as
  inequalities; contact gains Kp 10, Kd 2 sqrt(10);
- tsid.TaskComEquality, weight 1, priority 1, mask x y (--com-axes xyz for all three), Kp 10,
  Kd 2 sqrt(10); its reference follows a sinusoid of 2 cm amplitude at 0.5 Hz along y about the
  initial COM, so that the QP does not see the same problem every step;
- tsid.TaskJointPosture over the actuated joints, weight 1e-3, priority 1 (TSID's demos use 1e-4
  for Romeo and 1e-1 for Talos), Kp 10, Kd 2 sqrt(10), reference the initial joint positions;
- tsid.SolverHQuadProgFast (eiquadprog "fast"), resized to the formulation's nVar / nEq / nIn.

Robots:
- "coman23": pfc's dynamics/models/coman23.urdf (nv 29), soles l_sole / r_sole, corners at
  x = +0.13 / -0.07, y = +/-0.05 in the sole frame, mu 0.8, fMin 0, fMax 1000; standing with knees
  bent (HipSag -0.25, KneeSag 0.5, AnkSag -0.25 rad on both legs, soles flat), others 0.
- "coman_iit": IIT's CoMan ../shared/robots/coman/coman_no_forearms.urdf (nv 29), same soles,
  corners and pose as coman23 (the soles and corner frames are the URDF's own). Skipped if absent.
- "romeo", "talos": from the example-robot-data package (romeo_small.urdf nv 37, the size of
  TSID's own Romeo model, and talos_reduced.urdf nv 38, the one of TSID's Talos demos), in the SRDF's "half_sitting", with the sole frames and foot sizes, mu, fMin and fMax of
  TSID's own romeo_conf.py / talos_conf.py. Skipped if example-robot-data is not installed.
For each, the base height is set so that the right sole is at z = 0, and the contact references
are the initial sole placements.

Each step: the COM reference is set (not timed), then the timed part is exactly
    data = formulation.computeProblemData(t, q, v); sol = solver.solve(data);
    tau = formulation.getActuatorForces(sol)
timed with time.perf_counter_ns (Python-binding overhead included), and then, untimed, the state
is integrated with TSID's accelerations at dt = 1 ms (v += dt a; q = pin.integrate(q, dt v)), as
TSID's demos do. The first 200 steps are a warm-up, not counted. The breakdown of the three calls is
timed in a separate pass of the same length. The timed pass is run --repeats times (default 3),
each from a fresh formulation, and the one of lowest median is reported (all medians are kept): the
machine is shared, and preemption only ever adds time. Output per robot: p50, p99, mean, min in microseconds,
QP status failures, and two sanity checks at the last step: the COM tracking error and the
total normal contact force over m g (about 1: the COM acceleration is at most 0.2 m/s^2).
"""

import os

os.environ["OMP_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

warnings.filterwarnings("ignore", message=".*already registered.*")

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
import tsid  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
COMAN23 = os.path.join(REPO, "dynamics", "models", "coman23.urdf")
IIT = os.path.join(os.path.dirname(REPO), "shared", "robots", "coman", "coman_no_forearms.urdf")

DT = 0.001
WARMUP = 200
W_COM, W_POSTURE, W_FORCE_REF = 1.0, 1e-3, 1e-5
KP_CONTACT, KP_COM, KP_POSTURE = 10.0, 10.0, 10.0
COM_AMP, COM_FREQ = 0.02, 0.5


def erd_dir():
    """example-robot-data's robots folder (cmeel wheel), or None."""
    try:
        import cmeel  # noqa: F401
    except ImportError:
        return None
    for p in sys.path:
        d = os.path.join(p, "cmeel.prefix", "share", "example-robot-data", "robots")
        if os.path.isdir(d):
            return d
    return None


def coman_pose(model):
    q = pin.neutral(model)
    for s in "LR":
        for j, a in (("HipSag", -0.25), ("KneeSag", 0.5), ("AnkSag", -0.25)):
            q[model.joints[model.getJointId(s + j)].idx_q] = a
    return q


def robot_configs(names):
    cfgs = {}
    corners = dict(lxp=0.13, lxn=0.07, lyp=0.05, lyn=0.05, lz=0.0)
    if "coman23" in names:
        cfgs["coman23"] = dict(urdf=COMAN23, pkg=[], srdf=None, rf="r_sole", lf="l_sole",
                               mu=0.8, fMin=0.0, fMax=1000.0, **corners)
    if "coman_iit" in names:
        if os.path.exists(IIT):
            cfgs["coman_iit"] = dict(urdf=IIT, pkg=[], srdf=None, rf="r_sole", lf="l_sole",
                                     mu=0.8, fMin=0.0, fMax=1000.0, **corners)
        else:
            print(f"warning: {IIT} absent, coman_iit skipped", file=sys.stderr)
    d = erd_dir()
    if d is None and ({"romeo", "talos"} & set(names)):
        print("warning: example-robot-data not installed, romeo/talos skipped", file=sys.stderr)
    elif d is not None:
        if "romeo" in names:  # TSID exercizes/romeo_conf.py
            cfgs["romeo"] = dict(
                urdf=os.path.join(d, "romeo_description", "urdf", "romeo_small.urdf"), pkg=[d],
                srdf=os.path.join(d, "romeo_description", "srdf", "romeo_small.srdf"),
                rf="RAnkleRoll", lf="LAnkleRoll", mu=0.3, fMin=5.0, fMax=1000.0,
                lxp=0.10, lxn=0.05, lyp=0.05, lyn=0.05, lz=0.07)
        if "talos" in names:  # TSID exercizes/talos_conf.py
            cfgs["talos"] = dict(
                urdf=os.path.join(d, "talos_data", "robots", "talos_reduced.urdf"), pkg=[d],
                srdf=os.path.join(d, "talos_data", "srdf", "talos.srdf"),
                rf="leg_right_sole_fix_joint", lf="leg_left_sole_fix_joint", mu=0.3, fMin=5.0,
                fMax=1000.0, lxp=0.10, lxn=0.10, lyp=0.065, lyn=0.065, lz=0.0)
    return cfgs


def build(cfg, com_axes):
    robot = tsid.RobotWrapper(cfg["urdf"], cfg["pkg"], pin.JointModelFreeFlyer(), False)
    model = robot.model()
    if cfg["srdf"]:
        pin.loadReferenceConfigurations(model, cfg["srdf"], False)
        q = model.referenceConfigurations["half_sitting"].copy()
    else:
        q = coman_pose(model)
    v = np.zeros(robot.nv)
    formulation = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    formulation.computeProblemData(0.0, q, v)
    data = formulation.data()
    rf_id = model.getFrameId(cfg["rf"])
    q[2] -= robot.framePosition(data, rf_id).translation[2] - cfg["lz"]
    formulation.computeProblemData(0.0, q, v)
    data = formulation.data()

    pts = np.ones((3, 4)) * (-cfg["lz"])
    pts[0, :] = [-cfg["lxn"], -cfg["lxn"], cfg["lxp"], cfg["lxp"]]
    pts[1, :] = [-cfg["lyn"], cfg["lyp"], -cfg["lyn"], cfg["lyp"]]
    normal = np.array([0.0, 0.0, 1.0])
    contacts = []
    for name, frame in (("contact_rfoot", cfg["rf"]), ("contact_lfoot", cfg["lf"])):
        c = tsid.Contact6d(name, robot, frame, pts, normal, cfg["mu"], cfg["fMin"], cfg["fMax"])
        c.setKp(KP_CONTACT * np.ones(6))
        c.setKd(2.0 * np.sqrt(KP_CONTACT) * np.ones(6))
        c.setReference(robot.framePosition(data, model.getFrameId(frame)))
        formulation.addRigidContact(c, W_FORCE_REF)
        contacts.append(c)

    com = tsid.TaskComEquality("task-com", robot)
    com.setKp(KP_COM * np.ones(3))
    com.setKd(2.0 * np.sqrt(KP_COM) * np.ones(3))
    mask = np.array([1.0, 1.0, 1.0 if com_axes == "xyz" else 0.0])
    com.setMask(mask)
    formulation.addMotionTask(com, W_COM, 1, 0.0)

    posture = tsid.TaskJointPosture("task-posture", robot)
    posture.setKp(KP_POSTURE * np.ones(robot.na))
    posture.setKd(2.0 * np.sqrt(KP_POSTURE) * np.ones(robot.na))
    formulation.addMotionTask(posture, W_POSTURE, 1, 0.0)
    sp = tsid.TrajectorySample(robot.na)
    sp.value(q[7:].copy())
    sp.derivative(np.zeros(robot.na))
    sp.second_derivative(np.zeros(robot.na))
    posture.setReference(sp)

    solver = tsid.SolverHQuadProgFast("qp solver")
    solver.resize(formulation.nVar, formulation.nEq, formulation.nIn)
    com0 = robot.com(data).copy()
    return dict(robot=robot, model=model, formulation=formulation, solver=solver, com=com,
                posture=posture, contacts=contacts, q=q, v=v, com0=com0, mask=mask)


def com_sample(com0, t):
    w = 2 * np.pi * COM_FREQ
    s = tsid.TrajectorySample(3)
    s.value(com0 + np.array([0.0, COM_AMP * np.sin(w * t), 0.0]))
    s.derivative(np.array([0.0, COM_AMP * w * np.cos(w * t), 0.0]))
    s.second_derivative(np.array([0.0, -COM_AMP * w * w * np.sin(w * t), 0.0]))
    return s


def run(b, steps, breakdown):
    f, solver, model = b["formulation"], b["solver"], b["model"]
    q, v = b["q"].copy(), b["v"].copy()
    pc = time.perf_counter_ns
    n = WARMUP + steps
    total = np.empty(n)
    parts = np.empty((n, 3))
    fails = 0
    t = 0.0
    for k in range(n):
        b["com"].setReference(com_sample(b["com0"], t))
        if breakdown:
            t0 = pc()
            hqp = f.computeProblemData(t, q, v)
            t1 = pc()
            sol = solver.solve(hqp)
            t2 = pc()
            tau = f.getActuatorForces(sol)
            t3 = pc()
            parts[k] = (t1 - t0, t2 - t1, t3 - t2)
            total[k] = t3 - t0
        else:
            t0 = pc()
            hqp = f.computeProblemData(t, q, v)
            sol = solver.solve(hqp)
            tau = f.getActuatorForces(sol)
            total[k] = pc() - t0
        if sol.status != 0:
            fails += 1
        dv = f.getAccelerations(sol)
        v = v + DT * dv
        q = pin.integrate(model, q, DT * v)
        t += DT
    assert tau.shape[0] == b["robot"].na
    com_now = b["robot"].com(f.data())
    com_ref = com_sample(b["com0"], t - DT).value()
    err = float(np.linalg.norm((com_now - com_ref) * b["mask"]))
    # Sanity check of the last solution: total normal contact force / (m g).
    fz = sum(c.getNormalForce(f.getContactForce(c.name, sol)) for c in b["contacts"])
    mass = sum(inert.mass for inert in model.inertias)
    return total[WARMUP:] / 1000.0, parts[WARMUP:] / 1000.0, fails, dict(com_err=err, fz_over_mg=fz / (mass * 9.81))


def stats(us):
    return {"p50": float(np.median(us)), "p99": float(np.percentile(us, 99)),
            "mean": float(np.mean(us)), "min": float(np.min(us))}


def cpu_name():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def version(dist):
    try:
        from importlib.metadata import version as v
        return v(dist)
    except Exception:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--robots", default="coman23,coman_iit,romeo,talos")
    ap.add_argument("--repeats", type=int, default=3, help="timed passes; the one of lowest median is reported")
    ap.add_argument("--com-axes", choices=["xy", "xyz"], default="xy")
    ap.add_argument("--out", default=os.path.join(HERE, "result.json"))
    args = ap.parse_args()
    if args.steps < 2000:
        print("note: fewer than 2000 steps", file=sys.stderr)
    results = []
    for name, cfg in robot_configs(args.robots.split(",")).items():
        passes = []
        fails = 0
        for _ in range(args.repeats):
            b = build(cfg, args.com_axes)
            us_k, _, fails_k, check = run(b, args.steps, breakdown=False)
            passes.append(us_k)
            fails += fails_k
        us = min(passes, key=np.median)
        b = build(cfg, args.com_axes)
        _, parts, fails2, _ = run(b, args.steps, breakdown=True)
        f = b["formulation"]
        r = {
            "robot": name,
            "urdf": cfg["urdf"] if name in ("romeo", "talos") else os.path.relpath(cfg["urdf"], REPO),
            "nq": int(b["robot"].nq), "nv": int(b["robot"].nv), "na": int(b["robot"].na),
            "qp_size": {"nVar": int(f.nVar), "nEq": int(f.nEq), "nIn": int(f.nIn)},
            "contacts": [{"name": c.name, "frame": fr, "type": "Contact6d (4 corner points)",
                          "corners_x": [-cfg["lxn"], cfg["lxp"]], "corners_y": [-cfg["lyn"], cfg["lyp"]],
                          "sole_below_frame": cfg["lz"], "mu": cfg["mu"], "fMin": cfg["fMin"],
                          "fMax": cfg["fMax"], "priority": 0, "w_forceRef": W_FORCE_REF}
                         for c, fr in zip(b["contacts"], (cfg["rf"], cfg["lf"]))],
            "tasks": [
                {"name": "task-com", "type": "TaskComEquality", "axes": args.com_axes, "weight": W_COM,
                 "priority": 1, "kp": KP_COM,
                 "reference": f"initial COM + {COM_AMP} m sin(2 pi {COM_FREQ} Hz t) along y"},
                {"name": "task-posture", "type": "TaskJointPosture", "dim": int(b["robot"].na),
                 "weight": W_POSTURE, "priority": 1, "kp": KP_POSTURE, "reference": "initial joints"},
            ],
            "solver": "SolverHQuadProgFast",
            "steps": args.steps, "warmup": WARMUP, "dt_s": DT,
            "repeats": args.repeats,
            "us_step": stats(us),
            "us_step_p50_all_repeats": [float(np.median(x)) for x in passes],
            "us_breakdown_p50": {"computeProblemData": float(np.median(parts[:, 0])),
                                 "solve": float(np.median(parts[:, 1])),
                                 "getActuatorForces": float(np.median(parts[:, 2]))},
            "us_step_in_breakdown_pass_p50": float(np.median(parts.sum(axis=1))),
            "qp_failures": fails + fails2,
            "com_error_end_m": check["com_err"],
            "normal_force_over_mg_end": check["fz_over_mg"],
        }
        results.append(r)
        s = r["us_step"]
        print(f"{name:10s} nv={r['nv']} QP {f.nVar}x{f.nEq}eq/{f.nIn}in  p50={s['p50']:.1f} us "
              f"p99={s['p99']:.1f} us mean={s['mean']:.1f}  breakdown {r['us_breakdown_p50']}  "
              f"fails={r['qp_failures']} com_err={check['com_err']:.2e} fz/mg={check['fz_over_mg']:.3f}")
    out = {
        "what": "TSID control step (computeProblemData + SolverHQuadProgFast.solve + getActuatorForces), "
                "2 feet Contact6d + COM + posture, Python bindings, OMP_NUM_THREADS=1",
        "versions": {"tsid": version("tsid"), "libtsid": version("libtsid"), "pin": version("pin"),
                     "libpinocchio": version("libpinocchio"), "eiquadprog": version("eiquadprog"),
                     "example-robot-data": version("example-robot-data"), "numpy": np.__version__,
                     "python": platform.python_version()},
        "cpu": cpu_name(), "ncpu": os.cpu_count(),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "loadavg_at_end": os.getloadavg(),
        "results": results,
    }
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=2)
        fh.write("\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
