"""task_pp: position-position in task space (MODELS.md 8): a P+d coupling of the scaled poses.

The slave tracks the dVRK mapping of the delayed master pose by operational-space control; the
master is pulled to the slave's scaled pose by K_m and B_c, with the anchors the slave sent.
The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_pp"
CODE = 5
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
ENERGY_BOOK = True  # MODELS.md 9.6: the network ports, in the world frame at the tips
KIND = task.PP

Config = task.PPGains
pack = task.packer(KIND)
