"""The run's 3D scene in Foxglove's own schemas, for the 3D panel (replay and live).

Channels, protobuf with the schemas foxglove-sdk's typed channels write, on the
:class:`~telesurg.mcaplog.StateLogWriter`'s context (so the MCAP file and a
live WebSocket server on that context carry the same messages)::

    /telesurg/transforms  foxglove.FrameTransforms  every body, parent -> child, at scene_rate
    /telesurg/model       foxglove.SceneUpdate      the compiled model's geoms, tip markers and the
                                                    labels, locked to their bodies; once per second
                                                    of sim time, so a late viewer or a seek finds them
    /telesurg/scene       foxglove.SceneUpdate      force arrows and the slave's commanded tip, at scene_rate
    /telesurg/events      foxglove.Log              run start and end, contact made or lost, divergence

and two small derived signals a Plot panel cannot compute from /telesurg/state,
JSON at scene_rate (the network and tissue layouts in docs/ plot them)::

    /telesurg/network     telesurg.Network          per direction, packets sent and lost so far (a loss
                                                    is a NaN draw of the channel's plan, decided by the
                                                    same kernel the engines run); built-in channel only
    /telesurg/tissue      telesurg.Tissue           |F_e| and metrics.force_limit, a constant to plot
                                                    against it, and whether it is above

Frames are MuJoCo body names (``world``, ``master/link1``, ...); log_time and
every timestamp are sim time. Arrows, as in the video (:mod:`telesurg.force_arrows`):
the force acting on each tip, F_h on the master tip (green) and -F_e, the
tissue's push back, on the slave tip (blue), FORCE_SCALE metres per newton.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterator

import foxglove
import mujoco
import numpy as np
import orjson
from foxglove.channels import FrameTransformsChannel, LogChannel, SceneUpdateChannel
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    LinePrimitive,
    Log,
    LogLevel,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from telesurg.engine.rows import Sample
from telesurg.force_arrows import (
    FORCE_SCALE,
    OPERATOR_FORCE_COLOUR,
    TISSUE_FORCE_COLOUR,
    arrow_segment,
)
from telesurg.model import SIDES, Plant
from telesurg.network import channel as packets
from telesurg.network.plan import plan_direction
from telesurg.scenario import Scenario

TRANSFORMS_TOPIC = "/telesurg/transforms"
MODEL_TOPIC = "/telesurg/model"
SCENE_TOPIC = "/telesurg/scene"
EVENTS_TOPIC = "/telesurg/events"
_dumps = orjson.dumps
NETWORK_TOPIC = "/telesurg/network"
NETWORK_SCHEMA_NAME = "telesurg.Network"
TISSUE_TOPIC = "/telesurg/tissue"
TISSUE_SCHEMA_NAME = "telesurg.Tissue"
WORLD_FRAME = "world"

MODEL_PERIOD = 1.0  # s of sim time between two /telesurg/model messages
SIDE_COLOURS = {"master": (0.25, 0.55, 1.0, 0.45), "slave": (1.0, 0.55, 0.1, 0.45)}
COMMAND_COLOUR = (0.85, 0.3, 0.95, 0.8)
LABEL_COLOUR = (1.0, 1.0, 1.0, 1.0)
# Thicker than the 3D panel's frame axes (which are red, green and blue too), so a force arrow is
# not mistaken for an axis; a 5 N force is still a visible 5 cm arrow with a 1.75 cm head.
ARROW_SHAFT_DIAMETER = 0.02  # m
ARROW_HEAD_DIAMETER = 0.05  # m
ARROW_HEAD_LENGTH = 0.05  # m, at most; 35% of a short arrow
TIP_MARKER_DIAMETER = 0.075  # m, translucent, around the tip geom
DEFAULT_GEOM_RGBA = (0.5, 0.5, 0.5, 1.0)  # MuJoCo's: a geom rgba other than this beats its material's


def _count(what: str) -> dict:
    return {"type": "integer", "description": what}


_DIRECTION_SCHEMA = {
    "type": "object",
    "properties": {"sent": _count("packets sent up to and including this step"),
                   "lost": _count("of those, packets lost (never delivered)")},
    "required": ["sent", "lost"],
}
NETWORK_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": NETWORK_SCHEMA_NAME,
    "description": "Derived from the channel's plan: the packets each direction has sent and lost so far",
    "type": "object",
    "properties": {"t": {"type": "number", "description": "sim time, s"},
                   "forward": _DIRECTION_SCHEMA, "backward": _DIRECTION_SCHEMA},
    "required": ["t", "forward", "backward"],
}
TISSUE_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": TISSUE_SCHEMA_NAME,
    "description": "Derived from /telesurg/state: the tissue force's magnitude against metrics.force_limit",
    "type": "object",
    "properties": {"t": {"type": "number", "description": "sim time, s"},
                   "force": {"type": "number", "description": "|F_e|, N"},
                   "force_limit": {"type": "number", "description": "metrics.force_limit, N (a constant)"},
                   "above_limit": {"type": "number", "description": "1 when |F_e| > force_limit, else 0"}},
    "required": ["t", "force", "force_limit", "above_limit"],
}


def _json_channel(topic: str, name: str, schema: dict, context: foxglove.Context) -> foxglove.Channel:
    return foxglove.Channel(topic, message_encoding="json", context=context,
                            schema=foxglove.Schema(name=name, encoding="jsonschema",
                                                   data=orjson.dumps(schema)))


class PacketCounts:
    """Packets one direction of the built-in channel sends and loses, by step, from its plan alone.

    A packet is lost where :func:`telesurg.network.channel.packet_delay` (the
    kernel both engines call) says so, so the counts are the engine's own.
    """

    def __init__(self, scenario: Scenario, direction: str) -> None:
        plan = plan_direction(scenario, direction, 0)  # the minimum delay does not decide a loss
        self.period = int(plan.params[packets.PERIOD])
        # A packet is lost where its draw is NaN (packet_delay's rule; a trace is cycled): vectorised,
        # as an hour at 1 kHz is 3.6 million packets.
        self.lost_steps = np.zeros(0, dtype=np.int64)
        if plan.draws.size:
            count = scenario.steps // self.period + 1
            lost = np.isnan(plan.draws[np.arange(count) % plan.draws.size])
            self.lost_steps = np.nonzero(lost)[0].astype(np.int64) * self.period
        self._lost_list = self.lost_steps.tolist()  # bisect on a list: numpy's searchsorted costs ~5 us a call

    def at(self, step: int) -> dict[str, int]:
        """Sent and lost by step ``step`` (its own send included)."""
        return {"sent": step // self.period + 1, "lost": bisect.bisect_right(self._lost_list, step)}


class FoxgloveScene:
    """Writes the 3D scene of one run; call :meth:`write` with every sample the loop makes."""

    def __init__(self, context: foxglove.Context, plant: Plant, scenario: Scenario) -> None:
        self.plant = plant
        self.messages = 0
        self._every = scenario.scene_every
        self._pending: list[str] = []  # events for t = 0, logged with the first sample
        self._transforms = FrameTransformsChannel(TRANSFORMS_TOPIC, context=context)
        self._model_channel = SceneUpdateChannel(MODEL_TOPIC, context=context)
        self._scene = SceneUpdateChannel(SCENE_TOPIC, context=context)
        self._events = LogChannel(EVENTS_TOPIC, context=context)
        self._counts = None
        self._network = None
        if scenario.channel.model == "packets":  # a user's own channel has no plan to count from
            self._counts = (PacketCounts(scenario, "forward"), PacketCounts(scenario, "backward"))
            self._network = _json_channel(NETWORK_TOPIC, NETWORK_SCHEMA_NAME, NETWORK_SCHEMA, context)
        self._force_limit = scenario.metrics.force_limit
        self._tissue = _json_channel(TISSUE_TOPIC, TISSUE_SCHEMA_NAME, TISSUE_SCHEMA, context)
        model = plant.model
        self._data = mujoco.MjData(model)
        self._joint_frames = joint_frames(model)
        self._bodies = [(b, int(model.body_parentid[b]), body_name(model, b),
                         body_name(model, int(model.body_parentid[b]))) for b in range(1, model.nbody)]
        self._model_update = SceneUpdate(entities=list(model_entities(plant)))
        self._next_model_t = 0.0
        self._arms = {side: plant.arm(side) for side in SIDES}
        # Arrows start on the tip ball, on the camera side (-y) by the link's radius, like the video's.
        self._tip_radii = {side: geom_radius(model, f"{side}/tip") for side in SIDES}
        self._link_radii = {side: geom_radius(model, f"{side}/link2") if self._arms[side].planar else 0.0
                            for side in SIDES}

    def write(self, s: Sample) -> None:
        """Log what this step owes: the scene and the derived signals every scene_every steps."""
        if self._pending:
            for message in self._pending:
                self.event(0.0, message)
            self._pending.clear()
        if s.step % self._every:
            return
        stamp = round(s.t * 1e9)
        self._derived(s, stamp)
        if s.t >= self._next_model_t:
            self._model_channel.log(self._model_update, log_time=stamp)
            self._next_model_t += MODEL_PERIOD
            self.messages += 1
        self._transforms.log(self._frame_transforms(s, stamp), log_time=stamp)
        self._scene.log(self._dynamic_update(s, stamp), log_time=stamp)
        self.messages += 2

    def _derived(self, s: Sample, stamp: int) -> None:
        """/telesurg/tissue and /telesurg/network, at the 3D scene's rate (plots need no more)."""
        force = force_length(s.tissue_force)
        # The SDK's Rust log calls (as mcaplog's): the Python wrapper costs as much again.
        self._tissue.base.log(_dumps({"t": s.t, "force": force, "force_limit": self._force_limit,
                                      "above_limit": 1.0 if force > self._force_limit else 0.0}), stamp, None)
        self.messages += 1
        if self._counts is not None:
            forward, backward = self._counts
            step = s.step
            self._network.base.log(_dumps({"t": s.t, "forward": forward.at(step), "backward": backward.at(step)}),
                                   stamp, None)
            self.messages += 1

    def announce(self, message: str) -> None:
        """An event at t = 0, logged after the first sample (/telesurg/state stays the first channel)."""
        self._pending.append(message)

    def event(self, t: float, message: str, level: LogLevel = LogLevel.Info) -> None:
        """One line on /telesurg/events at sim time t."""
        stamp = round(t * 1e9)
        self._events.log(Log(timestamp=timestamp(stamp), level=level, message=message, name="telesurg"),
                         log_time=stamp)
        self.messages += 1

    def close(self) -> None:
        """Close the scene's channels (transforms, model, scene, events, tissue, network)."""
        for channel in (self._transforms, self._model_channel, self._scene, self._events, self._tissue,
                        self._network):
            if channel is not None:
                channel.close()

    def _frame_transforms(self, s: Sample, stamp: int) -> FrameTransforms:
        if self._joint_frames is not None:
            return self._joint_transforms(s, stamp)
        return self._kinematic_transforms(s, stamp)

    def _joint_transforms(self, s: Sample, stamp: int) -> FrameTransforms:
        """Each body in its parent from its own joint alone (see joint_frames): no kinematics needed."""
        ts = timestamp(stamp)
        qpos = s.row
        offset = s.layout.offsets["qpos"]
        transforms = []
        for child_name, parent_name, kind, address, pos, quat, axis in self._joint_frames:
            q = qpos[offset + address] if kind >= 0 else 0.0
            position, quaternion = joint_local_pose(kind, q, pos, quat, axis)
            transforms.append(FrameTransform(
                timestamp=ts, parent_frame_id=parent_name, child_frame_id=child_name,
                translation=Vector3(x=position[0], y=position[1], z=position[2]),
                rotation=Quaternion(x=quaternion[1], y=quaternion[2], z=quaternion[3], w=quaternion[0])))
        return FrameTransforms(transforms=transforms)

    def _kinematic_transforms(self, s: Sample, stamp: int) -> FrameTransforms:
        data = self._data
        data.qpos[:] = s.qpos
        mujoco.mj_kinematics(self.plant.model, data)
        xpos, xquat, xmat = data.xpos.tolist(), data.xquat.tolist(), data.xmat.tolist()
        ts = timestamp(stamp)
        transforms = []
        for child, parent, child_name, parent_name in self._bodies:
            position, quaternion = local_pose(xpos[parent], xmat[parent], xquat[parent], xpos[child],
                                              xquat[child])
            transforms.append(FrameTransform(
                timestamp=ts, parent_frame_id=parent_name, child_frame_id=child_name,
                translation=Vector3(x=position[0], y=position[1], z=position[2]),
                rotation=foxglove_quaternion(quaternion)))
        return FrameTransforms(transforms=transforms)

    def _dynamic_update(self, s: Sample, stamp: int) -> SceneUpdate:
        ts = timestamp(stamp)
        master, slave = self._arms["master"], self._arms["slave"]
        master_tip = tip_to_world(master, s.tip_master)
        slave_tip = tip_to_world(slave, s.tip_slave)
        # Where the slave is told to go: the master's tip as it arrives, T_f late,
        # drawn relative to the slave's shoulder (the arms are driven joint to joint).
        command = tip_to_world(slave, s.remote_tip)
        on_master = force_to_world(s.operator_force)
        on_slave = tuple(-v for v in force_to_world(s.tissue_force))  # tip_forces': F_h master, -F_e slave
        arrows = {"operator_force": ("master", master_tip, on_master, OPERATOR_FORCE_COLOUR),
                  "tissue_force": ("slave", slave_tip, on_slave, TISSUE_FORCE_COLOUR)}
        entities = []
        for name, (side, tip, force, colour) in arrows.items():
            segment = arrow_segment(tip, self._tip_radii[side], force, self._link_radii[side])
            entities.append(SceneEntity(timestamp=ts, frame_id=WORLD_FRAME, id=f"forces/{name}",
                                        arrows=[] if segment is None else [arrow_primitive(segment[0], force,
                                                                                           colour)]))
        entities.append(SceneEntity(
            timestamp=ts, frame_id=WORLD_FRAME, id="slave/command",
            spheres=[SpherePrimitive(pose=pose(command), size=_COMMAND_SIZE, color=_COMMAND_COLOUR)],
            lines=[LinePrimitive(pose=_ORIGIN_POSE, thickness=0.006,
                                 points=[Point3(x=a, y=b, z=c) for a, b, c in (slave_tip, command)],
                                 color=_COMMAND_COLOUR)]))
        return SceneUpdate(entities=entities)


