"""One built-in model at a time, stepped by hand from Python: the kernels the engines compose, over lists.

For tests and notebooks that check a discrete rule in isolation: a channel
direction, the tissue, the operator, or a law on planar2's arm, each called
once per step k as the loop calls it (docs/concepts/closed-loop.md).
Nothing here runs in the engines: they call the same kernels through
telesurg.engine.step.
"""

from __future__ import annotations

from telesurg import layout as L
from telesurg.arms import chain
from telesurg.arms.kernels import L1, L2, PLANAR2
from telesurg.motion import motion
from telesurg.network import channel
from telesurg.operator import operator_force
from telesurg.tissue import contact


class KernelChannel:
    """A direction of the built-in network (telesurg.network.channel) over Python lists."""

    def __init__(self, plan) -> None:
        self.params = list(plan.params)
        self.state = list(plan.state)
        self.draws = plan.draws  # float64 array, read once per packet
        self.width = int(self.params[channel.WIDTH])

    def _held(self):
        s = self.state
        step = s[channel.HELD_STEP]
        return None if step < 0.0 else (tuple(s[channel.HELD:channel.HELD + self.width]), step)

    def receive(self, k: int):
        """Step k's receive (telesurg.network.channel.receive): the packets playable at k are offered.

        Returns (the held payload as a tuple, its send step), or None while nothing is held.
        """
        channel.receive(self.params, 0, self.state, 0, k)
        return self._held()

    def send(self, k: int, sample):
        """Step k's send of ``sample`` (the sender's payload) if k is a send step.

        Returns what is held after it, as :meth:`receive` does (a zero-delay packet is held at once).
        """
        channel.send(self.params, 0, self.draws, 0, self.state, 0, k, list(sample), 0)
        return self._held()


class KernelTissue:
    """The built-in contact, tissue model and motion in planar2's plane (telesurg.tissue, telesurg.motion)."""

    def __init__(self, packed, motion_code: int, motion_params: list[float]) -> None:
        self.params = list(packed.params)
        self.state = list(packed.state)
        self._motion = (motion_code, list(motion_params))
        self.active = 0.0

    def force(self, t: float, tip, tip_velocity):
        """F_e(k) (N) for the tip at ``tip`` (m) moving at ``tip_velocity`` (m/s) at time t (s); advances the model.

        The motion gives a(t), w_s(t) and w_s'(t) (MODELS.md section 4), the contact the deformation
        (MODELS.md section 3); ``active`` keeps a(t) (N).
        """
        code, params = self._motion
        active, surface, rate = motion(code, params, 0, t)
        self.active = active
        return contact.tissue_force(self.params, 0, self.state, 0, tip[0], tip[1], tip_velocity[0],
                                    tip_velocity[1], active, surface, rate)

    def surface_height(self, t: float) -> float:
        """The drawn tissue's height (m): the unilateral surface, or the attached tip's height plus w_s(t)."""
        return self.state[contact.HEIGHT]

    @property
    def rest(self) -> float:
        """The tissue body's rest height (m): the surface where the scene placed it."""
        return self.state[contact.REST]

    @property
    def in_contact(self) -> float:
        """1.0 while the tip penetrates the unilateral surface, else 0.0."""
        return self.state[contact.IN_CONTACT]

    @property
    def penetration(self) -> float:
        """The penetration p = y_s(t_k) - y_tip(k) (m; unilateral contact)."""
        return self.state[contact.PENETRATION]


class KernelOperator:
    """The built-in operator (telesurg.operator): intent minus impedance, in its task space."""

    def __init__(self, packed) -> None:
        self.params = list(packed.params)
        self.state = list(packed.state)

    def force(self, t: float, tip, tip_velocity):
        """F_h(k) (N) at the master tip ``tip`` (m), velocity ``tip_velocity`` (m/s), at time t (s).

        The intent minus the impedance about x_home (NOTES.md eq. 5; MODELS.md section 5); advances
        to step k + 1 (the last velocity, for x'').
        """
        out = [0.0] * len(tip)
        operator_force(self.params, 0, self.state, 0, t, list(tip), 0, list(tip_velocity), 0, out, 0)
        return tuple(out)


class KernelLaw:
    """A built-in law on planar2's arm: its kernels over a buffer holding one side's port.

    ``message(q, dq, received)`` and ``torque(q, dq, received)`` as the loop calls them (received:
    the held payload, message first); the law's state advances once per ``torque``.
    """

    def __init__(self, module, packed, gravity_over_l1: float = 9.81 / 0.5, l1: float = 0.5,
                 l2: float = 0.5) -> None:
        self.module = module
        n = 2
        arm = [0.0] * (chain.HEADER + 3)
        arm[chain.KIND], arm[chain.N], arm[chain.DIM], arm[chain.A_EXTRA] = PLANAR2, float(n), 2.0, chain.HEADER
        arm[chain.HEADER + L1], arm[chain.HEADER + L2], arm[chain.HEADER + 2] = l1, l2, gravity_over_l1
        blocks = {"port": [0.0] * L.SIDE_FIELDS, "arm": arm, "p": list(packed.params), "s": list(packed.state),
                  "q": [0.0] * n, "dq": [0.0] * n, "tau": [0.0] * n, "held": [0.0] * L.payload_width(n, 2),
                  "out": [0.0] * L.payload_width(n, 2), "scratch": [0.0] * L.scratch_size(n, 3)}
        self.U: list[float] = []
        self.at: dict[str, int] = {}
        for name, values in blocks.items():
            self.at[name] = len(self.U)
            self.U.extend(values)
        port = {L.SIDE_N: n, L.SIDE_DIM: 2, L.SIDE_ARM: self.at["arm"], L.SIDE_LAW_P: self.at["p"],
                L.SIDE_LAW_S: self.at["s"], L.SIDE_Q: self.at["q"], L.SIDE_DQ: self.at["dq"],
                L.SIDE_TAU: self.at["tau"], L.SIDE_HELD: self.at["held"], L.SIDE_OUT: self.at["out"],
                L.SIDE_SCRATCH: self.at["scratch"], L.SIDE_NTHETA: len(packed.state) if module.LOGS_THETA_HAT
                else 0}
        for index, value in port.items():
            self.U[index] = float(value)
        self._state_size = len(packed.state)

    def _set(self, q, dq, received) -> None:
        U, at = self.U, self.at
        U[at["q"]:at["q"] + 2] = [float(v) for v in q]
        U[at["dq"]:at["dq"] + 2] = [float(v) for v in dq]
        held = [float(v) for v in received][:len(U[at["held"]:at["out"]])]
        U[at["held"]:at["held"] + len(held)] = held

    def message(self, q, dq, received) -> tuple[float, ...]:
        """The law's message (4 floats) for q (rad), dq (rad/s) and the held payload ``received``."""
        self._set(q, dq, received)
        self.module.message(self.U, 0)
        return tuple(self.U[self.at["out"]:self.at["out"] + 4])

    def torque(self, q, dq, received) -> tuple[float, ...]:
        """The law's torques (2, N m) for q (rad), dq (rad/s) and the held payload; advances its state one step."""
        self._set(q, dq, received)
        self.module.torque(self.U, 0, [], [])
        return tuple(self.U[self.at["tau"]:self.at["tau"] + 2])

    @property
    def theta_hat(self) -> tuple[float, ...] | None:
        """The law's current theta_hat (its whole state), or None for a law that logs none."""
        if not self.module.LOGS_THETA_HAT:
            return None
        return tuple(self.U[self.at["s"]:self.at["s"] + self._state_size])
