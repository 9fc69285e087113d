"""The MuJoCo model of a pfc scenario: the robot from its URDF, the scenario's planes, its contact
points as small spheres, its force/torque sensors, and the state in pfc's conventions.

Conventions (those of pfc-service, i.e. Pinocchio's):
- Joint order: depth-first from the URDF root, the children of a link in the alphabetical order
  of their joint names (dynamics/src/urdf.rs); fixed joints are merged.
- q = [base position (world), base quaternion x y z w, joint angles];
  v = [base linear velocity, base angular velocity (both in the base frame), joint rates].
  MuJoCo's free joint has the quaternion w x y z and the linear velocity in world axes.
- A sensor's wrench is the force the environment applies on the robot through the sensor's
  points, and its moment about the sensor frame's origin, both in world axes.
"""

import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
COMAN23_URDF = os.path.join(REPO, "dynamics", "models", "coman23.urdf")

# Radius of the sphere at each contact point, m. The sphere is centred on the contact point and
# each plane's box is set back by the radius (`build`), so that a sphere penetrates a box as deep
# as its point penetrates the plane, whichever way its body has turned. Small, because MuJoCo's
# contact acts midway between the surfaces, about a radius behind the point: a lever for the
# tangential forces (README.md, "Spheres centred on the points").
SPHERE_RADIUS = 0.00005
# The world body's sites and geoms are named with this prefix.
PREFIX = "pfc_"


def load_scenario(path):
    """The scenario document, with `robot` resolved to a URDF path (as Scenario::load does: a
    relative path is taken from the file's folder)."""
    import json

    with open(path) as f:
        s = json.load(f)
    refuse_plant(s.get("plant"), path)
    robot = s["robot"]
    if robot == "coman23":
        s["urdf"] = COMAN23_URDF
    elif os.path.isabs(robot):
        s["urdf"] = robot
    else:
        s["urdf"] = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), robot))
    s.setdefault("control_hz", 1000.0)
    s.setdefault("sim_dt", 0.0005)
    s.setdefault("initial", {})
    s.setdefault("events", [])
    m = s.setdefault("metrics", {})
    m.setdefault("settle_time", 0.5)
    m.setdefault("force_settle", 0.0)
    m.setdefault("com_task", None)
    m.setdefault("jump_sensors", [])
    m.setdefault("thresholds", {})
    c = s.setdefault("contact", {})
    c.setdefault("stiffness", 2e5)
    c.setdefault("damping", 1e3)
    return s


# A scenario's `plant` section when it is the default (sim/src/plant.rs, PlantConfig).
DEFAULT_PLANT = {
    "robot": None,
    "link_errors": None,
    "force_noise_n": 0.0,
    "moment_noise_nm": 0.0,
    "force_bias_n": 0.0,
    "encoder_noise_rad": 0.0,
    "delay_periods": 0,
    "torque_scale": 1.0,
    "torque_offset_nm": 0.0,
    "noise_seed": 0,
}


def refuse_plant(plant, path):
    """This plant is MuJoCo's model of the scenario's robot, measured exactly, with the
    scenario's `plant.link_errors` if it has them (`apply_link_errors`): a scenario whose
    `plant` section asks for anything else (another URDF, noise, delay, torque errors: what
    pfc's simulator does, sim/src/plant.rs) is refused rather than run as if it did not."""
    if plant is None:
        return
    unknown = sorted(set(plant) - set(DEFAULT_PLANT))
    if unknown:
        raise ValueError(f"{path}: unknown plant field(s) {', '.join(unknown)}")
    changed = sorted(
        k for k, v in plant.items() if v != DEFAULT_PLANT[k] and k not in ("noise_seed", "link_errors")
    )
    if changed:
        raise ValueError(
            f"{path}: the MuJoCo plant cannot run a plant that differs from the model "
            f"(plant.{', plant.'.join(changed)} set); run it on pfc-sim, or remove the plant section"
        )


