"""task_wave: wave variables on the task-space port (MODELS.md 8; Niemeyer and Slotine 1991).

Passive for any constant delay. The translational port carries waves (impedance b per axis,
power-preserving scaling s); the slave's orientation follows the dVRK mapping by operational-space
control. The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_wave"
CODE = 6
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = True
MIN_DELAY_STEPS = 1
TASK_SPACE = True
ENERGY_BOOK = True  # MODELS.md 9.6: the network ports, in the world frame at the tips
KIND = task.WAVE

Config = task.WaveGains
pack = task.packer(KIND)
