"""MuJoCo glue: build the scene for a scenario and look its names up once.

models/scene.xml attaches an arm file twice (``master/``, ``slave/``): the
paper's planar2 as written there, or the scenario's arms, each by its root
body at its side's mount. A scenario's planar2 parameters (m1, m2, l1, l2)
are written into the spec before compiling, so the true plant can differ from
what the controller believes. An MJCF arm gets a massless body at its tip
site (``<side>/tip_frame``), where the tip force is applied.
"""

from __future__ import annotations

import math
import threading
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from telesurg.arms import PLANAR2, models_dir
from telesurg.arms import planar2 as planar2_arm
from telesurg.arms.binding import ArmBinding, bind
from telesurg.arms.mjcf import ArmStructure
from telesurg.dynamics import tip_position
from telesurg.scenario import Scenario

SIDES = ("master", "slave")

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}

__all__ = ["ArmIds", "Plant", "build_plant", "initial_data", "models_dir", "plant_for", "scene_path"]


def scene_path() -> Path:
    """The shipped scene, models/scene.xml: the world, the tissue and the arms' mount frames."""
    return models_dir() / "scene.xml"


@dataclass(frozen=True)
class ArmIds:
    """Addresses of one arm in the compiled model, resolved by name once."""

    qpos: tuple[int, ...]
    qvel: tuple[int, ...]
    ctrl: tuple[int, ...]
    tip_body: int  # the body the tip force acts on: planar2's link 2 (its centre of mass is the tip),
    #                else the massless tip_frame at the tip site
    tip_site: int
    base: tuple[float, ...]  # planar2: the shoulder in the world x-z plane (m); else the mount (x, y, z)
    lengths: tuple[float, float]  # planar2's true (l1, l2) (m); (0, 0) for an MJCF arm
    structure: ArmStructure
    binding: ArmBinding
    mount: tuple[float, float, float]  # where the arm file's origin sits in the world (m)

    @property
    def planar(self) -> bool:
        """Whether the arm is planar2."""
        return self.binding.planar

    @property
    def n(self) -> int:
        """The arm's joints."""
        return self.structure.n

    @property
    def dim(self) -> int:
        """The tip's task dimension: 2 (planar2's plane) or 3."""
        return self.binding.dim


@dataclass(frozen=True)
class Plant:
    """A compiled scene and the ids the controller touches."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    master: ArmIds
    slave: ArmIds
    tissue_body: int
    tissue_qpos: int
    tissue_ctrl: int

    def arm(self, side: str) -> ArmIds:
        """The ids of ``side``'s arm ("master" or "slave")."""
        return self.master if side == "master" else self.slave

    def mjcf(self) -> str:
        """The compiled model as MJCF, self-contained (arms already attached)."""
        return self.spec.to_xml()


#: Bandwidth of the drawn tissue's servo at small timesteps (rad/s).
TISSUE_SERVO_BANDWIDTH = 100.0
#: Space left between the two arms' reaches when MJCF arms are mounted side by side (m).
MOUNT_GAP = 0.3


def tissue_servo_gains(mass: float, timestep: float) -> tuple[float, float]:
    """(kp N/m, joint damping N s/m) of the tissue body's servo, critically damped.

    The bandwidth drops to 0.5 / timestep at large timesteps: the damping sits
    on the joint, which every integrator (Euler included) treats implicitly,
    and with omega dt <= 0.5 the explicit spring stays stable, so the
    decorative tissue never diverges before the arms would.
    """
    omega = min(TISSUE_SERVO_BANDWIDTH, 0.5 / timestep)
    return mass * omega * omega, 2.0 * mass * omega


def arm_reach(binding: ArmBinding) -> float:
    """How far the arm extends horizontally from its mount at its start (m): bodies, sites and geoms."""
    from telesurg.arms import load

    arm = load(str(binding.path)) if not binding.planar else None
    if arm is None:
        return 1.0
    arm._at(binding.q0)
    d, m = arm.data, arm.model
    points = [d.xpos[b] for b in range(1, m.nbody)] + [d.site_xpos[s] for s in range(m.nsite)]
    reach = max(math.hypot(p[0], p[1]) for p in points)
    return reach + max((float(m.geom_rbound[g]) for g in range(m.ngeom)), default=0.0)