def model_entities(plant: Plant) -> Iterator[SceneEntity]:
    """The compiled model drawn as Foxglove primitives: one entity per body with geoms, plus markers.

    Geom types sphere, ellipsoid, capsule, cylinder, box and plane are drawn
    (meshes, height fields and SDFs are not); colours follow MuJoCo's rule:
    the geom's rgba if set, else its material's.
    """
    model = plant.model
    by_body: dict[int, dict[str, list]] = {}
    for g in range(model.ngeom):
        parts = by_body.setdefault(int(model.geom_bodyid[g]), {"spheres": [], "cylinders": [], "cubes": []})
        for kind, primitive in geom_primitives(model, g):
            parts[kind].append(primitive)
    stamp = timestamp(0)
    for body, parts in by_body.items():
        frame = body_name(model, body)
        yield SceneEntity(timestamp=stamp, frame_id=frame, id=f"model/{frame}", frame_locked=True, **parts)
    for side in SIDES:
        arm = plant.arm(side)
        site_pos = model.site_pos[arm.tip_site].tolist()
        label = ((arm.base[0], -0.15, arm.base[1] + 0.12) if arm.planar else
                 (arm.mount[0], arm.mount[1] - 0.15, arm_top(plant, side) + 0.08))
        d = TIP_MARKER_DIAMETER
        yield SceneEntity(timestamp=stamp, frame_id=body_name(model, int(model.site_bodyid[arm.tip_site])),
                          id=f"{side}/tip_marker", frame_locked=True,
                          spheres=[SpherePrimitive(pose=pose(site_pos), size=Vector3(x=d, y=d, z=d),
                                                   color=color(SIDE_COLOURS[side]))])
        yield SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id=f"{side}/label", frame_locked=True,
                          texts=[TextPrimitive(pose=pose(label),
                                               billboard=True, font_size=0.1, text=side,
                                               color=color(LABEL_COLOUR))])


