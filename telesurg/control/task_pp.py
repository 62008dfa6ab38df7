"""task_pp: position-position in task space (MODELS.md 8): a P+d coupling of the scaled poses.

The slave tracks the dVRK mapping of the delayed master pose by operational-space control; the
master is pulled to the slave's scaled pose by K_m and B_c, with the anchors the slave sent.
The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.base import Packed, SideContext

NAME = "task_pp"
CODE = 5
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
KIND = task.PP


Config = task.PPGains


def pack(config: Config, side: SideContext) -> Packed:
    return task.pack(KIND, config, side)


def theta_logged(side: SideContext) -> int:
    return 0


message = task.message
torque = task.torque


def margin(config: Config, network: dict, scenario) -> float | None:
    return None