def _scene_for(bindings: dict[str, ArmBinding]) -> tuple[mujoco.MjSpec, dict[str, tuple[float, float, float]]]:
    """The scene's spec with the two arms attached, and each mount's world position."""
    scene = scene_path()
    if all(b.planar for b in bindings.values()):
        spec = mujoco.MjSpec.from_file(str(scene))
        return spec, {side: tuple(float(v) for v in spec.frame(f"{side}/mount").pos) for side in SIDES}
    root = ET.parse(scene).getroot()
    asset = root.find("asset")
    for model in asset.findall("model"):
        asset.remove(model)
    for side in SIDES:
        ET.SubElement(asset, "model", {"name": f"{side}_arm", "file": str(bindings[side].path)})
    reach = {side: arm_reach(bindings[side]) for side in SIDES}
    mounts = {"slave": (0.0, 0.0, 0.0), "master": (-(reach["master"] + reach["slave"] + MOUNT_GAP), 0.0, 0.0)}
    worldbody = root.find("worldbody")
    for frame in worldbody.findall("frame"):
        side = frame.get("name", "").split("/")[0]
        if side in SIDES:
            frame.set("pos", " ".join(repr(v) for v in mounts[side]))
            attach = frame.find("attach")
            attach.set("model", f"{side}_arm")
            attach.set("body", bindings[side].file.root)
    for geom in list(worldbody.findall("geom")):
        if geom.get("name", "").endswith("/pedestal"):  # an MJCF arm brings its own base
            worldbody.remove(geom)
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    for key in list(spec.keys):
        if key.name != "home":
            spec.delete(key)  # the arm files' own keyframes: the scene's home is the scenario's start
    return spec, mounts


def _tip_frame(spec: mujoco.MjSpec, prefix: str) -> None:
    """A massless body at the tip site: xfrc_applied on it acts at the tip (at every RK4 stage)."""
    site = spec.site(f"{prefix}tip")
    site.parent.add_body(name=f"{prefix}tip_frame", pos=site.pos, quat=site.quat)


