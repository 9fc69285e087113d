#!/usr/bin/env python3
"""Time MuJoCo's mj_step for CoMan standing on the floor with 8 foot contacts.

Setup and run (see README.md beside this file):

    python3 -m venv /var/tmp/venv-mujoco
    /var/tmp/venv-mujoco/bin/pip install -r scripts/mujoco/requirements.txt
    nice -n 10 /var/tmp/venv-mujoco/bin/python scripts/mujoco/time_mujoco.py

Writes scripts/mujoco/result.json (use --out to change, --steps / --settle to change the counts).

Models, each built through mujoco.MjSpec from a URDF:
- "coman_iit": IIT's CoMan, ../shared/robots/coman/coman_no_forearms.urdf (23 joints, STL collision
  meshes in inches, scaled by the URDF). A temporary copy of the URDF is written with the
  `package://coman_urdf/meshes/collada/simple/NAME` paths rewritten to `meshes/NAME` of that folder;
  visual elements are dropped (their .dae files are not shipped), and so are the two forearm
  collision meshes (they are .dae files, absent too). Skipped with a warning when absent.
- "coman23": pfc's built-in humanoid, dynamics/models/coman23.urdf (boxes and cylinders).

For both: a free joint on the URDF root link (base_link / pelvis), a floor plane at z = 0 and, with
`--contacts spheres` (the headline case), one sphere of radius 5 mm at each of the 8 sole-corner
frames (IIT: {l,r}_foot_{upper,lower}_{left,right}_link, x = +0.13 / -0.07, y = +/-0.05 in the sole
frame; coman23: {l,r}_sole_{front,back}_{left,right}), its centre raised by the radius so that its
lowest point is on the sole plane. Only these spheres touch the floor: every URDF collision geometry
is kept but gets contype = conaffinity = 0, the spheres contype 1 / conaffinity 0, the floor
contype 0 / conaffinity 1 (so spheres never touch each other). With `--contacts feet` the spheres
are left out and the URDF collision geometry of the two foot bodies touches the floor instead (IIT:
the LFoot / RFoot STL meshes, coman23: the l_foot / r_foot boxes); MuJoCo's plane-convex test
gives 4 contacts per foot there too. Friction 0.8 (sliding) on the touching geoms. Static bodies
are fused at compile time (compiler fusestatic), so the spheres end up in the foot bodies.
Gravity -9.81, timestep 1 ms, MuJoCo defaults otherwise (pyramidal cones, Newton solver, default
solref/solimp, joint damping from the URDF).

Standing pose: HipSag -0.25, KneeSag 0.5, AnkSag -0.25 rad on both legs (soles flat), all other
joints 0; the base is lowered until the lowest touching geometry is at z = 0 (mj_geomDistance).
Control: a PD hold of that pose with MuJoCo position actuators (kp = 300 N m/rad, kv = 3 N m s/rad,
no force limit) on all 23 joints, computed inside mj_step.

Timing: after `--settle` steps (default 2000, i.e. 2 s), `--repeats` passes (default 3), each of an
untimed loop of `--steps` mj_step calls (default 10000; its total / steps is "mean_us_batch") and a
loop of `--steps` individually timed calls (time.perf_counter_ns; the median and p99 include the
Python call and the timer, whose own cost is "timer_overhead_ns_p50"). The pass with the lowest
median is reported (all are kept in "all_repeats"): the machine is shared, and preemption only
ever adds time. Integrators: Euler (MuJoCo's default) and implicitfast, each from a fresh mjData.
The number of active contacts (data.ncon) is recorded at every timed step.
"""

import argparse
import itertools
import json
import os
import platform
import statistics
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
IIT_DIR = os.path.join(os.path.dirname(REPO), "shared", "robots", "coman")
IIT_URDF = os.path.join(IIT_DIR, "coman_no_forearms.urdf")
COMAN23_URDF = os.path.join(REPO, "dynamics", "models", "coman23.urdf")

SPHERE_RADIUS = 0.005
FRICTION = 0.8
KP, KV = 300.0, 3.0
DT = 0.001

ROBOTS = {
    "coman_iit": {
        "urdf": IIT_URDF,
        "root": "base_link",
        "feet": ["LFoot", "RFoot"],
        "corners": [f"{s}_foot_{a}_{b}_link" for s in ("l", "r") for a in ("upper", "lower") for b in ("left", "right")],
    },
    "coman23": {
        "urdf": COMAN23_URDF,
        "root": "pelvis",
        "feet": ["l_foot", "r_foot"],
        "corners": [f"{s}_sole_{a}_{b}" for s in ("l", "r") for a in ("front", "back") for b in ("left", "right")],
    },
}


