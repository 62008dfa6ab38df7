"""task_pf: position forward, force backward, in task space (MODELS.md 8; Lawrence 1993's two-channel).

The slave tracks the dVRK mapping of the delayed master pose by operational-space control; the
master renders F_m = -k_f R^T F_e(t - T_b) through J_m^T. The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_pf"
CODE = 4
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
ENERGY_BOOK = True  # MODELS.md 9.6: the network ports, in the world frame at the tips
KIND = task.PF

Config = task.SlaveGains
pack = task.packer(KIND)
