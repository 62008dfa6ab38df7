"""task_mmt: model-mediated teleoperation on the task-space port (MODELS.md 9.6; Mitra and Niemeyer 2008).

The slave tracks the dVRK mapping of the delayed master pose by operational-space control (as task_pf)
and, in contact, fits a Kelvin-Voigt wall along the contact normal by recursive least squares
(telesurg.control.mmt's estimator); the master renders that model at its own pose mapped into the
slave's space, with no delayed force in its loop. The kernels are telesurg.control.task's.
"""

from __future__ import annotations

from telesurg.control import task
from telesurg.control.mmt import E_NORMAL, E_REST, E_SAMPLES, E_THETA
from telesurg.control.task import margin, message, theta_logged, torque  # noqa: F401 (the law's interface)

NAME = "task_mmt"
CODE = 13
LOGS_THETA_HAT = False
ZERO_INITIAL_MESSAGE = False
MIN_DELAY_STEPS = 0
TASK_SPACE = True
ENERGY_BOOK = True
KIND = task.MMT

Config = task.MMTGains
pack = task.packer(KIND)

_E = task.S_ESTIMATOR
#: The slave's entries summary.json reports: k, b, z_0 and the samples taken
SUMMARY_STATE = (_E + E_THETA, _E + E_THETA + 1, _E + E_REST, _E + E_SAMPLES)


def log_fields(n: int, dim: int) -> list[tuple[str, int, int, int, str]]:
    """The slave's estimate (the master's rendering is task.feedback_force)."""
    return [("mmt.stiffness", 1, 1, _E + E_THETA, "k, the estimated stiffness along the normal, N/m"),
            ("mmt.damping", 1, 1, _E + E_THETA + 1, "b, the estimated damping, N s/m"),
            ("mmt.rest", 1, 1, _E + E_REST, "z_0, the estimated rest height along the normal, m"),
            ("mmt.normal", 3, 1, _E + E_NORMAL, "n, the estimated contact normal (unit; 0 before contact)"),
            ("mmt.samples", 1, 1, _E + E_SAMPLES, "contact samples the estimator has taken")]
