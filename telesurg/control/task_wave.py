"""task_wave: wave variables on the task-space port (MODELS.md 8; Niemeyer and Slotine 1991).

Passive for any constant delay. The translational port carries waves (impedance b per axis,
power-preserving scaling s); the slave's orientation follows the dVRK mapping by operational-space
control. The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.base import Packed, SideContext

NAME = "task_wave"
CODE = 6
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = True
MIN_DELAY_STEPS = 1
TASK_SPACE = True
KIND = task.WAVE


Config = task.WaveGains


def pack(config: Config, side: SideContext) -> Packed:
    return task.pack(KIND, config, side)


def theta_logged(side: SideContext) -> int:
    return 0


message = task.message
torque = task.torque


def margin(config: Config, network: dict, scenario) -> float | None:
    return None