def prepared_urdf(path, tmpdir):
    """A copy of the URDF that MuJoCo can load: mesh paths made absolute, visuals dropped, collision
    meshes that do not exist dropped, and a <mujoco><compiler .../></mujoco> element."""
    base = os.path.dirname(os.path.abspath(path))
    meshes = os.path.join(base, "meshes") + os.sep
    tree = ET.parse(path)
    root = tree.getroot()
    dropped = []
    for link in root.findall("link"):
        for el in link.findall("visual"):
            link.remove(el)
        for el in link.findall("collision"):
            mesh = el.find("geometry/mesh")
            if mesh is None:
                continue
            fn = mesh.get("filename").replace("package://coman_urdf/meshes/collada/simple/", meshes)
            if not os.path.exists(fn):
                dropped.append(f"{link.get('name')}: {os.path.basename(fn)}")
                link.remove(el)
                continue
            mesh.set("filename", fn)
    mj = ET.SubElement(root, "mujoco")
    # discardvisual="false": URDF collision geoms are kept (as non-colliding geoms) although they get
    # contype = conaffinity = 0 below, which MuJoCo would otherwise treat as visual and drop.
    ET.SubElement(mj, "compiler", strippath="false", fusestatic="false", discardvisual="false")
    out = os.path.join(tmpdir, os.path.basename(path))
    tree.write(out)
    return out, dropped


