"""Arm files: an MJCF chain of hinge and slide joints with a motor each and a site ``tip``, read and checked.

What an arm file must be (docs/tutorials/own-arm.md), each rule refused in one line that
names the file and the fix (:class:`ArmFileError`, exit status 2 at the CLI):

- an MJCF file MuJoCo reads and compiles on its own;
- one root body in its worldbody, holding the whole arm (it is attached
  under ``master/`` or ``slave/`` by that body);
- joints of type hinge or slide only (no ball, no free joint);
- every joint driven by exactly one ``<motor>`` on that joint (a torque or
  force, gear scalar), and no other actuator;
- a site named ``tip`` in the arm; an instrument with a remote centre of
  motion also names a site ``rcm``;
- no equality constraints and no gravity compensation.

Joints need not all lie on the path to the tip: a jaw or a gripper may hang
on a branch. Everything the engine needs -- n, the joints' addresses, limits
and torque limits, the moving bodies and their inertial parameters -- is read
from the compiled model by :class:`ArmStructure`, never written by hand.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from telesurg.arms import chain

HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)
_JOINT_KINDS = {int(mujoco.mjtJoint.mjJNT_BALL): "ball", int(mujoco.mjtJoint.mjJNT_FREE): "free"}


class ArmFileError(ValueError):
    """An arm file telesurg cannot use; the message is one line naming the file and the fix."""


def _first_line(text: str) -> str:
    lines = [line.strip() for line in str(text).splitlines() if line.strip()]
    return lines[0] if lines else "unreadable"


def _mujoco_message(exc: Exception) -> str:
    """MuJoCo's compiler error in one line: its first line, with the element and line number if given."""
    text = str(exc)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    where = next((line for line in lines[1:] if line.startswith(("Element", "line", "Line"))), "")
    if not where and len(lines) > 1 and lines[0].startswith("XML parse error"):  # tinyxml2's detail line
        where = lines[1]
    return lines[0] + (f" ({where})" if where else "") if lines else type(exc).__name__


def read_spec(path: Path) -> mujoco.MjSpec:
    """The arm file as an MjSpec; ArmFileError with MuJoCo's own message, in one line."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo raises ValueError for a parse error; anything else is unreadable too
        raise ArmFileError(f"arm file {path}: MuJoCo cannot read it: {_mujoco_message(exc)}") from None


@dataclass(frozen=True)
class ArmFile:
    """A checked arm file: where it is and what its root body is called."""

    path: Path
    root: str  # the one body of its worldbody, attached under master/ and slave/
    n: int
    joint_names: tuple[str, ...]
    home: tuple[float, ...]  # the keyframe "home", or the joints' zero clipped into their ranges
    has_rcm: bool
    root_offset: tuple[float, float, float]  # the root body's pos in the file (m)
    slides: tuple[bool, ...] = ()  # per joint: a slide (its q in m, its tau in N), else a hinge (rad, N m)

    def units(self, hinge: str = "rad") -> tuple[str, ...]:
        """Each joint's unit: ``hinge`` (rad, rad/s, N m) for a hinge, its metric twin for a slide."""
        slide = {"rad": "m", "rad/s": "m/s", "rad/s^2": "m/s^2", "N m": "N"}.get(hinge, hinge)
        return tuple(slide if is_slide else hinge for is_slide in self.slides)

    def unit_label(self, hinge: str = "rad") -> str:
        """How a vector over the joints is labelled: "rad", or "rad; joint 3 in m" with a slide."""
        units = self.units(hinge)
        others = [f"{j + 1}" for j, unit in enumerate(units) if unit != hinge]
        if not others:
            return hinge
        return f"{hinge}; joint{'s' if len(others) > 1 else ''} {', '.join(others)} in {units[int(others[0]) - 1]}"


_CHECKED: dict[tuple, ArmFile] = {}
_CHECKED_LOCK = threading.Lock()