def geom_primitives(model: mujoco.MjModel, g: int) -> list[tuple[str, object]]:
    """(kind, primitive) pairs drawing geom g in its body's frame; [] for types not drawn."""
    kind = int(model.geom_type[g])
    size = model.geom_size[g].tolist()
    position, quaternion = model.geom_pos[g].tolist(), model.geom_quat[g].tolist()
    rgba = geom_colour(model, g)
    at = Pose(position=vector(position), orientation=foxglove_quaternion(quaternion))
    types = mujoco.mjtGeom
    if kind == types.mjGEOM_SPHERE:
        return [("spheres", SpherePrimitive(pose=at, size=vector([2 * size[0]] * 3), color=color(rgba)))]
    if kind == types.mjGEOM_ELLIPSOID:
        return [("spheres", SpherePrimitive(pose=at, size=vector([2 * v for v in size]), color=color(rgba)))]
    if kind == types.mjGEOM_BOX:
        return [("cubes", CubePrimitive(pose=at, size=vector([2 * v for v in size]), color=color(rgba)))]
    if kind == types.mjGEOM_PLANE:
        # An infinite plane (size 0) is drawn 20 m wide; a plane is 1 mm thin.
        x, y = (size[0] or 10.0), (size[1] or 10.0)
        return [("cubes", CubePrimitive(pose=at, size=vector((2 * x, 2 * y, 0.001)), color=color(rgba)))]
    if kind in (types.mjGEOM_CYLINDER, types.mjGEOM_CAPSULE):
        radius, half = size[0], size[1]
        out: list[tuple[str, object]] = [("cylinders", CylinderPrimitive(
            pose=at, size=vector((2 * radius, 2 * radius, 2 * half)), bottom_scale=1.0, top_scale=1.0,
            color=color(rgba)))]
        if kind == types.mjGEOM_CAPSULE:  # a cylinder with a sphere at each end of its z axis
            for end in (-half, half):
                centre = [p + o for p, o in zip(position, rotate(quaternion, (0.0, 0.0, end)))]
                out.append(("spheres", SpherePrimitive(
                    pose=Pose(position=vector(centre), orientation=foxglove_quaternion(quaternion)),
                    size=vector([2 * radius] * 3), color=color(rgba))))
        return out
    return []


