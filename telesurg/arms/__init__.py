"""Arms (``[master] arm``, ``[slave] arm``): the shipped arm files, one folder each, and any MJCF arm.

A shipped arm is the file ``models/arms/NAME/NAME.xml`` (installed as
``telesurg/models/arms``): dropping a folder there adds one. Shipped today:

- ``planar2``: the paper's 2-link planar arm (NOTES.md eq. 3), point masses at
  the link tips, with the scenario's keys m1, m2, l1, l2; closed-form kinematics
  and the paper's three-parameter regressor;
- ``psm``: a dVRK-class patient side manipulator with a large needle driver;
- ``mtm``: a dVRK-class master tool manipulator, 7 joints and the gripper;
- ``panda``: a Franka Emika Panda class 7-DOF arm with a palpation probe.

Each file cites the source of every number it holds. Any other value of
``arm`` is a path to an MJCF arm file (telesurg.arms.mjcf says what one must
be). :func:`load` gives an :class:`~telesurg.arms.arm.Arm`, the public API.
"""

from __future__ import annotations

import functools
from pathlib import Path

PLANAR2 = "planar2"

# The arm files' readers need MuJoCo, which the kernels of this folder (chain, kernels) do not: they are
# imported on first use, so importing a kernel never loads MuJoCo (telesurg.offscreen chooses MUJOCO_GL first).
_LAZY = {"Arm": "telesurg.arms.arm", "ArmFile": "telesurg.arms.mjcf", "ArmFileError": "telesurg.arms.mjcf",
         "ArmStructure": "telesurg.arms.mjcf", "check_arm_file": "telesurg.arms.mjcf"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'telesurg.arms' has no attribute {name!r}")


def models_dir() -> Path:
    """The MJCF folder: telesurg/models once installed, models/ in a checkout.

    Returns
    -------
    pathlib.Path
        The folder holding scene.xml and arms/.
    """
    here = Path(__file__).resolve().parent.parent
    installed = here / "models"
    return installed if (installed / "scene.xml").is_file() else here.parent / "models"


_SHIPPED: dict[tuple, dict[str, Path]] = {}


def shipped() -> dict[str, Path]:
    """Every shipped arm: name -> its file (models/arms/NAME/NAME.xml), sorted by name.

    Cached by the folder's mtime (adding or removing an arm's folder changes it), since every
    scenario parsed asks.

    Returns
    -------
    dict of str to pathlib.Path
        Each shipped arm's name and its MJCF file (a new dict: the caller may change it).
    """
    folder = _arms_folder()
    key = (str(folder), folder.stat().st_mtime_ns)
    known = _SHIPPED.get(key)
    if known is None:
        known = {p.name: p / f"{p.name}.xml" for p in sorted(folder.iterdir()) if (p / f"{p.name}.xml").is_file()}
        _SHIPPED[key] = known
    return dict(known)


@functools.cache
def _arms_folder() -> Path:
    return models_dir() / "arms"


def arm_path(name_or_path: str, relative_to: Path | None = None) -> Path:
    """The file an ``arm`` value means: a shipped arm's, else a path (relative to ``relative_to``).

    Parameters
    ----------
    name_or_path : str
        A shipped arm's name (:func:`shipped`), or the path of an MJCF arm file (``~`` expanded).
    relative_to : pathlib.Path, optional
        The folder a relative path is taken from (a scenario file's); default: the working folder.

    Returns
    -------
    pathlib.Path
        The arm file; not checked to exist (:func:`load` and the scenario's validation do that).
    """
    arms = shipped()
    if name_or_path in arms:
        return arms[name_or_path]
    p = Path(name_or_path).expanduser()
    if not p.is_absolute() and relative_to is not None:
        p = relative_to / p
    return p


def is_shipped(name: str) -> bool:
    """Whether ``name`` is a shipped arm's name (a folder of models/arms), not a path.

    Parameters
    ----------
    name : str
        An ``arm`` value.

    Returns
    -------
    bool
        True when :func:`shipped` lists it.
    """
    return name in shipped()


def load(name_or_path: str, *, gravity: float = 9.81, m1: float | None = None, m2: float | None = None,
         l1: float | None = None, l2: float | None = None):
    """An arm by its shipped name or the path of its MJCF file.

    Parameters
    ----------
    name_or_path : str
        A shipped arm ("planar2", "psm", "mtm", "panda") or the path of an MJCF arm file.
    gravity : float, default 9.81
        The gravitational acceleration, m/s^2, along -z.
    m1, m2 : float, optional
        planar2 only: its point masses at the link tips, kg (default: the file's, the paper's
        2.3 and 4.6), as the scenario keys.
    l1, l2 : float, optional
        planar2 only: its link lengths, m (default: the file's, the paper's 0.5 and 0.5).

    Returns
    -------
    telesurg.arms.arm.Arm
        The arm compiled on its own.

    Raises
    ------
    telesurg.arms.mjcf.ArmFileError
        The file is missing, unreadable, or not an arm file (the message says why).
    ValueError
        ``m1``, ``m2``, ``l1`` or ``l2`` given for an arm other than planar2.
    """
    from telesurg.arms.arm import Arm
    from telesurg.arms.mjcf import check_arm_file

    planar = {"m1": m1, "m2": m2, "l1": l1, "l2": l2}
    path = arm_path(name_or_path)
    if name_or_path == PLANAR2:
        from telesurg.arms.planar2 import planar2_spec

        return Arm(PLANAR2, path, gravity=gravity, spec=planar2_spec(path, **planar))
    if any(v is not None for v in planar.values()):
        raise ValueError(f"m1, m2, l1, l2 are planar2's; {name_or_path!r} reads its masses from its file")
    check_arm_file(path)
    return Arm(name_or_path if is_shipped(name_or_path) else path.stem, path, gravity=gravity)


__all__ = ["Arm", "ArmFile", "ArmFileError", "ArmStructure", "arm_path", "check_arm_file", "load", "models_dir",
           "shipped", "PLANAR2"]
