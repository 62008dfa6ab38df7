"""MuJoCo glue: build the scene for a scenario and look its names up once.

models/scene.xml attaches models/arm/arm.xml twice (``master/``, ``slave/``).
A scenario's per-side arm parameters are written into the spec here, before
compiling, so the true plant can differ from what the controller believes.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from telesurg.dynamics import tip_position
from telesurg.scenario import ArmConfig, Scenario

SIDES = ("master", "slave")

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


def models_dir() -> Path:
    """The MJCF folder: telesurg/models once installed, models/ in a checkout."""
    here = Path(__file__).resolve().parent
    installed = here / "models"
    return installed if (installed / "scene.xml").is_file() else here.parent / "models"


def scene_path() -> Path:
    return models_dir() / "scene.xml"


@dataclass(frozen=True)
class ArmIds:
    """Addresses of one arm in the compiled model, resolved by name once."""

    qpos: tuple[int, int]
    qvel: tuple[int, int]
    ctrl: tuple[int, int]
    tip_body: int  # body whose centre of mass is the tip (xfrc_applied acts there)
    tip_site: int
    base: tuple[float, float]  # shoulder position in the world x-z plane (m)
    lengths: tuple[float, float]  # true (l1, l2) of the compiled arm (m)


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
        return self.master if side == "master" else self.slave

    def mjcf(self) -> str:
        """The compiled model as MJCF, self-contained (arms already attached)."""
        return self.spec.to_xml()


#: Bandwidth of the drawn tissue's servo at small timesteps (rad/s).
TISSUE_SERVO_BANDWIDTH = 100.0


def tissue_servo_gains(mass: float, timestep: float) -> tuple[float, float]:
    """(kp N/m, joint damping N s/m) of the tissue body's servo, critically damped.

    The bandwidth drops to 0.5 / timestep at large timesteps: the damping sits
    on the joint, which every integrator (Euler included) treats implicitly,
    and with omega dt <= 0.5 the explicit spring stays stable, so the
    decorative tissue never diverges before the arms would.
    """
    omega = min(TISSUE_SERVO_BANDWIDTH, 0.5 / timestep)
    return mass * omega * omega, 2.0 * mass * omega


def _apply_arm(spec: mujoco.MjSpec, prefix: str, arm: ArmConfig) -> None:
    link1, link2 = spec.body(f"{prefix}link1"), spec.body(f"{prefix}link2")
    link1.mass, link1.ipos = arm.m1, [arm.l1, 0.0, 0.0]
    link2.mass, link2.ipos = arm.m2, [arm.l2, 0.0, 0.0]
    link2.pos = [arm.l1, 0.0, 0.0]
    spec.geom(f"{prefix}link1").fromto = [0.0, 0.0, 0.0, arm.l1, 0.0, 0.0]
    spec.geom(f"{prefix}link2").fromto = [0.0, 0.0, 0.0, arm.l2, 0.0, 0.0]
    spec.geom(f"{prefix}tip").pos = [arm.l2, 0.0, 0.0]
    spec.site(f"{prefix}tip").pos = [arm.l2, 0.0, 0.0]


def build_plant(scenario: Scenario, scene: Path | None = None, nuserdata: int = 0) -> Plant:
    """Load the scene, apply the scenario, compile, and resolve ids.

    Args:
        nuserdata: size of MjData.userdata (the native engine keeps a run there).
    """
    spec = mujoco.MjSpec.from_file(str(scene or scene_path()))
    spec.nuserdata = nuserdata
    sim = scenario.simulation
    spec.option.timestep = sim.timestep
    spec.option.integrator = INTEGRATORS[sim.integrator]
    spec.option.gravity = [0.0, 0.0, -sim.gravity]
    for side in SIDES:
        _apply_arm(spec, f"{side}/", getattr(scenario, side))

    # The tissue sits under the slave tip's start, its surface at the tip
    # (unilateral contact adds the scenario's rest offset).
    slave = scenario.slave
    mount = np.asarray(spec.frame("slave/mount").pos, dtype=float)
    tip0 = tip_position(slave.q0, slave.l1, slave.l2)
    offset = scenario.tissue.surface_offset if scenario.tissue.contact == "unilateral" else 0.0
    spec.body("tissue").pos = [mount[0] + tip0[0], 0.0, mount[2] + tip0[1] + offset]
    kp, damping = tissue_servo_gains(spec.body("tissue").mass, sim.timestep)
    spec.actuator("tissue/drive").set_to_position(kp=kp, kv=0.0)
    spec.joint("tissue/heave").damping = [damping, 0.0, 0.0]  # MuJoCo 4: linear, then nonlinear terms

    home = spec.key("home")
    home.qpos = [*scenario.master.q0, *scenario.slave.q0, 0.0]
    home.qvel = [*scenario.master.dq0, *scenario.slave.dq0, 0.0]

    model = spec.compile()

    def arm_ids(side: str) -> ArmIds:
        joints = [model.joint(f"{side}/{j}") for j in ("shoulder", "elbow")]
        tip_body = model.body(f"{side}/link2").id
        tip_site = model.site(f"{side}/tip").id
        # xfrc_applied acts at the centre of mass: it must be the tip.
        if not np.allclose(model.body_ipos[tip_body], model.site_pos[tip_site], atol=1e-12):
            raise ValueError(f"{side}/link2's centre of mass is not at {side}/tip")
        base = model.body(f"{side}/link1").pos
        return ArmIds(
            qpos=(int(joints[0].qposadr[0]), int(joints[1].qposadr[0])),
            qvel=(int(joints[0].dofadr[0]), int(joints[1].dofadr[0])),
            ctrl=(model.actuator(f"{side}/shoulder").id, model.actuator(f"{side}/elbow").id),
            tip_body=tip_body,
            tip_site=tip_site,
            base=(float(base[0]), float(base[2])),
            lengths=(float(model.body_pos[tip_body][0]), float(model.body_ipos[tip_body][0])),
        )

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
            t.surface_offset if t.contact == "unilateral" else 0.0, nuserdata)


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
    names = [n for n in mujoco.mjtWarning.__members__ if n != "mjNWARNING"]
    counts = data.warning.number
    return [n for i, n in enumerate(names) if counts[i] > 0]