def apply_link_errors(model, errors):
    """Scales each body's mass by U[1 − mass, 1 + mass] and its principal inertias by one
    U[1 − inertia, 1 + inertia], and moves its centre of mass by U[−com_m, com_m] per axis: the
    bounds of sim/src/plant.rs's `LinkErrors` on MuJoCo's bodies (fixed links fused, the world
    and massless bodies left alone), drawn by numpy from `seed`. The same bounds, not the same
    draw as pfc's simulator."""
    rng = np.random.default_rng(int(errors.get("seed", 0)))
    mass, inertia, com = (float(errors.get(k, 0.0)) for k in ("mass", "inertia", "com_m"))
    for b in range(1, model.nbody):
        if model.body_mass[b] <= 0.0:
            continue
        model.body_mass[b] *= 1.0 + mass * rng.uniform(-1.0, 1.0)
        model.body_inertia[b] *= 1.0 + inertia * rng.uniform(-1.0, 1.0)
        model.body_ipos[b] += com * rng.uniform(-1.0, 1.0, 3)


def frame_ref(r):
    """A scenario FrameRef (a name, or {"link", "offset"}) as (name, offset)."""
    if isinstance(r, str):
        return r, np.zeros(3)
    return r["link"], np.asarray(r["offset"], dtype=float)


def urdf_joint_order(urdf_path):
    """The robot's name and its movable joints in pfc's order (see the module docs)."""
    root = ET.parse(urdf_path).getroot()
    joints = root.findall("joint")
    parent_of = {j.find("child").get("link"): j for j in joints}
    links = [link.get("name") for link in root.findall("link")]
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise SystemExit(f"{urdf_path}: the robot must have one root link, found {roots}")
    children = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
    order = []

    def visit(link):
        for j in sorted(children.get(link, []), key=lambda j: j.get("name")):
            kind = j.get("type")
            if kind in ("revolute", "continuous", "prismatic"):
                order.append(j.get("name"))
            elif kind != "fixed":
                raise SystemExit(f"{urdf_path}: joint {j.get('name')} of type {kind} is not supported")
            visit(j.find("child").get("link"))

    visit(roots[0])
    return root.get("name"), roots[0], order


def resolve_mesh(filename, urdf_dir):
    """The absolute path of a URDF mesh file name, or None when there is no such file.

    - `package://PKG/REST`: REST in the nearest folder named PKG among the URDF's folder and its
      ancestors, or beside one of them (example-robot-data's
      `package://example-robot-data/robots/talos_data/meshes/...`, the URDF being under
      `.../example-robot-data/robots/talos_data/robots/`); failing that, the file of that name in
      `meshes/` beside the URDF (IIT's CoMan: `package://coman_urdf/meshes/collada/simple/NAME`
      → `meshes/NAME`).
    - `file://PATH` and a plain path: PATH, a relative one taken from the URDF's folder.
    """
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        folder = urdf_dir
        while True:
            for root in (folder, os.path.join(folder, package)):
                if os.path.basename(root) == package and os.path.isfile(os.path.join(root, rest)):
                    return os.path.join(root, rest)
            parent = os.path.dirname(folder)
            if parent == folder:
                break
            folder = parent
        fn = os.path.join(urdf_dir, "meshes", os.path.basename(rest))
    else:
        if filename.startswith("file://"):
            filename = filename[len("file://") :]
        fn = os.path.join(urdf_dir, filename)
    return fn if os.path.isfile(fn) else None