def geom_colour(model: mujoco.MjModel, g: int) -> tuple[float, float, float, float]:
    """A geom's RGBA: its own, or its material's when the geom keeps MuJoCo's default colour."""
    rgba = tuple(model.geom_rgba[g].tolist())
    material = int(model.geom_matid[g])
    if material >= 0 and np.allclose(rgba, DEFAULT_GEOM_RGBA):
        return tuple(model.mat_rgba[material].tolist())
    return rgba


def geom_radius(model: mujoco.MjModel, name: str) -> float:
    """size[0] of the named geom (a sphere's or capsule's radius), 0 if the model has none."""
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    return float(model.geom_size[g][0]) if g >= 0 else 0.0


def body_name(model: mujoco.MjModel, body: int) -> str:
    """A body's frame name: its MuJoCo name, ``world`` for body 0, else ``body<id>``."""
    return model.body(body).name or (WORLD_FRAME if body == 0 else f"body{body}")


def timestamp(nanoseconds: int) -> Timestamp:
    """A Foxglove Timestamp of ``nanoseconds`` (sim time, ns)."""
    return Timestamp(nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000)


def vector(v) -> Vector3:
    """A Foxglove Vector3 of the first three entries of ``v``."""
    return Vector3(x=v[0], y=v[1], z=v[2])


