"""The python engine: the closed loop as a Python mjcb_control over component objects.

It runs any component with the right methods -- the built-in ones (thin
wrappers calling the same kernels as the native engine, over Python lists)
or a user's own (``controller.law = "package.module:Class"``; README "A
component of your own") -- and it is the oracle the native engine is tested
against: both produce the same rows (telesurg.engine.layout) in the same
order of operations, so their logs agree bit for bit.

Each physics step k, in the first mjcb_control call of the step (the one
:meth:`ClosedLoop.step` arms; under RK4 MuJoCo calls it at every stage and
later calls hold the outputs), at t_k = k dt:

    1. q, q' of both arms; tip positions and velocities (true link lengths)
    2. F_h(k) from the operator, F_e(k) from the tissue
    3. channels: receive what became playable at k; messages; send packet k
    4. tau_m(k), tau_s(k); the laws advance their state
    5. write tau, F_h at the master tip, -F_e at the slave tip, +F_e on the tissue
    6. events, accumulators, and at sampled steps the bounds and the log row
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from telesurg import metrics
from telesurg.config import shown
from telesurg.control import LAWS, KernelLaw, side_context
from telesurg.dynamics import tip_terms
from telesurg.engine.checks import REASONS, sample_out_of_bounds, torque_in_bounds
from telesurg.engine.components import pack
from telesurg.engine.layout import REASON_NONFINITE, REASON_TORQUE, REASON_WARNING, row_width
from telesurg.model import Plant, initial_data, plant_for, warning_names
from telesurg.motion import motion
from telesurg.network import channel
from telesurg.operator import operator_force
from telesurg.scenario import COMPONENT_METHODS, import_component
from telesurg.tissue import contact

ZERO_MESSAGE = (0.0, 0.0, 0.0, 0.0)
#: What a side holds at step 0 before the t = 0 samples exist (the native engine's zeroed buffer):
#: a whole payload, message (4), sender's q (2) and tip (2), like every later ``received``.
ZERO_PAYLOAD = (0.0,) * channel.WIDTH


class Diverged(RuntimeError):
    """The run left its documented bounds; ``t`` is the sim time it was caught at."""

    def __init__(self, t: float, reason: str) -> None:
        super().__init__(f"run diverged at t = {t:.3f} s: {reason}")
        self.t = t
        self.reason = reason


# -- built-in components as objects -----------------------------------------------------------

class KernelChannel:
    """A direction of the built-in network (telesurg.network.channel) over Python lists."""

    def __init__(self, plan) -> None:
        self.params = list(plan.params)
        self.state = list(plan.state)
        self.draws = plan.draws  # float64 array, read once per packet

    def _held(self):
        s = self.state
        step = s[channel.HELD_STEP]
        return None if step < 0.0 else (tuple(s[channel.HELD:channel.HELD + channel.WIDTH]), step)

    def receive(self, k: int):
        channel.receive(self.params, 0, self.state, 0, k)
        return self._held()

    def send(self, k: int, sample):
        channel.send(self.params, 0, self.draws, 0, self.state, 0, k, *sample)
        return self._held()


class KernelTissue:
    """The built-in contact, tissue model and motion (telesurg.tissue, telesurg.motion)."""

    def __init__(self, packed, motion_code: int, motion_params: list[float]) -> None:
        self.params = list(packed.params)
        self.state = list(packed.state)
        self._motion = (motion_code, list(motion_params))
        self.active = 0.0

    def force(self, t: float, tip, tip_velocity):
        code, params = self._motion
        active, surface, rate = motion(code, params, 0, t)
        self.active = active
        return contact.tissue_force(self.params, 0, self.state, 0, tip[0], tip[1], tip_velocity[0],
                                    tip_velocity[1], active, surface, rate)

    def surface_height(self, t: float) -> float:
        return self.state[contact.HEIGHT]

    @property
    def rest(self) -> float:
        return self.state[contact.REST]

    @property
    def in_contact(self) -> float:
        return self.state[contact.IN_CONTACT]

    @property
    def penetration(self) -> float:
        return self.state[contact.PENETRATION]


class KernelOperator:
    """The built-in operator (telesurg.operator): intent minus impedance."""

    def __init__(self, packed) -> None:
        self.params = list(packed.params)
        self.state = list(packed.state)

    def force(self, t: float, tip, tip_velocity):
        return operator_force(self.params, 0, self.state, 0, t, tip[0], tip[1], tip_velocity[0], tip_velocity[1])


class ComponentContext:
    """What a user's own component is constructed with: ``Class(params, context)``."""

    def __init__(self, scenario, role: str) -> None:
        self.scenario = scenario
        self.role = role  # "master"/"slave" (controllers), "forward"/"backward" (channels), "tissue", "operator"
        self.timestep = scenario.simulation.timestep
        self.side = side_context(scenario, role) if role in ("master", "slave") else None