def check_arm_file(path: str | Path) -> ArmFile:
    """Read and check an arm file against the rules of the module docstring (cached by path and mtime)."""
    p = Path(path)
    try:
        stat = p.stat()
    except OSError as exc:
        raise ArmFileError(f"arm file {p}: cannot read it ({exc.strerror or type(exc).__name__})") from None
    if not p.is_file():
        raise ArmFileError(f"arm file {p}: is not a regular file; give an MJCF (.xml) arm file")
    key = (str(p.resolve()), stat.st_mtime_ns, stat.st_size)
    with _CHECKED_LOCK:
        known = _CHECKED.get(key)
    if known is not None:
        return known
    checked = _check(p)
    with _CHECKED_LOCK:
        _CHECKED[key] = checked
    return checked


_SPEC_KINDS = {mujoco.mjtJoint.mjJNT_BALL: "ball", mujoco.mjtJoint.mjJNT_FREE: "free"}


def _check(p: Path) -> ArmFile:
    spec = read_spec(p)
    for joint in spec.joints:  # before compiling: MuJoCo's own complaint about them would say less
        if joint.type in _SPEC_KINDS:
            raise ArmFileError(f"arm file {p}: joint {joint.name or '(unnamed)'!r} is a {_SPEC_KINDS[joint.type]} "
                               "joint; an arm's joints must be hinge or slide")
    try:
        model = spec.compile()
    except Exception as exc:
        raise ArmFileError(f"arm file {p}: MuJoCo cannot compile it: {_mujoco_message(exc)}") from None
    roots = [b for b in range(1, model.nbody) if model.body_parentid[b] == 0]
    if len(roots) != 1:
        raise ArmFileError(f"arm file {p}: its worldbody holds {len(roots)} bodies; an arm file holds exactly one "
                           "root body, with the whole arm inside it")
    root = roots[0]
    if model.njnt == 0:
        raise ArmFileError(f"arm file {p}: has no joints; an arm is a chain of hinge and slide joints")
    for j in range(model.njnt):
        kind = int(model.jnt_type[j])
        if kind in _JOINT_KINDS:
            raise ArmFileError(f"arm file {p}: joint {model.joint(j).name or j!r} is a {_JOINT_KINDS[kind]} joint; "
                               "an arm's joints must be hinge or slide")
    if model.neq:
        raise ArmFileError(f"arm file {p}: has {model.neq} equality constraint(s); an arm is a plain chain "
                           "(model a parallelogram as a serial chain about the remote centre)")
    if np.any(model.body_gravcomp != 0.0):
        raise ArmFileError(f"arm file {p}: has gravcomp on a body; telesurg's laws compensate gravity themselves")
    motors = {}
    for a in range(model.nu):
        name = model.actuator(a).name or f"#{a}"
        motor = (model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
                 and model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE
                 and model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
                 and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE)
        if not motor:
            raise ArmFileError(f"arm file {p}: actuator {name!r} is not a <motor> on a joint; each joint is driven "
                               "by one motor (a torque or force), and nothing else")
        joint = int(model.actuator_trnid[a, 0])
        if joint in motors:
            raise ArmFileError(f"arm file {p}: joint {model.joint(joint).name!r} has two motors ({motors[joint]!r} "
                               f"and {name!r}); give each joint exactly one")
        motors[joint] = name
    for j in range(model.njnt):
        if j not in motors:
            raise ArmFileError(f"arm file {p}: joint {model.joint(j).name or j!r} has no actuator; add "
                               f"<motor joint=\"{model.joint(j).name}\" .../> to its <actuator> section")
    try:
        tip = model.site("tip")
    except KeyError:
        raise ArmFileError(f"arm file {p}: has no site named \"tip\"; add <site name=\"tip\"/> at the tool tip") \
            from None
    del tip
    names = tuple(model.joint(j).name or f"joint{j}" for j in range(model.njnt))
    home = _home(model)
    has_rcm = any(model.site(s).name == "rcm" for s in range(model.nsite))
    return ArmFile(p.resolve(), model.body(root).name, model.njnt, names, home, has_rcm,
                   tuple(float(v) for v in model.body_pos[root]),
                   tuple(bool(model.jnt_type[j] == SLIDE) for j in range(model.njnt)))


