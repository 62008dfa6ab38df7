"""The closed loop: a sampled-data controller inside MuJoCo's mjcb_control.

:class:`ClosedLoop` is the callable installed as ``mjcb_control``. Each
physics step k it reads the state at t_k = k dt, runs operator, channels,
controllers and tissue once, and writes ctrl and xfrc_applied. Those outputs
are held for the whole step (zero-order hold): under RK4 MuJoCo calls the
callback at every stage, and only the first call of a step -- the one
:meth:`ClosedLoop.step` arms -- samples and advances the controller's state.

Per-step order (all quantities at t_k, outputs held over [t_k, t_k+1)):
    1. q, q' of both arms; tip positions and velocities (true link lengths)
    2. F_h(k) from the operator model, F_e(k) from the tissue model
    3. r_m(k), r_s(k) into the channels; r_s(k - N_b), r_m(k - N_f) out
    4. tau_m(k), tau_s(k); theta_hat(k) -> theta_hat(k+1)
    5. write tau, F_h at the master tip, -F_e at the slave tip, +F_e on the tissue
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco

from telesurg.channel import Channel, DelayLine
from telesurg.control import AdaptiveSide, SideController
from telesurg.dynamics import tip_terms
from telesurg.model import Plant
from telesurg.operator import ImpedanceOperator, ImpedanceParams, OperatorModel
from telesurg.scenario import Scenario
from telesurg.tissue import (
    AttachedTissue,
    HeartSurface,
    KelvinBoltzmannParams,
    TissueModel,
    UnilateralTissue,
)

#: Joint torque beyond which a step counts as diverged (N m). Checked every
#: step, before MuJoCo sees the torque, so a blow-up is reported here rather
#: than as MuJoCo's bad-control warning.
MAX_TORQUE = 1e6


class Diverged(RuntimeError):
    """The run left its documented bounds; ``t`` is the sim time it was caught at."""

    def __init__(self, t: float, reason: str) -> None:
        super().__init__(f"run diverged at t = {t:.3f} s: {reason}")
        self.t = t
        self.reason = reason


class Sample(NamedTuple):
    """Everything the loop computed at one step, as logged on /telesurg/state.

    A NamedTuple: it is built on every logged step, and a frozen dataclass
    costs six times as much to construct.
    """

    step: int
    t: float  # s
    q_master: tuple[float, float]  # rad
    dq_master: tuple[float, float]  # rad/s
    tau_master: tuple[float, float]  # N m
    theta_hat_master: tuple[float, float, float]  # theta_hat(k), the value used in tau(k)
    tip_master: tuple[float, float]  # m, arm plane, relative to the shoulder
    q_slave: tuple[float, float]
    dq_slave: tuple[float, float]
    tau_slave: tuple[float, float]
    theta_hat_slave: tuple[float, float, float]
    tip_slave: tuple[float, float]
    operator_force: tuple[float, float]  # F_h, N
    tissue_force: tuple[float, float]  # F_e, N (the slave feels -F_e)
    sync_error: tuple[float, float]  # q_master(t - T_f) - q_slave(t), rad
    tissue_height: float  # m, drawn tissue surface height in the slave's plane
    remote_tip: tuple[float, float]  # master tip as the slave receives it (T_f late)
    qpos: tuple[float, ...]  # every joint of the model at t_k (model order)
    tissue_position: tuple[float, float, float]  # world, m
    tissue_quaternion: tuple[float, float, float, float]  # world, MuJoCo order w, x, y, z


class ClosedLoop:
    """Bilateral tele-surgery loop, installed as mjcb_control (see module doc)."""

    def __init__(
        self,
        plant: Plant,
        master: SideController,
        slave: SideController,
        forward: Channel,
        backward: Channel,
        operator: OperatorModel,
        tissue: TissueModel,
        sync_delay: Channel,
        timestep: float,
        sample_every: int = 1,
    ) -> None:
        self.plant = plant
        self.master, self.slave = master, slave
        self.forward, self.backward = forward, backward
        self.operator, self.tissue = operator, tissue
        self.sync_delay = sync_delay
        self.dt = timestep
        self.sample_every = sample_every
        self.step_index = 0  # steps sampled so far
        self.calls = 0  # mjcb_control invocations (RK4: several per step)
        self.sample: Sample | None = None  # set every sample_every steps
        self.error: BaseException | None = None
        self._armed = False
        self._tissue_rest = 0.0  # drawn surface height at t = 0
        self._bound_to: mujoco.MjData | None = None
        # Flat memoryviews of the bound MjData's arrays (see _bind).
        self._qpos: memoryview | None = None
        self._qvel: memoryview | None = None
        self._ctrl: memoryview | None = None
        self._xpos: memoryview | None = None
        self._xquat: memoryview | None = None
        self._xfrc: memoryview | None = None
        self._addresses: tuple = ()
        self._methods: tuple = ()

    @classmethod
    def from_scenario(cls, plant: Plant, scenario: Scenario) -> ClosedLoop:
        """The paper's loop (NOTES.md) with the scenario's parameters."""
        dt = scenario.simulation.timestep
        c = scenario.controller

        def side(name: str) -> AdaptiveSide:
            arm = getattr(scenario, name)
            return AdaptiveSide(c.lambda_, c.coupling_gain, c.adaptation_gain, c.theta_hat0,
                                arm.l1, scenario.simulation.gravity, dt)

        o, ts = scenario.operator, scenario.tissue
        operator = ImpedanceOperator(
            ImpedanceParams(o.stiffness, o.damping, o.mass, o.intent_amplitude,
                            o.intent_omega, o.intent_direction), dt)
        kb = KelvinBoltzmannParams(ts.stiffness, ts.damping, ts.relaxation_time,
                                   ts.active_amplitude, ts.active_omega)
        tissue: TissueModel
        if ts.contact == "attached":
            tissue = AttachedTissue(kb, dt)
        else:
            tissue = UnilateralTissue(
                kb, HeartSurface(ts.surface_offset, ts.surface_amplitude, ts.surface_omega), dt)
        forward = scenario.delay_steps("forward")
        return cls(plant, side("master"), side("slave"), DelayLine(forward),
                   DelayLine(scenario.delay_steps("backward")), operator, tissue,
                   DelayLine(forward), dt,
                   math.gcd(scenario.log_every, scenario.pose_every, scenario.scene_every))

    def step(self, model: mujoco.MjModel, data: mujoco.MjData, _mj_step=mujoco.mj_step) -> None:
        """One physics step with this loop sampling once at its start."""
        self._armed = True
        _mj_step(model, data)
        if self._armed:
            self._armed = False
            raise RuntimeError("mj_step ran without calling mjcb_control: is the loop installed?")
        if self.error is not None:
            raise self.error

    def sample_final(self, model: mujoco.MjModel, data: mujoco.MjData) -> Sample:
        """Sample the current state without stepping: the state at t = duration.

        Runs mj_forward with the loop armed, so the callback samples step N
        like any other (its outputs are computed but never integrated).
        """
        every, self.sample_every = self.sample_every, 1
        try:
            self._armed = True
            mujoco.mj_forward(model, data)
        finally:
            self.sample_every = every
        if self._armed:
            self._armed = False
            raise RuntimeError("mj_forward ran without calling mjcb_control: is the loop installed?")
        if self.error is not None:
            raise self.error
        sample, self.sample = self.sample, None
        assert sample is not None
        return sample

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.calls += 1
        if self._armed:  # else: a later RK4 stage of the same step, outputs held
            self._armed = False
            try:
                self._sample(data)
            except BaseException as exc:  # re-raised by step(): exceptions must not cross C
                self.error = exc

    def _bind(self, data: mujoco.MjData) -> None:
        # Element writes through memoryviews cost a tenth of NumPy's setitem,
        # and one tuple of addresses replaces a dozen attribute look-ups a step.
        p = self.plant
        am, as_ = p.master, p.slave
        self._bound_to = data
        self._qpos = memoryview(data.qpos)
        self._qvel = memoryview(data.qvel)
        self._ctrl = memoryview(data.ctrl)
        self._xpos = memoryview(data.xpos.reshape(-1))
        self._xquat = memoryview(data.xquat.reshape(-1))
        self._xfrc = memoryview(data.xfrc_applied.reshape(-1))
        self._addresses = (
            *am.qpos, *am.qvel, *as_.qpos, *as_.qvel, *am.ctrl, *as_.ctrl, p.tissue_ctrl,
            6 * am.tip_body, 6 * as_.tip_body, 6 * p.tissue_body, *am.lengths, *as_.lengths)
        # Bound methods, looked up once: a method look-up per call costs more
        # than most of the arithmetic it runs.
        self._methods = (
            self.operator.force, self.tissue.force, self.tissue.surface_height,
            self.master.message, self.slave.message, self.master.torque, self.slave.torque,
            self.forward.transmit, self.backward.transmit, self.sync_delay.transmit)

    def _sample(self, data: mujoco.MjData) -> None:
        if data is not self._bound_to:
            self._bind(data)
        (pm1, pm2, vm1, vm2, ps1, ps2, vs1, vs2, cm1, cm2, cs1, cs2, ct,
         fm, fs, ft, l1m, l2m, l1s, l2s) = self._addresses
        k = self.step_index
        t = k * self.dt
        qpos, qvel = self._qpos, self._qvel
        qm = (qpos[pm1], qpos[pm2])
        dqm = (qvel[vm1], qvel[vm2])
        qs = (qpos[ps1], qpos[ps2])
        dqs = (qvel[vs1], qvel[vs2])

        (operator_force, tissue_force, surface_height, master_message, slave_message,
         master_torque, slave_torque, forward, backward, sync_delay) = self._methods

        xm, ym, vxm, vym = tip_terms(qm[0], qm[1], dqm[0], dqm[1], l1m, l2m)
        xs, ys, vxs, vys = tip_terms(qs[0], qs[1], dqs[0], dqs[1], l1s, l2s)
        f_h = operator_force(t, (xm, ym), (vxm, vym))
        f_e = tissue_force(t, (xs, ys), (vxs, vys))

        at_slave = forward(master_message(qm, dqm))
        at_master = backward(slave_message(qs, dqs))
        logged = k % self.sample_every == 0
        if logged:  # theta_hat(k), before torque() advances it
            theta_m, theta_s = self.master.theta_hat, self.slave.theta_hat
        tau_m = master_torque(qm, dqm, at_master)
        tau_s = slave_torque(qs, dqs, at_slave)
        q_delayed, tip_delayed = sync_delay((qm, (xm, ym)))
        lim = MAX_TORQUE
        # Chained comparisons are False for NaN too.
        if not (-lim <= tau_m[0] <= lim and -lim <= tau_m[1] <= lim
                and -lim <= tau_s[0] <= lim and -lim <= tau_s[1] <= lim):
            raise Diverged(t, f"|tau| > {lim:g} N m or non-finite")

        ctrl = self._ctrl
        ctrl[cm1], ctrl[cm2] = tau_m
        ctrl[cs1], ctrl[cs2] = tau_s
        height = surface_height(t)
        if k == 0:
            self._tissue_rest = height
        ctrl[ct] = height - self._tissue_rest
        xfrc = self._xfrc  # row-major (nbody, 6): force x, y, z, torque x, y, z
        xfrc[fm] = f_h[0]
        xfrc[fm + 2] = f_h[1]
        xfrc[fs] = -f_e[0]
        xfrc[fs + 2] = -f_e[1]
        xfrc[ft + 2] = f_e[1]

        if logged:
            tb = self.plant.tissue_body
            self.sample = Sample(
                k, t, qm, dqm, tau_m, theta_m, (xm, ym), qs, dqs, tau_s, theta_s, (xs, ys),
                f_h, f_e, (q_delayed[0] - qs[0], q_delayed[1] - qs[1]), height, tip_delayed,
                tuple(qpos), tuple(self._xpos[3 * tb:3 * tb + 3]), tuple(self._xquat[4 * tb:4 * tb + 4]))
        self.step_index = k + 1