def _theta_hat(law) -> tuple[float, float, float]:
    """A law's theta_hat as three floats, zeros when it has none (a user's may be any sequence)."""
    theta = getattr(law, "theta_hat", None)
    return (0.0, 0.0, 0.0) if theta is None else tuple(float(v) for v in theta)


class ComponentError(RuntimeError):
    """A user's component failed: the message names its key, its class and the method."""


#: How many floats the loop takes from each method's result (message: at most four).
_RESULT_SIZES = {"torque": (2, 2), "force": (2, 2), "message": (0, 4)}


class NamedComponent:
    """A user's component with its errors named (which key, which class, which method), since a bare
    "TypeError: 'float' object is not iterable" from inside the loop names none of them. Attributes
    (``theta_hat``, ``surface_height``, ...) pass through; each call of a method the loop uses looks
    the method up afresh (a component may replace its own) and checks the result's size."""

    def __init__(self, key: str, path: str, component) -> None:
        self._key, self._path, self._component = key, path, component

    def __getattr__(self, name: str):
        if name in ("_key", "_path", "_component"):  # not set yet (copy, pickle): no recursion
            raise AttributeError(name)
        value = getattr(self._component, name)
        if name not in COMPONENT_METHODS[self._key] and name != "surface_height" or not callable(value):
            return value
        return functools.partial(self._call, name)

    def _call(self, name: str, *args):
        where = f"{self._key} = {shown(self._path)}: {name}()"
        try:
            result = getattr(self._component, name)(*args)
        except Exception as exc:
            raise ComponentError(f"{where} raised {type(exc).__name__}: {shown(str(exc))}") from exc
        size = _RESULT_SIZES.get(name)
        if size is None:
            return result
        try:
            values = tuple(result)  # any iterable of numbers, as before: tuples, lists, arrays, generators
        except TypeError:
            values = None
        if values is None or not size[0] <= len(values) <= size[1]:
            wanted = "two floats" if size[0] == size[1] else f"at most {size[1]} floats"
            raise ComponentError(f"{where} returned {shown(result)}; expected {wanted}")
        return values


def _custom(scenario, key: str, path: str, params, role: str):
    cls = import_component(key, path)
    try:
        component = cls(dict(params), ComponentContext(scenario, role))
    except Exception as exc:
        raise ComponentError(f"{key} = {shown(path)}: {cls.__name__}(params, context) raised "
                             f"{type(exc).__name__}: {shown(str(exc))} (README \"A component of your own\")") from exc
    return NamedComponent(key, path, component)


# -- the loop ---------------------------------------------------------------------------------

