"""task_tank: the two-layer approach on the task-space port (MODELS.md 9.6; Franken et al., IEEE TRO 2011).

task_pf's transparency layer (the slave's operational-space control, the master's F_m = -k_f R^T F_e)
under an energy tank on each side, paying for what its actuator injects (the master: F_m . x_m'; the
slave: its OSC torques . q'), refilled by the other side's packets. The kernels are
telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_tank"
CODE = 12
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
ENERGY_BOOK = True
TANK = True
KIND = task.TANK

Config = task.TankGains
pack = task.packer(KIND)