_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


def pose(position) -> Pose:
    """A Foxglove Pose at ``position`` (m), unrotated."""
    return Pose(position=vector(position), orientation=_IDENTITY)


def color(rgba) -> Color:
    """A Foxglove Color of ``rgba`` (four floats in [0, 1])."""
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


_COMMAND_SIZE = Vector3(x=0.05, y=0.05, z=0.05)
_COMMAND_COLOUR = color(COMMAND_COLOUR)
_ORIGIN_POSE = Pose(position=Vector3(x=0.0, y=0.0, z=0.0), orientation=_IDENTITY)


def foxglove_quaternion(wxyz) -> Quaternion:
    """MuJoCo's (w, x, y, z) as Foxglove's x, y, z, w message."""
    return Quaternion(x=wxyz[1], y=wxyz[2], z=wxyz[3], w=wxyz[0])


def arm_top(plant: Plant, side: str) -> float:
    """The height of the arm's highest body at the scenario's start (m): where its label floats."""
    model = plant.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_kinematics(model, data)
    bodies = [b for b in range(1, model.nbody) if body_name(model, b).startswith(f"{side}/")]
    return max(float(data.xpos[b][2]) for b in bodies)


def arrow_primitive(tail, force, rgba) -> ArrowPrimitive:
    """An arrow from tail along a world force (x, y, z), FORCE_SCALE m/N long."""
    length = force_length(force) * FORCE_SCALE
    head = min(ARROW_HEAD_LENGTH, 0.35 * length)
    return ArrowPrimitive(pose=Pose(position=vector(tail), orientation=foxglove_quaternion(
        arrow_quaternion(force))), shaft_length=length - head, shaft_diameter=ARROW_SHAFT_DIAMETER,
        head_length=head, head_diameter=ARROW_HEAD_DIAMETER, color=color(rgba))