def prepared_urdf(path, tmpdir):
    """A copy of the URDF that MuJoCo loads: collision mesh paths made absolute (`resolve_mesh`),
    visuals and absent collision meshes dropped; static bodies kept apart until compile time;
    inertias from the URDF's `<inertial>`s only (MuJoCo would otherwise give a link without one
    the inertia of its collision geometry at 1000 kg/m³; pfc's model gives it none)."""
    base = os.path.dirname(os.path.abspath(path))
    tree = ET.parse(path)
    root = tree.getroot()
    for link in root.findall("link"):
        for el in link.findall("visual"):
            link.remove(el)
        for el in link.findall("collision"):
            mesh = el.find("geometry/mesh")
            if mesh is None:
                continue
            fn = resolve_mesh(mesh.get("filename"), base)
            if fn is None:
                link.remove(el)
                continue
            mesh.set("filename", fn)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(
        mj, "compiler", strippath="false", fusestatic="false", discardvisual="false", inertiafromgeom="false"
    )
    out = os.path.join(tmpdir, os.path.basename(path))
    tree.write(out)
    return out


@dataclass
class ContactSettings:
    """How MuJoCo's soft contacts are set (see README.md, "Contact settings").

    - `mode = "default"`: MuJoCo's defaults (solref 0.02 1, solimp 0.9 0.95 0.001 0.5 2).
    - `mode = "paper"`: a direct stiffness and damping per sphere, solref = (−K/m, −B/m) with K,
      B the scenario's contact stiffness and damping (2e5 N/m, 1e3 N·s/m) and m = 1/invweight0
      of the sphere's body: MuJoCo's reference acceleration is mass-normalised, so N/m divide by
      the effective mass that MuJoCo's own regulariser uses.
    - `solimp`: the impedance (dmin, dmax, width, midpoint, power).
    """

    mode: str = "paper"
    solimp: tuple = (0.9, 0.95, 0.001, 0.5, 2.0)
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 0


@dataclass
class Plant:
    """The compiled model and what the loop needs to read and drive it."""

    scenario: dict
    model: mujoco.MjModel
    data: mujoco.MjData
    robot: str  # the URDF's robot name (what pfc-service calls its model)
    joints: list  # pfc's joint order
    qadr: np.ndarray  # qpos address of each joint, in pfc's order
    dadr: np.ndarray  # dof address of each joint, in pfc's order
    root_body: int
    sensors: list  # sensor dicts of the scenario
    sensor_site: list  # site id of each sensor's reference point
    sphere_geom: list  # geom id of each contact point's sphere
    sphere_sensor: list  # sensor index of each contact point
    plane_geom: list
    steps_per_control: int
    geom_point: dict = field(default_factory=dict)  # geom id → contact point index

    @property
    def nq(self):
        return 7 + len(self.joints)

    @property
    def nv(self):
        return 6 + len(self.joints)

    def q(self):
        """q in pfc's convention."""
        d = self.data
        w, x, y, z = d.qpos[3:7]
        return np.concatenate([d.qpos[0:3], [x, y, z, w], d.qpos[self.qadr]])

    def v(self):
        """v in pfc's convention (base twist in the base frame)."""
        d = self.data
        r = d.xmat[self.root_body].reshape(3, 3)
        return np.concatenate([r.T @ d.qvel[0:3], d.qvel[3:6], d.qvel[self.dadr]])

    def set_torque(self, tau):
        self.data.qfrc_applied[:] = 0.0
        self.data.qfrc_applied[self.dadr] = tau

    def point_forces(self):
        """The force on the robot at each contact point (world axes, N) and where it acts."""
        m, d = self.model, self.data
        n = len(self.sphere_geom)
        forces = np.zeros((n, 3))
        moments = np.zeros((n, 3))  # about the world origin
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if c.efc_address < 0:
                continue
            if c.geom1 in self.geom_point:
                p, sign = self.geom_point[c.geom1], -1.0
            elif c.geom2 in self.geom_point:
                p, sign = self.geom_point[c.geom2], 1.0
            else:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            # f6 is in the contact frame (rows of c.frame), the force geom1 exerts on geom2.
            frame = c.frame.reshape(3, 3)
            f = sign * (frame.T @ f6[:3])
            forces[p] += f
            moments[p] += np.cross(c.pos, f)
        return forces, moments

    def wrenches(self, forces=None, moments=None):
        """Each sensor's wrench: force, and moment about its reference point (world axes)."""
        if forces is None:
            forces, moments = self.point_forces()
        out = []
        for s, sensor in enumerate(self.sensors):
            idx = [p for p, g in enumerate(self.sphere_sensor) if g == s]
            f = forces[idx].sum(axis=0)
            m0 = moments[idx].sum(axis=0)
            ref = self.data.site_xpos[self.sensor_site[s]]
            out.append((sensor["name"], f, m0 - np.cross(ref, f)))
        return out

    def sensor_position(self, s):
        return self.data.site_xpos[self.sensor_site[s]].copy()