def build(name, integrator, contacts):
    cfg = ROBOTS[name]
    with tempfile.TemporaryDirectory() as tmp:
        urdf, dropped = prepared_urdf(cfg["urdf"], tmp)
        spec = mujoco.MjSpec.from_file(urdf)
        # Static bodies stay separate while we find the corner frames; fused at compile time.
        for g in spec.geoms:
            g.contype = 0
            g.conaffinity = 0
        if contacts == "feet":
            for fb in cfg["feet"]:
                for g in spec.body(fb).geoms:
                    g.contype = 1
                    g.conaffinity = 0
                    g.friction = [FRICTION, 0.005, 0.0001]
        for c in (cfg["corners"] if contacts == "spheres" else []):
            body = spec.body(c)
            if body is None:
                raise SystemExit(f"{name}: no body {c}")
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[SPHERE_RADIUS, 0, 0],
                pos=[0, 0, SPHERE_RADIUS],
                contype=1,
                conaffinity=0,
                friction=[FRICTION, 0.005, 0.0001],
                name=f"{c}_sphere",
            )
        spec.body(cfg["root"]).add_freejoint(name="root")
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[5, 5, 0.1],
            contype=0,
            conaffinity=1,
            friction=[FRICTION, 0.005, 0.0001],
            name="floor",
        )
        joints = [j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
        for j in joints:
            a = spec.add_actuator(name=f"pd_{j}", target=j, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            a.set_to_position(kp=KP, kv=KV)
        spec.compiler.fusestatic = True
        spec.option.timestep = DT
        spec.option.gravity = [0, 0, -9.81]
        spec.option.integrator = integrator
        model = spec.compile()
    return model, joints, dropped


POSE = {"HipSag": -0.25, "KneeSag": 0.5, "AnkSag": -0.25}  # both legs; soles stay flat


def standing_data(model, joints):
    """Standing pose (knees bent, soles flat, other joints 0), PD targets = pose, base height so that
    the lowest floor-touching geometry is at z = 0 (measured with mj_geomDistance)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    data.qpos[:] = 0
    data.qpos[3] = 1.0  # free joint first in qpos: [x y z, qw qx qy qz]
    for j in joints:
        target = next((a for suffix, a in POSE.items() if j[1:] == suffix), 0.0)
        data.qpos[model.jnt_qposadr[model.joint(j).id]] = target
        data.ctrl[model.actuator(f"pd_{j}").id] = target
    data.qpos[2] = 1.0
    mujoco.mj_forward(model, data)
    floor = model.geom("floor").id
    touching = [i for i in range(model.ngeom) if model.geom_contype[i] & model.geom_conaffinity[floor]]
    fromto = np.zeros(6)
    gap = min(mujoco.mj_geomDistance(model, data, g, floor, 2.0, fromto) for g in touching)
    data.qpos[2] -= gap
    mujoco.mj_forward(model, data)
    return data


def pct(xs, p):
    return float(np.percentile(np.asarray(xs), p))


def time_model(name, integrator, contacts, settle, steps, repeats):
    model, joints, dropped = build(name, integrator, contacts)
    data = standing_data(model, joints)
    z0 = float(data.qpos[2])
    q_target = data.ctrl.copy()
    for _ in range(settle):
        mujoco.mj_step(model, data)
    settled = {
        "base_z_start": z0,
        "base_z_after_settle": float(data.qpos[2]),
        "ncon_after_settle": int(data.ncon),
        "max_joint_error_rad": float(np.max(np.abs(data.qpos[7:] - q_target))),
    }
    pc = time.perf_counter_ns
    step = mujoco.mj_step
    ov = []
    for _ in range(steps):
        a = pc()
        b = pc()
        ov.append(b - a)
    reps = []
    ncon = np.empty(steps, dtype=int)
    for _ in range(repeats):
        # Untimed batch loop: mean per step.
        t0 = pc()
        for _ in range(steps):
            step(model, data)
        mean_batch = (pc() - t0) / steps / 1000.0
        # Per-step timing.
        ts = np.empty(steps)
        for k in range(steps):
            a = pc()
            step(model, data)
            b = pc()
            ts[k] = b - a
            ncon[k] = data.ncon
        us = ts / 1000.0
        reps.append({"us_p50": statistics.median(us), "us_p99": pct(us, 99), "us_min": float(us.min()),
                     "mean_us_batch": mean_batch, "ncon_min": int(ncon.min()), "ncon_max": int(ncon.max())})
    best = min(reps, key=lambda r: r["us_p50"])
    return {
        "robot": name,
        "urdf": os.path.relpath(ROBOTS[name]["urdf"], REPO),
        "integrator": mujoco.mjtIntegrator(integrator).name,
        "contacts": contacts,
        "contact_geoms": (f"8 sole-corner spheres r={SPHERE_RADIUS * 1000:g} mm vs plane" if contacts == "spheres"
                          else f"URDF collision geometry of {', '.join(ROBOTS[name]['feet'])} vs plane"),
        "nq": int(model.nq),
        "nv": int(model.nv),
        "nu": int(model.nu),
        "nbody": int(model.nbody),
        "ngeom": int(model.ngeom),
        "nmesh": int(model.nmesh),
        "total_mass_kg": float(np.sum(model.body_mass)),
        "dropped_collision_meshes": dropped,
        "settle_steps": settle,
        "timed_steps_per_repeat": steps,
        "repeats": repeats,
        "settled": settled,
        "final_base_z": float(data.qpos[2]),
        "us_p50": best["us_p50"],
        "us_p99": best["us_p99"],
        "us_min": best["us_min"],
        "mean_us_batch": best["mean_us_batch"],
        "ncon_min": min(r["ncon_min"] for r in reps),
        "ncon_max": max(r["ncon_max"] for r in reps),
        "efc_rows_last": int(data.nefc),
        "timer_overhead_ns_p50": statistics.median(ov),
        "all_repeats": reps,
    }


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--settle", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3, help="timed passes; the one of lowest median is reported")
    ap.add_argument("--contacts", default="spheres,feet", help="spheres, feet or both (comma-separated)")
    ap.add_argument("--out", default=os.path.join(HERE, "result.json"))
    args = ap.parse_args()
    runs = []
    for name in ROBOTS:
        if not os.path.exists(ROBOTS[name]["urdf"]):
            print(f"warning: {ROBOTS[name]['urdf']} absent, {name} skipped", file=sys.stderr)
            continue
        for contacts, integ in itertools.product(
            args.contacts.split(","), (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
        ):
            r = time_model(name, integ, contacts, args.settle, args.steps, args.repeats)
            runs.append(r)
            print(
                f"{name:10s} {contacts:7s} {r['integrator']:20s} nv={r['nv']} ncon={r['ncon_min']}..{r['ncon_max']} "
                f"p50={r['us_p50']:.1f} us p99={r['us_p99']:.1f} us mean(batch)={r['mean_us_batch']:.1f} us "
                f"z {r['settled']['base_z_start']:.4f}->{r['settled']['base_z_after_settle']:.4f}"
            )
    out = {
        "what": "MuJoCo mj_step wall time per 1 ms step, CoMan standing with 8 sole-corner contacts, PD hold",
        "mujoco": mujoco.__version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpu": cpu_name(),
        "ncpu": os.cpu_count(),
        "loadavg_at_end": os.getloadavg(),
        "timestep_s": DT,
        "pd_hold": {"kp": KP, "kv": KV},
        "friction": FRICTION,
        "runs": runs,
    }
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