# -- pure maths: arm plane to world, quaternions (w, x, y, z, MuJoCo's order) --


def arm_plane_to_world(base: tuple[float, float], point: tuple[float, float]) -> tuple[float, float, float]:
    """A point in an arm's plane (horizontal, vertical, from its shoulder) in the world (the x-z plane)."""
    return (base[0] + point[0], 0.0, base[1] + point[1])


def tip_to_world(arm, point) -> tuple[float, float, float]:
    """A logged tip (planar2: its plane from the shoulder; else from the mount, world axes) in the world."""
    if len(point) == 2:
        return arm_plane_to_world(arm.base, point)
    return (arm.mount[0] + point[0], arm.mount[1] + point[1], arm.mount[2] + point[2])


def force_to_world(force) -> tuple[float, float, float]:
    """A logged force in world axes: planar2's plane (horizontal, vertical) is the world's x-z plane."""
    return (force[0], 0.0, force[1]) if len(force) == 2 else (force[0], force[1], force[2])


def force_length(force) -> float:
    """The Euclidean norm of a force (N), any number of components."""
    return math.hypot(*force)


def arrow_quaternion(direction) -> tuple[float, float, float, float]:
    """The rotation taking +x (a Foxglove arrow's axis) to the direction (dx, dy, dz); about world y
    when dy = 0, as every planar2 force (then exactly the angle atan2(-dz, dx))."""
    dx, dy, dz = direction
    if dy == 0.0:
        angle = math.atan2(-dz, dx)  # about +y, x turns towards -z
        return (math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0)
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    ux, uy, uz = dx / length, dy / length, dz / length
    w = 1.0 + ux  # the half-way rotation between +x and u: (1 + x . u, x cross u), normalised
    if w < 1e-12:
        return (0.0, 0.0, 0.0, 1.0)  # u = -x: half a turn about z
    qx, qy, qz = 0.0, -uz, uy
    norm = math.sqrt(w * w + qy * qy + qz * qz)
    return (w / norm, qx / norm, qy / norm, qz / norm)


