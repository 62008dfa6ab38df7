"""task_four_channel: Lawrence's four channels on the task-space port (MODELS.md 9.6; Lawrence, IEEE TRA
1993; Hashtrudi-Zaad and Salcudean, IJRR 2001).

In the slave's space: the master's pose, velocity and hand force mapped there as the dVRK mapping maps
the pose (scale s, registration R, force scale k_f); position and force both ways; the slave's
translation force-level (its orientation, null space and jaw as section 8's OSC). ``transparent = true``
derives C_1..C_4 from the nominal Z = b per axis. The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_four_channel"
CODE = 14
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
ENERGY_BOOK = True
KIND = task.FOUR

Config = task.FourChannelGains
pack = task.packer(KIND)