class ClosedLoop:
    """Bilateral tele-surgery loop, installed as mjcb_control (see module doc)."""

    def __init__(self, plant: Plant, scenario) -> None:
        self.plant = plant
        self.scenario = scenario
        packs = pack(scenario)
        self.packs = packs
        c, t, o, ch = scenario.controller, scenario.tissue, scenario.operator, scenario.channel
        if c.law in LAWS:
            self.master = KernelLaw(LAWS[c.law], packs.master)
            self.slave = KernelLaw(LAWS[c.law], packs.slave)
        else:
            self.master = _custom(scenario, "controller.law", c.law, c.custom, "master")
            self.slave = _custom(scenario, "controller.law", c.law, c.custom, "slave")
        if packs.forward is not None:
            self.forward, self.backward = KernelChannel(packs.forward), KernelChannel(packs.backward)
        else:
            self.forward = _custom(scenario, "channel.model", ch.model, ch.custom, "forward")
            self.backward = _custom(scenario, "channel.model", ch.model, ch.custom, "backward")
        self.tissue = (KernelTissue(packs.tissue, packs.motion_code, packs.motion) if packs.tissue is not None
                       else _custom(scenario, "tissue.model", t.model, t.custom, "tissue"))
        self.operator = (KernelOperator(packs.operator) if packs.operator is not None
                         else _custom(scenario, "operator.model", o.model, o.custom, "operator"))
        self.builtin_tissue = isinstance(self.tissue, KernelTissue)
        self.unilateral = packs.unilateral and self.builtin_tissue
        self.wave = packs.wave
        self.accumulators = list(packs.accumulators)
        self.dt = scenario.simulation.timestep
        self.last_step = scenario.steps
        self.log_every = scenario.log_every
        self.sample_every = scenario.sample_every
        self.width = row_width(plant.model.nq)
        self.step_index = 0  # steps sampled so far
        self.calls = 0  # mjcb_control invocations (RK4: several per step)
        self.rows: list[list[float]] = []  # sampled rows since the last drain
        self.events: list[tuple[float, bool]] = []
        self.error: BaseException | None = None
        self.diverged: Diverged | None = None
        self._final = False
        self._armed = False
        self._rest = 0.0
        self._initial: tuple | None = None
        self._bound_to: mujoco.MjData | None = None

    # -- stepping -------------------------------------------------------------------------------
    def step(self, model: mujoco.MjModel, data: mujoco.MjData, _mj_step=mujoco.mj_step) -> None:
        """One physics step with this loop sampling once at its start."""
        self._armed = True
        _mj_step(model, data)
        if self._armed:
            self._armed = False
            raise RuntimeError("mj_step ran without calling mjcb_control: is the loop installed?")
        self._raise()

    def sample_final(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Sample step n, the state at t = duration, without integrating it (mj_forward, armed)."""
        self._final = True
        self._armed = True
        mujoco.mj_forward(model, data)
        if self._armed:
            self._armed = False
            raise RuntimeError("mj_forward ran without calling mjcb_control: is the loop installed?")
        self._raise()

    def _raise(self) -> None:
        if self.error is not None:
            error, self.error = self.error, None
            raise error

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.calls += 1
        if self._armed:  # else: a later RK4 stage of the same step, outputs held
            self._armed = False
            try:
                self._sample(data)
            except BaseException as exc:  # re-raised by step(): exceptions must not cross C
                self.error = exc

    def _bind(self, data: mujoco.MjData) -> None:
        p = self.plant
        am, as_ = p.master, p.slave
        self._bound_to = data
        self._qpos = memoryview(data.qpos)
        self._qvel = memoryview(data.qvel)
        self._ctrl = memoryview(data.ctrl)
        self._xpos = memoryview(data.xpos.reshape(-1))
        self._xquat = memoryview(data.xquat.reshape(-1))
        self._xfrc = memoryview(data.xfrc_applied.reshape(-1))
        self._warnings = data.warning.number
        self._addresses = (
            *am.qpos, *am.qvel, *as_.qpos, *as_.qvel, *am.ctrl, *as_.ctrl, p.tissue_ctrl,
            6 * am.tip_body, 6 * as_.tip_body, 6 * p.tissue_body, *am.lengths, *as_.lengths)

    def _sample(self, data: mujoco.MjData) -> None:
        if data is not self._bound_to:
            self._bind(data)
        (pm1, pm2, vm1, vm2, ps1, ps2, vs1, vs2, cm1, cm2, cs1, cs2, ct,
         fm, fs, ft, l1m, l2m, l1s, l2s) = self._addresses
        k = self.step_index
        dt = self.dt
        t = k * dt
        final = self._final
        qpos, qvel = self._qpos, self._qvel
        qm, dqm = (qpos[pm1], qpos[pm2]), (qvel[vm1], qvel[vm2])
        qs, dqs = (qpos[ps1], qpos[ps2]), (qvel[vs1], qvel[vs2])

        # 1. tips; 2. operator and tissue
        xm, ym, vxm, vym = tip_terms(qm[0], qm[1], dqm[0], dqm[1], l1m, l2m)
        xs, ys, vxs, vys = tip_terms(qs[0], qs[1], dqs[0], dqs[1], l1s, l2s)
        fhx, fhy = map(float, self.operator.force(t, (xm, ym), (vxm, vym)))  # a user's may return NumPy
        tissue = self.tissue
        was_in_contact = tissue.in_contact if self.unilateral else 0.0
        fex, fey = map(float, tissue.force(t, (xs, ys), (vxs, vys)))

        # 3. network
        forward, backward = self.forward, self.backward
        at_slave = forward.receive(k)
        at_master = backward.receive(k)
        initial = self._initial
        held_b = at_master[0] if at_master is not None else (initial[1] if initial else ZERO_PAYLOAD)
        held_f = at_slave[0] if at_slave is not None else (initial[0] if initial else ZERO_PAYLOAD)
        mm = tuple(map(float, self.master.message(qm, dqm, held_b)))
        ms = tuple(map(float, self.slave.message(qs, dqs, held_f)))
        mm = (mm + ZERO_MESSAGE)[:4]
        ms = (ms + ZERO_MESSAGE)[:4]
        if k == 0:
            first_m, first_s = (ZERO_MESSAGE, ZERO_MESSAGE) if self.wave else (mm, ms)
            initial = self._initial = ((*first_m, qm[0], qm[1], xm, ym), (*first_s, 0.0, 0.0, 0.0, 0.0))
        at_slave = forward.send(k, (*mm, qm[0], qm[1], xm, ym))
        at_master = backward.send(k, (*ms, 0.0, 0.0, 0.0, 0.0))
        held_f, sent_f = at_slave if at_slave is not None else (initial[0], -1.0)
        held_b, sent_b = at_master if at_master is not None else (initial[1], -1.0)
        age_f = k - (sent_f if sent_f > 0.0 else 0.0)
        age_b = k - (sent_b if sent_b > 0.0 else 0.0)

        # 4. torques; theta_hat(k) before torque() advances it
        theta_m = _theta_hat(self.master)
        theta_s = _theta_hat(self.slave)
        tau_m = tuple(map(float, self.master.torque(qm, dqm, held_b)))
        tau_s = tuple(map(float, self.slave.torque(qs, dqs, held_f)))
        if not torque_in_bounds(tau_m[0], tau_m[1], tau_s[0], tau_s[1]):
            raise Diverged(t, REASONS[REASON_TORQUE])

        # 5. outputs, held over the step
        height = tissue.surface_height(t) if hasattr(tissue, "surface_height") else ys
        if k == 0:  # a built-in tissue knows its body's rest; a user's is drawn about its first height
            self._rest = tissue.rest if self.builtin_tissue else height
        ctrl = self._ctrl
        ctrl[cm1], ctrl[cm2] = tau_m
        ctrl[cs1], ctrl[cs2] = tau_s
        ctrl[ct] = height - self._rest
        xfrc = self._xfrc  # row-major (nbody, 6): force x, y, z, torque x, y, z
        xfrc[fm] = fhx
        xfrc[fm + 2] = fhy
        xfrc[fs] = -fex
        xfrc[fs + 2] = -fey
        xfrc[ft + 2] = fey

        # 6. events and accounting
        in_contact = tissue.in_contact if self.unilateral else 0.0
        if self.unilateral and in_contact != was_in_contact:
            self.events.append((t, in_contact != 0.0))
        m = self.accumulators
        metrics.accumulate_every_sample(m, 0, age_f, age_b, in_contact)
        if not final:
            metrics.accumulate_step(m, 0, dt, fhx, fhy, vxm, vym, fex, fey, vxs, vys)
        self.step_index = k + 1
        if not final and k % self.sample_every:
            return

        # 7. a sample
        reason = sample_out_of_bounds(qm[0], qm[1], qs[0], qs[1], dqm[0], dqm[1], dqs[0], dqs[1], *theta_m,
                                      *theta_s, fhx, fhy, fex, fey)
        if reason != REASON_NONFINITE:
            e1, e2 = held_f[4] - qs[0], held_f[5] - qs[1]
            penetration = tissue.penetration if self.unilateral else 0.0
            if final or k % self.log_every == 0:
                metrics.accumulate_sample(m, 0, t, e1, e2, fex, fey, penetration if penetration > 0.0 else 0.0,
                                          *theta_m, *theta_s)
            tb = 3 * self.plant.tissue_body
            self.rows.append([
                float(k), t, *qm, *dqm, *tau_m, *theta_m, xm, ym, *qs, *dqs, *tau_s, *theta_s, xs, ys,
                fhx, fhy, fex, fey, e1, e2, height, held_f[6], held_f[7], age_f * dt, age_b * dt, penetration,
                in_contact, getattr(tissue, "active", 0.0), *self._xpos[tb:tb + 3],
                *self._xquat[4 * self.plant.tissue_body:4 * self.plant.tissue_body + 4], *qpos])
        if reason == 0 and self._warnings.any():
            reason = REASON_WARNING
        if reason:
            text = REASONS[reason]
            if reason == REASON_WARNING:
                text += " " + ", ".join(warning_names(self._bound_to))
            raise Diverged(t, text)


class PythonRun:
    """One scenario on the python engine, with the native engine's interface (telesurg.engine.native)."""

    engine = "python"

    def __init__(self, scenario, *, plant: Plant | None = None, **_: object) -> None:
        self.scenario = scenario
        self.plant = plant or plant_for(scenario)
        self.model = self.plant.model
        self.data = initial_data(self.plant)
        self.loop = ClosedLoop(self.plant, scenario)
        self._divergence: tuple[float, str] | None = None

    @property
    def steps_done(self) -> int:
        return min(self.loop.step_index, self.scenario.steps)

    @property
    def running(self) -> bool:
        return self._divergence is None

    def advance(self, steps: int) -> None:
        step, model, data = self.loop.step, self.model, self.data
        try:
            for _ in range(steps):
                step(model, data)
        except Diverged as exc:
            self._divergence = (exc.t, exc.reason)

    def final_sample(self) -> None:
        try:
            self.loop.sample_final(self.model, self.data)
        except Diverged as exc:
            self._divergence = (exc.t, exc.reason)

    def drain(self):
        rows, events = self.loop.rows, self.loop.events
        self.loop.rows, self.loop.events = [], []
        return rows, events

    def divergence(self) -> tuple[float, str] | None:
        return self._divergence

    def accumulators(self) -> np.ndarray:
        return np.asarray(self.loop.accumulators)

    def channel_states(self):
        f, b = self.loop.forward, self.loop.backward
        if isinstance(f, KernelChannel):
            return np.asarray(f.state), np.asarray(b.state)
        return None