def quaternion_multiply(a, b) -> tuple[float, float, float, float]:
    """The Hamilton product a b of quaternions (w, x, y, z, MuJoCo's order)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def conjugate(q) -> tuple[float, float, float, float]:
    """The conjugate of the quaternion q (w, x, y, z): its inverse when q is a unit quaternion."""
    return (q[0], -q[1], -q[2], -q[3])


def rotate(q, v) -> tuple[float, float, float]:
    """v rotated by the unit quaternion q."""
    _, x, y, z = quaternion_multiply(quaternion_multiply(q, (0.0, *v)), conjugate(q))
    return (x, y, z)


HINGE, SLIDE, FIXED = 0, 1, -1


def joint_frames(model: mujoco.MjModel):
    """Per body (not world): (name, parent name, joint kind, qpos address, pos, quat, axis), when every
    body moves in its parent by at most one hinge or slide joint through its origin; else None.

    Then a body's pose in its parent is its offset (body_pos, body_quat) composed with its joint's
    rotation about, or translation along, the joint axis (MuJoCo's own rule for such a body)."""
    frames = []
    for b in range(1, model.nbody):
        count, first = int(model.body_jntnum[b]), int(model.body_jntadr[b])
        pos, quat = tuple(model.body_pos[b].tolist()), tuple(model.body_quat[b].tolist())
        names = (body_name(model, b), body_name(model, int(model.body_parentid[b])))
        if count == 0:
            frames.append((*names, FIXED, 0, pos, quat, (0.0, 0.0, 0.0)))
            continue
        kind = int(model.jnt_type[first])
        if count > 1 or kind not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE) \
                or np.any(model.jnt_pos[first] != 0.0):
            return None
        frames.append((*names, HINGE if kind == mujoco.mjtJoint.mjJNT_HINGE else SLIDE,
                       int(model.jnt_qposadr[first]), pos, quat, tuple(model.jnt_axis[first].tolist())))
    return frames


def joint_local_pose(kind: int, q: float, pos, quat, axis):
    """(position, quaternion w x y z) of a body in its parent after its one joint moved by q."""
    if kind == HINGE:
        half = 0.5 * q
        sh = math.sin(half)
        return pos, quaternion_multiply(quat, (math.cos(half), axis[0] * sh, axis[1] * sh, axis[2] * sh))
    if kind == SLIDE:
        moved = rotate(quat, (axis[0] * q, axis[1] * q, axis[2] * q))
        return (pos[0] + moved[0], pos[1] + moved[1], pos[2] + moved[2]), quat
    return pos, quat


def local_pose(parent_pos, parent_mat, parent_quat, child_pos, child_quat):
    """The child's pose in its parent's frame from both world poses, with the parent's rotation matrix
    (MuJoCo's row-major xmat): R^T (x_child - x_parent), conj(q_parent) q_child. Same as relative_pose,
    in the arithmetic a scene update can afford."""
    dx, dy, dz = child_pos[0] - parent_pos[0], child_pos[1] - parent_pos[1], child_pos[2] - parent_pos[2]
    m = parent_mat
    position = (m[0] * dx + m[3] * dy + m[6] * dz, m[1] * dx + m[4] * dy + m[7] * dz,
                m[2] * dx + m[5] * dy + m[8] * dz)
    aw, ax, ay, az = parent_quat[0], -parent_quat[1], -parent_quat[2], -parent_quat[3]
    bw, bx, by, bz = child_quat
    return position, (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                      aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def relative_pose(parent_pos, parent_quat, child_pos, child_quat):
    """The child's pose in its parent's frame, from both world poses: (position, quaternion)."""
    inverse = conjugate(parent_quat)
    offset = (child_pos[0] - parent_pos[0], child_pos[1] - parent_pos[1], child_pos[2] - parent_pos[2])
    return rotate(inverse, offset), quaternion_multiply(inverse, child_quat)
