"""A scenario's built-in components as parameter and state lists: what both engines are made of.

:func:`pack` is the one place a scenario becomes numbers. The native engine
lays the lists out in ``MjData.userdata``; the python engine wraps each in a
small object (``KernelLaw``, ``KernelChannel``, ...) that calls the same
kernels over Python lists.
"""

from __future__ import annotations

from dataclasses import dataclass

from telesurg import metrics, motion, operator
from telesurg.control import LAWS, Packed, side_context
from telesurg.control import wave as wave_law
from telesurg.network.plan import DirectionPlan, plan_direction
from telesurg.tissue import TISSUES, contact


@dataclass(frozen=True)
class Packs:
    law_code: int
    wave: bool
    master: Packed | None  # None: a user's own law
    slave: Packed | None
    forward: DirectionPlan | None  # None: a user's own channel
    backward: DirectionPlan | None
    tissue: Packed | None  # contact + model; None: a user's own tissue
    unilateral: bool
    motion_code: int
    motion: list[float]
    operator: Packed | None  # None: a user's own operator
    accumulators: list[float]


def pack_tissue(scenario) -> Packed:
    t = scenario.tissue
    model = TISSUES[t.model]
    own = model.pack(t.model_config(), t, scenario.simulation.timestep)
    unilateral = t.contact == "unilateral"
    params = [1.0 if unilateral else 0.0, t.surface_offset, float(model.CODE), float(len(own.state)),
              *own.params]
    state = [0.0] * contact.AXES + list(own.state) * (1 if unilateral else 2)
    return Packed(params, state)


def pack(scenario) -> Packs:
    law_name = scenario.controller.law
    law = LAWS.get(law_name)
    is_wave = law_name == "wave"

    def side(name: str) -> Packed | None:
        if law is None:
            return None
        config = getattr(scenario.controller, law_name) if law.Config is not None else scenario.controller
        return law.pack(config, side_context(scenario, name))

    builtin_channel = scenario.channel.model == "packets"
    minimum = wave_law.MIN_DELAY_STEPS if is_wave else 0
    t = scenario.tissue
    chosen_motion = motion.MOTIONS[t.motion]
    op = None
    if scenario.operator.model == "impedance":
        op = operator.pack(scenario.operator, scenario.simulation.timestep)
    return Packs(
        law_code=law.CODE if law is not None else -1,
        wave=is_wave,
        master=side("master"),
        slave=side("slave"),
        forward=plan_direction(scenario, "forward", minimum) if builtin_channel else None,
        backward=plan_direction(scenario, "backward", minimum) if builtin_channel else None,
        tissue=pack_tissue(scenario) if t.model in TISSUES else None,
        unilateral=t.contact == "unilateral",
        motion_code=chosen_motion.CODE,
        motion=chosen_motion.pack(t),
        operator=op,
        accumulators=metrics.initial_accumulators(scenario.metrics.force_limit),
    )