def _home(model: mujoco.MjModel) -> tuple[float, ...]:
    """The keyframe ``home`` if the file has one, else every joint at 0, clipped into its range."""
    for k in range(model.nkey):
        if model.key(k).name == "home":
            return tuple(float(v) for v in model.key_qpos[k])
    q = np.zeros(model.nq)
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            low, high = model.jnt_range[j]
            q[model.jnt_qposadr[j]] = min(max(0.0, low), high)
    return tuple(q.tolist())


# -- the structure the kernels read -------------------------------------------------------------

def body_parameters(model: mujoco.MjModel, body: int) -> np.ndarray:
    """The 10 standard inertial parameters of a body, in its own frame (telesurg.arms.chain's order).

    [m, m c, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], I about the body frame's origin: MuJoCo's principal
    inertia rotated by body_iquat, then moved from the centre of mass by the parallel-axis theorem.
    """
    mass = float(model.body_mass[body])
    c = np.asarray(model.body_ipos[body], dtype=float)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.body_iquat[body])
    rotation = rotation.reshape(3, 3)
    at_com = rotation @ np.diag(model.body_inertia[body]) @ rotation.T
    at_origin = at_com + mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), at_origin[0, 0], at_origin[0, 1], at_origin[1, 1], at_origin[0, 2],
                     at_origin[1, 2], at_origin[2, 2]])


def torque_limit(model: mujoco.MjModel, actuator: int) -> float:
    """The largest torque magnitude (N m, or N for a slide) the motor can apply: its ctrlrange times its gear,
    its forcerange and its joint's actuatorfrcrange, whichever is tightest; inf when none is set."""
    limit = math.inf
    gear = abs(float(model.actuator_gear[actuator, 0]))
    if model.actuator_ctrllimited[actuator]:
        limit = min(limit, gear * float(np.max(np.abs(model.actuator_ctrlrange[actuator]))))
    if model.actuator_forcelimited[actuator]:
        limit = min(limit, float(np.max(np.abs(model.actuator_forcerange[actuator]))))
    joint = int(model.actuator_trnid[actuator, 0])
    if model.jnt_actfrclimited[joint]:
        limit = min(limit, float(np.max(np.abs(model.jnt_actfrcrange[joint]))))
    return limit


