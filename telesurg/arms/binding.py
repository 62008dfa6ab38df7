"""A scenario's side bound to its arm: which file, n, the task dimension, and the parameters its laws use.

:func:`bind` is the one place a scenario's ``[master]`` or ``[slave]`` table
meets its arm file: the engines' packing, the model builder, the report and
the figures all ask it, so a side's n, its true theta and its theta_hat(0) are
computed once, from the file.
"""

from __future__ import annotations

import functools
import os
import threading
from dataclasses import dataclass
from pathlib import Path

from telesurg.arms import PLANAR2, arm_path, is_shipped, load
from telesurg.arms.mjcf import ArmFile, check_arm_file
from telesurg.arms.planar2 import paper_theta

PLANAR_DIM, SPATIAL_DIM = 2, 3


@dataclass(frozen=True)
class ArmBinding:
    """One side's arm as its scenario chose it."""

    side: str
    name: str  # as the scenario says: "planar2", a shipped name, or the file's path
    path: Path
    file: ArmFile
    n: int
    dim: int  # task-space dimension: 2 (planar2's plane) or 3
    l1: float  # planar2 only (0 otherwise)
    l2: float
    true_theta: tuple[float, ...]  # planar2: the paper's 3; else 10 per moving body + n armatures
    q0: tuple[float, ...]
    dq0: tuple[float, ...]

    @property
    def planar(self) -> bool:
        """Whether the side's arm is planar2, the paper's (its plane, closed forms, three parameters)."""
        return self.name == PLANAR2

    @property
    def label(self) -> str:
        """How a report names the arm: its shipped name, or its file's name."""
        return self.name if self.planar or is_shipped(self.name) else self.path.name

    def theta_hat0(self, controller) -> tuple[float, ...]:
        """theta_hat(0) for this arm: planar2 takes ``controller.theta_hat0`` as it is; another arm takes
        it when it has p entries, else ``controller.theta_hat0_scale`` times the arm's own theta."""
        given = tuple(controller.theta_hat0)
        if self.planar or len(given) == len(self.true_theta):
            return given
        return tuple(controller.theta_hat0_scale * v for v in self.true_theta)


_THETA: dict[tuple, tuple[float, ...]] = {}
_LOCK = threading.Lock()


def file_theta(path: Path) -> tuple[float, ...]:
    """The inertial parameters of an arm file (cached by path, mtime and size)."""
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    with _LOCK:
        known = _THETA.get(key)
    if known is None:
        known = tuple(load(str(path)).theta().tolist())
        with _LOCK:
            _THETA[key] = known
    return known


_STRUCTURES: dict[tuple, object] = {}


def file_structure(path: Path):
    """The ArmStructure of an arm file (cached by path, mtime and size): what sizes its blocks."""
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    with _LOCK:
        known = _STRUCTURES.get(key)
    if known is None:
        known = load(str(path)).structure
        with _LOCK:
            _STRUCTURES[key] = known
    return known


def bind(scenario, side: str) -> ArmBinding:
    """The arm of ``scenario``'s ``side`` ("master" or "slave").

    Cached by the side's table and its file's mtime and size: a sweep binds the same arms for every
    run, and binding reads the file.
    """
    config = getattr(scenario, side)
    path = arm_path(config.arm)
    try:
        stat = os.stat(path)
    except OSError:
        return _bind(side, config, path)  # check_arm_file says what is wrong with it
    return _bound(side, config, str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=256)
def _bound(side: str, config, path: str, mtime_ns: int, size: int) -> ArmBinding:
    return _bind(side, config, Path(path))


def _bind(side: str, config, path: Path) -> ArmBinding:
    checked = check_arm_file(path)
    planar = config.arm == PLANAR2
    if planar:
        theta = paper_theta(config.m1, config.m2, config.l1, config.l2)
        l1, l2 = config.l1, config.l2
    else:
        theta, l1, l2 = file_theta(checked.path), 0.0, 0.0
    return ArmBinding(side, config.arm, checked.path, checked, checked.n, PLANAR_DIM if planar else SPATIAL_DIM,
                      l1, l2, theta, tuple(config.q0), tuple(config.dq0))


__all__ = ["ArmBinding", "bind", "file_theta", "PLANAR_DIM", "SPATIAL_DIM"]