def _normal_quat(normal) -> list[float]:
    """The rotation taking z to the unit vector ``normal`` (w, x, y, z)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = float(np.linalg.norm(axis)), float(n @ z)
    if s < 1e-12:
        return [1.0, 0.0, 0.0, 0.0] if c > 0 else [0.0, 1.0, 0.0, 0.0]
    angle = math.atan2(s, c)
    axis = axis / s
    return [math.cos(angle / 2), *(math.sin(angle / 2) * axis)]


#: planar2's reach (l1 + l2 of the paper, m): the scene's tissue and video camera are drawn for it.
PLANAR_REACH = 1.0
#: The video camera's view direction, as models/scene.xml's "video" camera (from the front left, above).
VIDEO_FORWARD = np.array([0.1669, 0.9467, -0.2758])
VIDEO_UP = np.array([0.0479, 0.2716, 0.9613])


def _fit_scene(spec: mujoco.MjSpec, bindings, mounts, tissue, t) -> None:
    """Scale the drawn tissue to the slave arm and frame the video camera on both arms and the tissue.

    The tissue's geoms and the video's height field are planar2's (a 1 m arm) scaled by the slave's
    reach; a surface that is not a plane facing up is drawn as its geom alone (no height field).
    """
    from telesurg.arms import load

    scale = min(1.0, max(0.2, arm_reach(bindings["slave"]) / PLANAR_REACH))
    for geom in tissue.geoms:
        if geom.name == "tissue" and t.surface != "dome":
            geom.size = [v * scale for v in geom.size]
            geom.pos = [v * scale for v in geom.pos]
    surface = spec.geom("tissue/surface")
    if t.surface == "plane" and tuple(t.normal) == (0.0, 0.0, 1.0):
        field = spec.hfield("tissue")
        field.size = [v * scale for v in field.size]
        surface.pos = [v * scale for v in surface.pos]
    else:
        spec.delete(surface)
    # the camera: every arm geom at the start and the tissue, seen from the video camera's direction
    points = []
    for side in SIDES:
        arm = load(str(bindings[side].path))
        arm._at(bindings[side].q0)
        for g in range(arm.model.ngeom):
            points.append(np.asarray(mounts[side]) + arm.data.geom_xpos[g])
    centre_of_tissue = np.asarray(tissue.pos, dtype=float)
    reach = 0.16 * scale
    points += [centre_of_tissue + [dx, dy, dz] for dx in (-reach, reach) for dy in (-reach, reach)
               for dz in (-reach, 0.0)]
    points = np.asarray(points)
    forward = VIDEO_FORWARD / np.linalg.norm(VIDEO_FORWARD)
    up = VIDEO_UP - (VIDEO_UP @ forward) * forward
    up /= np.linalg.norm(up)
    right = np.cross(forward, up)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    offsets = points - centre
    half_width = np.abs(offsets @ right).max() * 1.15
    half_height = np.abs(offsets @ up).max() * 1.15
    camera = spec.camera("video")
    fovy = float(camera.fovy)
    tangent = math.tan(math.radians(fovy) / 2)
    distance = max(half_height / tangent, half_width / (tangent * 16 / 9)) + np.abs(offsets @ forward).max()
    camera.pos = (centre - distance * forward).tolist()
    camera.alt.xyaxes = [*right.tolist(), *up.tolist()]
    spec.stat.center = centre.tolist()
    spec.stat.extent = float(2 * max(half_width, half_height))


def start_tip(binding: ArmBinding, mount) -> np.ndarray:
    """The tip's world position at the scenario's start (m)."""
    if binding.planar:
        tip = tip_position(binding.q0, binding.l1, binding.l2)
        return np.array([mount[0] + tip[0], mount[1], mount[2] + tip[1]])
    from telesurg.arms import load

    position, _ = load(str(binding.path)).tip_pose(binding.q0)
    return np.asarray(mount, dtype=float) + position


def build_plant(scenario: Scenario, scene: Path | None = None, nuserdata: int = 0) -> Plant:
    """Load the scene, attach the scenario's arms, apply the scenario, compile, and resolve ids.

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The validated scenario.
    scene : pathlib.Path, optional
        A scene file whose frames ``master/mount`` and ``slave/mount`` place the arms (default: the
        shipped models/scene.xml with the scenario's arms attached, MJCF arms side by side).
    nuserdata : int, default 0
        Size of MjData.userdata, doubles (the native engine keeps a run there).

    Returns
    -------
    Plant
        The compiled scene and the ids the engines touch.
    """
    bindings = {side: bind(scenario, side) for side in SIDES}
    if scene is not None:
        spec, mounts = mujoco.MjSpec.from_file(str(scene)), None
        mounts = {side: tuple(float(v) for v in spec.frame(f"{side}/mount").pos) for side in SIDES}
    else:
        spec, mounts = _scene_for(bindings)
    spec.nuserdata = nuserdata
    sim = scenario.simulation
    spec.option.timestep = sim.timestep
    spec.option.integrator = INTEGRATORS[sim.integrator]
    spec.option.gravity = [0.0, 0.0, -sim.gravity]
    for side in SIDES:
        arm = getattr(scenario, side)
        if bindings[side].planar:
            planar2_arm.apply_planar2(spec, f"{side}/", arm.m1, arm.m2, arm.l1, arm.l2)
        else:
            _tip_frame(spec, f"{side}/")

    # The tissue sits under the slave tip's start, its surface at the tip (unilateral contact adds the
    # scenario's rest offset, along the surface normal).
    t = scenario.tissue
    offset = t.surface_offset if t.contact == "unilateral" else 0.0
    tip0 = start_tip(bindings["slave"], mounts["slave"])
    tissue = spec.body("tissue")
    if bindings["slave"].planar:
        tissue.pos = [tip0[0], 0.0, tip0[2] + offset]
    else:
        normal = np.asarray(t.normal, dtype=float) / np.linalg.norm(t.normal)
        tissue.pos = (tip0 + offset * normal).tolist()
        tissue.quat = _normal_quat(normal)
        if t.surface == "dome":
            geom = spec.geom("tissue")
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.size = [t.dome_radius, 0.0, 0.0]
            geom.pos = [0.0, 0.0, -t.dome_radius]
    if not bindings["slave"].planar:
        _fit_scene(spec, bindings, mounts, tissue, t)
    kp, damping = tissue_servo_gains(tissue.mass, sim.timestep)
    spec.actuator("tissue/drive").set_to_position(kp=kp, kv=0.0)
    spec.joint("tissue/heave").damping = [damping, 0.0, 0.0]  # MuJoCo 4: linear, then nonlinear terms

    home = spec.key("home")
    home.qpos = [*scenario.master.q0, *scenario.slave.q0, 0.0]
    home.qvel = [*scenario.master.dq0, *scenario.slave.dq0, 0.0]

    model = spec.compile()

    def arm_ids(side: str) -> ArmIds:
        b = bindings[side]
        structure = ArmStructure.of(model, f"{side}/", b.file.root, b.file.root_offset)
        tip_site = model.site(f"{side}/tip").id
        if b.planar:
            tip_body = model.body(f"{side}/{planar2_arm.TIP_BODY}").id
            # xfrc_applied acts at the centre of mass: it must be the tip.
            if not np.allclose(model.body_ipos[tip_body], model.site_pos[tip_site], atol=1e-12):
                raise ValueError(f"{side}/link2's centre of mass is not at {side}/tip")
            base = model.body(f"{side}/link1").pos
            return ArmIds(structure.qpos, structure.dofs, structure.ctrl, tip_body, tip_site,
                          (float(base[0]), float(base[2])),
                          (float(model.body_pos[tip_body][0]), float(model.body_ipos[tip_body][0])), structure, b,
                          tuple(structure.base))
        tip_body = model.body(f"{side}/tip_frame").id
        return ArmIds(structure.qpos, structure.dofs, structure.ctrl, tip_body, tip_site, tuple(structure.base),
                      (0.0, 0.0), structure, b, tuple(structure.base))

    return Plant(
        spec=spec,
        model=model,
        master=arm_ids("master"),
        slave=arm_ids("slave"),
        tissue_body=model.body("tissue").id,
        tissue_qpos=int(model.joint("tissue/heave").qposadr[0]),
        tissue_ctrl=model.actuator("tissue/drive").id,
    )


#: Compiled plants kept for reuse, keyed by everything build_plant reads (see plant_for).
PLANT_CACHE_SIZE = 32
_PLANTS: dict[tuple, Plant] = {}
_PLANTS_LOCK = threading.Lock()


def plant_key(scenario: Scenario, nuserdata: int) -> tuple:
    """What a compiled plant depends on: the simulation options, both arms, where the tissue sits."""
    s, t = scenario.simulation, scenario.tissue
    return (s.timestep, s.integrator, s.gravity, scenario.master, scenario.slave, t.contact,
            t.surface_offset if t.contact == "unilateral" else 0.0, t.surface, t.normal, t.dome_radius, nuserdata)


def plant_for(scenario: Scenario, nuserdata: int = 0) -> Plant:
    """A compiled plant for the scenario, shared with earlier scenarios that compile to the same model.

    An MjModel is only read while MjData step on it, so runs on several threads share one safely.
    """
    key = plant_key(scenario, nuserdata)
    with _PLANTS_LOCK:
        plant = _PLANTS.get(key)
    if plant is None:
        plant = build_plant(scenario, nuserdata=nuserdata)
        with _PLANTS_LOCK:
            if len(_PLANTS) >= PLANT_CACHE_SIZE:
                _PLANTS.pop(next(iter(_PLANTS)))
            _PLANTS[key] = plant
    return plant


def initial_data(plant: Plant) -> mujoco.MjData:
    """MjData at the scenario's start (the model's ``home`` keyframe)."""
    data = mujoco.MjData(plant.model)
    mujoco.mj_resetDataKeyframe(plant.model, data, plant.model.key("home").id)
    mujoco.mj_forward(plant.model, data)
    return data


def warning_count(data: mujoco.MjData) -> int:
    """Total MuJoCo warnings raised on this MjData."""
    return int(data.warning.number.sum())


def warning_names(data: mujoco.MjData) -> list[str]:
    """The names of the MuJoCo warnings raised on ``data`` (mjtWarning's, e.g. "mjWARN_BADQACC")."""
    names = [n for n in mujoco.mjtWarning.__members__ if n != "mjNWARNING"]
    counts = data.warning.number
    return [n for i, n in enumerate(names) if counts[i] > 0]


PLANAR = PLANAR2