@dataclass(frozen=True)
class ArmStructure:
    """One arm in a compiled model (the scene under a prefix, or its file alone): what the kernels read.

    Joints are in the model's dof order; ``parent`` is each joint's parent joint in the arm (-1 at
    the root); ``bodies`` are the arm's moving bodies with mass, the ones theta parameterises, each
    with the last joint on its path (``last``).
    """

    prefix: str
    n: int
    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    qpos: tuple[int, ...]
    dofs: tuple[int, ...]
    kinds: tuple[int, ...]
    parent: tuple[int, ...]
    ctrl: tuple[int, ...]
    limits: tuple[float, ...]  # torque limits, inf where none
    ranges: tuple[tuple[float, float], ...]  # joint ranges, (-inf, inf) where unlimited
    bodies: tuple[int, ...]
    last: tuple[int, ...]
    tip_site: int
    tip_body: int
    tip_dof: int  # the last joint on the tip's path
    rcm_site: int  # -1 without one
    base: tuple[float, float, float]  # the root body's parent frame origin in the world: the mount (m)
    gravity: float  # m/s^2, along -z
    theta: tuple[float, ...]  # the compiled model's true parameters, chain.theta_size(n, len(bodies))

    @classmethod
    def of(cls, model: mujoco.MjModel, prefix: str, root: str,
           root_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> ArmStructure:
        """The arm whose root body is ``prefix + root``; ``root_offset`` is that body's pos in its own file,
        so that ``base``, the file's origin in the world, is where the arm was mounted."""
        root_id = model.body(prefix + root).id
        if int(model.body_parentid[root_id]) != 0:
            raise ValueError(f"{prefix + root} is not a child of the world: an arm is mounted on the world")
        subtree = [b for b in range(model.nbody) if _inside(model, b, root_id)]
        joints = [j for j in range(model.njnt) if int(model.jnt_bodyid[j]) in subtree]
        joints.sort(key=lambda j: int(model.jnt_dofadr[j]))
        dofs = [int(model.jnt_dofadr[j]) for j in joints]
        local = {d: i for i, d in enumerate(dofs)}
        parent = tuple(local.get(int(model.dof_parentid[d]), -1) for d in dofs)
        actuator_of = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)
                       if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT}
        ctrl = tuple(actuator_of[j] for j in joints)

        def last_dof(body: int) -> int:
            while body != 0:
                if model.body_dofnum[body]:
                    return local.get(int(model.body_dofadr[body] + model.body_dofnum[body] - 1), -1)
                body = int(model.body_parentid[body])
            return -1

        moving = [b for b in subtree if last_dof(b) >= 0
                  and (model.body_mass[b] > 0.0 or np.any(model.body_inertia[b] > 0.0))]
        theta = np.concatenate([body_parameters(model, b) for b in moving]
                               + [model.dof_armature[dofs]]) if moving else np.asarray(model.dof_armature[dofs])
        tip = model.site(prefix + "tip").id
        rcm = next((s for s in range(model.nsite) if model.site(s).name == prefix + "rcm"), -1)
        base = tuple(float(a - b) for a, b in zip(model.body_pos[root_id], root_offset))
        ranges = tuple((float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1])) if model.jnt_limited[j]
                       else (-math.inf, math.inf) for j in joints)
        return cls(
            prefix=prefix, n=len(joints), joint_names=tuple(model.joint(j).name for j in joints),
            joint_ids=tuple(joints), qpos=tuple(int(model.jnt_qposadr[j]) for j in joints), dofs=tuple(dofs),
            kinds=tuple(0 if model.jnt_type[j] == HINGE else 1 for j in joints), parent=parent, ctrl=ctrl,
            limits=tuple(torque_limit(model, a) for a in ctrl), ranges=ranges, bodies=tuple(moving),
            last=tuple(last_dof(b) for b in moving), tip_site=tip,
            tip_body=int(model.site_bodyid[tip]), tip_dof=last_dof(int(model.site_bodyid[tip])), rcm_site=rcm,
            base=base, gravity=float(-model.opt.gravity[2]), theta=tuple(float(v) for v in theta))

    @property
    def nbody(self) -> int:
        """The moving bodies theta parameterises (``len(bodies)``)."""
        return len(self.bodies)

    @property
    def p(self) -> int:
        """p, the length of theta: 10 per moving body, then one armature per joint (chain.theta_size)."""
        return chain.theta_size(self.n, self.nbody)

    def pack(self, kind: float, dim: int, tip_frame: int, extra: list[float]) -> list[float]:
        """The parameter block of telesurg.arms.chain: the header, then each array at its offset.

        ``kind`` is the arm's kinematics (telesurg.arms.kernels), ``dim`` its task-space dimension
        (2 in planar2's plane, 3 in space), ``tip_frame`` the body the tip force is applied to, and
        ``extra`` the kind's own parameters (planar2: l1, l2, g / l1).
        """
        n, nb = self.n, self.nbody
        arrays = [
            (chain.A_QPOS, list(map(float, self.qpos))), (chain.A_DOF, list(map(float, self.dofs))),
            (chain.A_JNT, list(map(float, self.joint_ids))), (chain.A_TYPE, list(map(float, self.kinds))),
            (chain.A_PARENT, list(map(float, self.parent))), (chain.A_CTRL, list(map(float, self.ctrl))),
            (chain.A_LIMIT, list(self.limits)), (chain.A_BODY, list(map(float, self.bodies))),
            (chain.A_LAST, list(map(float, self.last))), (chain.A_THETA, list(self.theta)),
            (chain.A_EXTRA, list(extra)),
        ]
        block = [0.0] * chain.HEADER
        block[chain.KIND] = kind
        block[chain.N] = float(n)
        block[chain.NBODY] = float(nb)
        block[chain.TIP_SITE] = float(self.tip_site)
        block[chain.TIP_DOF] = float(self.tip_dof)
        block[chain.DIM] = float(dim)
        block[chain.TIP_FRAME] = float(tip_frame)
        block[chain.BASE_X], block[chain.BASE_Y], block[chain.BASE_Z] = self.base
        block[chain.GRAVITY] = self.gravity
        for index, values in arrays:
            block[index] = float(len(block))
            block.extend(values)
        return block


def _inside(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False
