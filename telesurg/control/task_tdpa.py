"""task_tdpa: time-domain passivity on the task-space port (MODELS.md 9.6; Ryu, Artigas and Preusche 2010).

task_pf's force-reflecting port with TDPN's passivity controllers: an admittance-type PC on the slave's
command p_d (which the operational-space control tracks in place of the dVRK target p*), an
impedance-type PC adding damping beta x_m' to the master's F_m, each keeping its port's E_out(k) within
the other side's E_in in the held packet. The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_tdpa"
CODE = 11
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
ENERGY_BOOK = True
KIND = task.TDPA

Config = task.TDPAGains
pack = task.packer(KIND)