def build(scenario, settings=None, integrator="implicitfast"):
    """The MuJoCo plant of a scenario (see the module docs and README.md)."""
    settings = settings or ContactSettings()
    urdf = scenario["urdf"]
    robot, root_link, joints = urdf_joint_order(urdf)
    sensors = scenario["sensors"]
    points = scenario["contact_points"]
    sensor_index = {s["name"]: k for k, s in enumerate(sensors)}

    with tempfile.TemporaryDirectory() as tmp:
        spec = mujoco.MjSpec.from_file(prepared_urdf(urdf, tmp))
    for g in spec.geoms:
        g.contype = 0
        g.conaffinity = 0
    def site(frame, site, what):
        # A site at the scenario's frame (a link, or a link and an offset): its body, offset.
        name, offset = frame_ref(frame)
        body = spec.body(name)
        if body is None:
            raise SystemExit(f"the robot has no frame '{name}' ({what})")
        body.add_site(name=site, pos=list(offset))
        return body, offset

    for k, s in enumerate(sensors):
        site(s["frame"], f"{PREFIX}sensor_{k}", f"sensor {s['name']}")
    for k, p in enumerate(points):
        body, offset = site(p["frame"], f"{PREFIX}point_{k}", "contact point")
        # Centred on the point, the planes set back by the radius (below): the contact acts on
        # the plane's normal through the point however the body turns. (A sphere whose extreme
        # point is the contact point at the initial posture acts off the point by up to a
        # radius once its body has turned: README.md, "Spheres centred on the points".)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[SPHERE_RADIUS, 0, 0],
            pos=list(offset),
            contype=0,
            conaffinity=0,
            mass=0.0,
            name=f"{PREFIX}sphere_{k}",
        )
    spec.body(root_link).add_freejoint(name="root")
    for k, pl in enumerate(scenario["planes"]):
        n = np.asarray(pl["normal"], dtype=float)
        n /= np.linalg.norm(n)
        # A box whose +z face is the plane set back by the sphere radius (so a sphere centred on
        # a contact point penetrates it as deep as the point penetrates the plane): 10 m wide,
        # 0.1 m thick.
        quat = np.zeros(4)
        mujoco.mju_quatZ2Vec(quat, n)
        half = 0.05
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[5.0, 5.0, half],
            pos=list(np.asarray(pl["point"], dtype=float) - (half + SPHERE_RADIUS) * n),
            quat=list(quat),
            contype=0,
            conaffinity=0,
            name=f"{PREFIX}plane_{k}",
        )
    # Only the explicit pairs collide: every sphere with every plane, with the plane's
    # friction and the contact settings (set_contact_parameters).
    for k in range(len(points)):
        for j, pl in enumerate(scenario["planes"]):
            spec.add_pair(
                name=f"{PREFIX}pair_{k}_{j}",
                geomname1=f"{PREFIX}plane_{j}",
                geomname2=f"{PREFIX}sphere_{k}",
                condim=3,
                friction=[pl["friction"], pl["friction"], 0.0, 0.0, 0.0],
                solimp=list(settings.solimp),
            )
    spec.compiler.fusestatic = True
    spec.option.timestep = scenario["sim_dt"]
    spec.option.gravity = [0, 0, -9.81]
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    spec.option.cone = getattr(mujoco.mjtCone, f"mjCONE_{settings.cone.upper()}")
    spec.option.impratio = settings.impratio
    spec.option.noslip_iterations = settings.noslip_iterations
    model = spec.compile()
    # The controller's model has no joint damping, friction, armature or limits.
    model.dof_damping[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    model.dof_armature[:] = 0.0
    model.jnt_limited[:] = 0
    data = mujoco.MjData(model)
    errors = (scenario.get("plant") or {}).get("link_errors")
    if errors:
        apply_link_errors(model, errors)
        mujoco.mj_setConst(model, data)
    plant = Plant(
        scenario=scenario,
        model=model,
        data=data,
        robot=robot,
        joints=joints,
        qadr=np.array([model.jnt_qposadr[model.joint(j).id] for j in joints], dtype=int),
        dadr=np.array([model.jnt_dofadr[model.joint(j).id] for j in joints], dtype=int),
        root_body=int(model.jnt_bodyid[model.joint("root").id]),
        sensors=sensors,
        sensor_site=[model.site(f"{PREFIX}sensor_{k}").id for k in range(len(sensors))],
        sphere_geom=[model.geom(f"{PREFIX}sphere_{k}").id for k in range(len(points))],
        sphere_sensor=[sensor_index[p["sensor"]] for p in points],
        plane_geom=[model.geom(f"{PREFIX}plane_{k}").id for k in range(len(scenario["planes"]))],
        steps_per_control=int(round(1.0 / (scenario["control_hz"] * scenario["sim_dt"]))),
    )
    plant.geom_point = {g: k for k, g in enumerate(plant.sphere_geom)}
    set_contact_parameters(plant, settings)
    set_posture(scenario, model, data, joints)
    stand(plant)
    return plant


def set_contact_parameters(plant, settings):
    m = plant.model
    if settings.mode == "default":
        return
    k, b = plant.scenario["contact"]["stiffness"], plant.scenario["contact"]["damping"]
    for p in range(m.npair):
        body = m.geom_bodyid[m.pair_geom2[p]]
        mass = 1.0 / m.body_invweight0[body, 0]
        if settings.mode == "paper":
            m.pair_solref[p] = [-k / mass, -b / mass]
        else:
            raise SystemExit(f"unknown contact mode '{settings.mode}' (default, paper)")


def set_posture(scenario, model, data, joints):
    """The initial joint angles (others 0), base at the origin (x, y from `base_xy`), upright.
    As pfc-sim, a name that is no joint of one degree of freedom is refused."""
    mujoco.mj_resetData(model, data)
    data.qpos[:] = 0.0
    init = scenario["initial"]
    xy = init.get("base_xy", [0.0, 0.0])
    data.qpos[0:3] = [xy[0], xy[1], 1.0]
    data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
    for name, value in init.get("joints", {}).items():
        if name not in joints:
            raise SystemExit(f"the robot has no joint '{name}'")
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value


def stand(plant):
    """Lowers the base until the lowest contact point of the `stand` sensors (a sphere's centre)
    is on the ground (z = 0), as Scenario::build does (there at the static penetration of the
    paper's springs; here MuJoCo's contact settles within the first steps)."""
    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    names = plant.scenario["initial"].get("stand", [])
    if not names:
        return
    sidx = {s["name"]: k for k, s in enumerate(plant.sensors)}
    geoms = [g for g, s in zip(plant.sphere_geom, plant.sphere_sensor) if plant.sensors[s]["name"] in names]
    if not geoms or any(n not in sidx for n in names):
        raise SystemExit("initial.stand names no sensor with contact points")
    lowest = min(d.geom_xpos[g][2] for g in geoms)
    d.qpos[2] -= lowest
    mujoco.mj_forward(m, d)
