"""What every law is packed from, the port it reads and writes, and its gravity compensation.

A law module (one per file in this folder) defines:

- ``NAME`` (its ``controller.law`` name) and ``CODE`` (its number in the native dispatch);
- ``Config``: the frozen dataclass of its ``[controller.<name>]`` table (None for the
  adaptive law, whose keys sit at the top of ``[controller]``);
- ``pack(config, side) -> Packed``: its parameter and initial state lists for one side;
- ``theta_logged(side) -> int``: how many parameters its state logs as theta_hat (0: none);
- the kernels ``message(U, port)`` -- what this side sends, 2 n floats into its outbox -- and
  ``torque(U, port, xpos, xmat)`` -- n torques into the row, advancing the law's state by one
  step -- over the side's port (telesurg.layout ``SIDE_*``: its q, q', the message it
  holds from the other side, its arm and its own parameter and state blocks);
- ``ZERO_INITIAL_MESSAGE``: before anything arrives, a receiver holds the zero message (wave
  variables) instead of the t = 0 one; ``MIN_DELAY_STEPS``: the least delay its channel allows;
- ``margin(config, summary_network, scenario)``: its stability margin for summary.json, or None.

Optional (MODELS.md 9):

- ``ENERGY_BOOK = True``: its state starts with the energy book (telesurg.layout ``B_*``: E_in, E_out,
  dissipated, allowance, tank), which its ``torque`` keeps (:func:`keep_book`); the engine then sends its
  E_in in every packet, logs ``energy.*`` and reports the passivity violation. ``TANK = True``: it also
  logs the book's tank entry (``tank.*``).
- ``message_width(n, dim)``: its message's width when it sends more than 2 n floats.
- ``log_fields(n, dim)``: further logged fields, (name "group.key", width, side, state entry, description).
- ``SUMMARY_STATE``: slave state entries that summary.json reports (appended to the accumulators).

Every law runs on any arm: ``n`` joints from the port, gravity from the arm's own model
(:func:`gravity_compensation`). On planar2 each does exactly the paper's arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from telesurg.arms import kernels as arm_kernels
from telesurg.kernel import Packed, kernel
from telesurg.layout import (
    B_ALLOWANCE,
    B_DISSIPATED,
    B_IN,
    B_OUT,
    B_TANK,
    BOOK,
    SIDE_ARM,
    SIDE_BOOK,
    SIDE_LAW_S,
    SIDE_MEASURED,
    SIDE_Q,
    SIDE_TIP,
    SIDE_WORK,
)

Gravity = Literal["estimate", "true", "none"]


@dataclass(frozen=True)
class SideContext:
    """What one side's law may know: its own arm, the timestep, gravity and the configured delays.

    ``true_theta`` and ``theta_hat0`` are the arm's parameter vectors in the law's form: planar2's
    three (NOTES.md), else 10 per moving body and one armature per joint (telesurg.arms.chain).
    Made by telesurg.engine.components.side_context; a user's own law gets it as ``context.side``.

    Parameters
    ----------
    side : {"master", "slave"}
        Which side the law runs on.
    timestep : float
        The physics step dt, s.
    gravity : float
        The gravitational acceleration, m/s^2 (along -z).
    l1, l2 : float
        planar2's true link lengths, m (known to every law, as the paper assumes); 0 on other arms.
    true_theta : tuple of float
        The arm's true parameters: planar2's [m2 l2^2, m2 l1 l2, (m1 + m2) l1^2] (kg m^2), else
        the file's (MODELS.md section 7).
    theta_hat0 : tuple of float
        theta_hat(0), resolved for the arm (``controller.theta_hat0``, or
        ``controller.theta_hat0_scale`` times ``true_theta``).
    master_q0 : tuple of float
        The master's initial joint positions, rad (m for a slide): the wave slave's q_sd(0).
    forward_delay, backward_delay : float
        The configured base delays, master to slave and back, s.
    arm : str, default "planar2"
        The arm as the scenario names it: "planar2", a shipped arm, or a file's path.
    n : int, default 2
        The arm's joints.
    home : tuple of float, default (0.0, 0.0)
        The arm file's home keyframe, rad (m for a slide); planar2: zeros.
    joint_names : tuple of str, optional
        The arm's joints in dof order (empty on planar2).
    teleop : object, optional
        The scenario's ``[teleop]`` table (task-space laws; MODELS.md section 8).
    rotational_stiffness : float, default 0.0
        The hand's K_r on the handle, N m/rad (task-space laws, master; MODELS.md section 8).
    rotational_damping : float, default 0.0
        The hand's B_r, N m s/rad.
    hand_rotation : tuple of tuple of float, optional
        Rows [t, rx, ry, rz] (s, rad) of the operator's 7-column waypoints: the handle's
        axis-angle targets.
    peer_joint_names : tuple of str, optional
        The other side's arm's joints (a slave's jaw follows the master's gripper); empty for
        planar2.
    """

    side: Literal["master", "slave"]
    timestep: float  # s
    gravity: float  # m/s^2
    l1: float  # m, planar2's true link lengths (known to every law, as the paper assumes); 0 otherwise
    l2: float
    true_theta: tuple[float, ...]
    theta_hat0: tuple[float, ...]
    master_q0: tuple[float, ...]  # rad, the master's start (the wave slave's q_sd(0))
    forward_delay: float  # s, configured base delays
    backward_delay: float
    arm: str = "planar2"
    n: int = 2
    home: tuple[float, ...] = (0.0, 0.0)  # the arm file's home keyframe (planar2: zeros)
    joint_names: tuple[str, ...] = ()
    teleop: Any = None  # the scenario's [teleop] table (task-space laws)
    rotational_stiffness: float = 0.0  # the hand on the handle (task-space laws, master): K_r, B_r
    rotational_damping: float = 0.0
    hand_rotation: tuple[tuple[float, ...], ...] = ()  # rows [t, rx, ry, rz] of the 7-column waypoints
    peer_joint_names: tuple[str, ...] = ()  # the other side's arm's joints (a jaw needs the master's gripper)

    def joint_index(self, name: str) -> int:
        """The arm's joint called ``name``, or -1.

        Parameters
        ----------
        name : str
            A joint's name in the arm file.

        Returns
        -------
        int
            Its index in :attr:`joint_names` (dof order), or -1 when the arm has none of that name.
        """
        return self.joint_names.index(name) if name in self.joint_names else -1

    @property
    def g_over_l1(self) -> float:
        """g / l1, the factor of planar2's gravity vector G(q; theta) (NOTES.md eq. 3).

        Returns
        -------
        float
            1/s^2; 0 on an arm without l1 (not planar2).
        """
        return self.gravity / self.l1 if self.l1 else 0.0

    @property
    def planar(self) -> bool:
        """Whether the arm is planar2, the paper's (closed forms, three parameters).

        Returns
        -------
        bool
            True for planar2.
        """
        return self.arm == "planar2"


def gravity_theta(mode: Gravity, side: SideContext) -> tuple[float, ...]:
    """The parameters of the gravity compensation G(q; theta_g): MODELS.md section 1.

    "true": the arm's own; "estimate": controller.theta_hat0 (resolved for the arm); "none": zeros.
    """
    if mode == "true":
        return tuple(side.true_theta)
    if mode == "estimate":
        return tuple(side.theta_hat0)
    return (0.0,) * len(side.true_theta)


@kernel
def gravity_compensation(U, port, xpos, xmat, T, t, out):
    """g_i = G(q_i; theta_g) into U[out:out+n], theta_g at T[t:] (planar2: 3 entries; else p)."""
    arm_kernels.gravity(U, int(U[port + SIDE_ARM]), U, int(U[port + SIDE_WORK]), xpos, xmat, U,
                        int(U[port + SIDE_Q]), T, t, out)


@kernel
def measured_torque(U, port, out):
    """tau = J(q)^T F into U[out:out+n], F what this side's force sensor reads at step k (the master: F_h,
    the slave: F_e; MODELS.md 9): the joint torques of that force at the tip."""
    arm_kernels.jacobian_transpose(U, int(U[port + SIDE_ARM]), U, int(U[port + SIDE_WORK]), U,
                                   int(U[port + SIDE_Q]), int(U[port + SIDE_TIP]), U, int(U[port + SIDE_MEASURED]),
                                   out)


@kernel
def keep_book(U, port, dt, f, v, n, dissipated_power):
    """One step of the energy book (MODELS.md 9.1), at the head of the law's state: P = -f . v (f =
    U[f:f+n] the port's force on the arm side, v = U[v:v+n] the velocity it sees) into E_in or E_out,
    dt d into D, and the allowance from the held packet (the other side's E_in)."""
    s = int(U[port + SIDE_LAW_S])
    power = 0.0
    for j in range(n):
        power -= U[f + j] * U[v + j]
    if power > 0.0:
        U[s + B_IN] += dt * power
    else:
        U[s + B_OUT] -= dt * power
    U[s + B_DISSIPATED] += dt * dissipated_power
    book = int(U[port + SIDE_BOOK])
    if book >= 0:
        U[s + B_ALLOWANCE] = U[book]


@kernel
def held_allowance(U, port):
    """The other side's E_in in the packet this side holds (0 when the run keeps no book)."""
    book = int(U[port + SIDE_BOOK])
    return U[book] if book >= 0 else 0.0


@kernel
def squared_norm(U, a, n):
    """The squared Euclidean norm of the n entries at U[a:a+n] (in their own units, squared)."""
    total = 0.0
    for j in range(n):
        total += U[a + j] * U[a + j]
    return total


@kernel
def tank_exchange(U, s, rho, h_max, sent, credited, held_sent):
    """MODELS.md 9.3's send and receive on the tank at U[s + B_TANK]: e = rho max(H - H_max, 0) leaves
    (U[sent] += e), then the held packet's cumulative S minus what was credited (U[credited]) arrives."""
    excess = U[s + B_TANK] - h_max
    e = rho * excess if excess > 0.0 else 0.0
    U[s + B_TANK] -= e
    U[sent] += e
    U[s + B_TANK] += held_sent - U[credited]
    U[credited] = held_sent


@kernel
def tank_outgoing(U, s, rho, h_max):
    """e(k) = rho max(H - H_max, 0): the energy the packet about to be sent takes from the tank."""
    excess = U[s + B_TANK] - h_max
    return rho * excess if excess > 0.0 else 0.0


@kernel
def tank_scale(tank, h_min, payment):
    """MODELS.md 9.3's s: 1, or the share of a payment p > 0 that leaves the tank at H_min exactly."""
    if payment > 0.0 and tank - payment < h_min:
        scale = (tank - h_min) / payment
        return scale if scale > 0.0 else 0.0
    return 1.0


def empty_book() -> list[float]:
    """The energy book's initial entries (MODELS.md 9.1): every energy 0; no tank."""
    return [0.0] * BOOK


__all__ = ["BOOK", "Gravity", "Packed", "SideContext", "empty_book", "gravity_compensation", "gravity_theta",
           "held_allowance", "keep_book", "measured_torque", "per_joint", "smallest", "squared_norm",
           "tank_exchange", "tank_outgoing", "tank_scale"]


def per_joint(value, n: int) -> list[float]:
    """A gain given once (every joint) or per joint, as n floats."""
    if isinstance(value, (tuple, list)):
        if len(value) != n:
            raise ValueError(f"{len(value)} gains for {n} joints")
        return [float(v) for v in value]
    return [float(value)] * n


def smallest(values) -> float:
    """The least of a gain's per-joint values (a margin holds for the arm when it holds for every joint)."""
    return min(values) if isinstance(values, (tuple, list)) else float(values)
