"""MODELS.md's discrete rules written again, independently of telesurg's kernels, for the tests.

Nothing here imports a kernel: each rule is written the way MODELS.md states
it, in numpy, so a test that compares a logged run with these functions
checks the testbed against the spec, not against itself. The only things
taken from telesurg are the per-packet random draws
(``telesurg.network.draws.packet_draws``: one J per packet, NaN when lost),
since an implementation cannot re-derive a run's random numbers otherwise,
and the logged arrays themselves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from telesurg.mcaplog import read_state_log
from telesurg.network.draws import packet_draws


def base_args(duration: float = 0.3) -> list[str]:
    """A short run logging every step (dt = 1 ms), so a test can re-derive each one."""
    return [f"simulation.duration={duration}", "simulation.log_rate=1000"]


# -- network (MODELS.md section 2) ------------------------------------------------------------

@dataclass
class Direction:
    """One direction's packet process over steps 0..n, as MODELS.md section 2 defines it."""

    sends: np.ndarray  # send step s of each packet
    delays: np.ndarray  # D_s in steps, -1 if the packet is lost
    held: np.ndarray  # per step k = 0..n: send step of the held sample, -1 for the t = 0 sample
    sent: int
    lost: int
    stale: int

    def age(self) -> np.ndarray:
        """(k - s) in steps, s = 0 for the t = 0 sample."""
        k = np.arange(self.held.size)
        return k - np.maximum(self.held, 0)

    def source(self) -> np.ndarray:
        """The step whose sample is held at each k (0 for the t = 0 sample)."""
        return np.maximum(self.held, 0)


def direction(scenario, which: str, min_steps: int = 0) -> Direction:
    """Simulate one direction's packets from the spec, with the run's draws.

    min_steps: 1 for wave variables (a packet delay below one step is taken as one step).
    """
    c = scenario.channel
    dt = scenario.simulation.timestep
    n = scenario.steps
    period = round(c.send_period / dt) if c.send_period is not None else 1
    playout = round(c.playout_delay / dt)
    sends = np.arange(0, n + 1, period)
    trace = c.trace_ms(which)
    if trace:
        # A trace replaces base, profile, jitter and loss: its delay in ms per packet, cycled.
        ms = np.asarray(trace, dtype=float)
        jitter = ms[np.arange(sends.size) % ms.size] / 1000.0
        base, amplitude, frequency = 0.0, 0.0, 0.0
    else:
        base = getattr(c, f"{which}_delay")
        amplitude, frequency = c.delay_amplitude, c.delay_frequency
        if c.jitter != "none" or c.loss != "none" or c.forward_trace_ms or c.backward_trace_ms:
            jitter = packet_draws(c, which, sends.size)
        else:
            jitter = np.zeros(sends.size)
    delays = np.empty(sends.size, dtype=int)
    for i, s in enumerate(sends):
        if math.isnan(jitter[i]):
            delays[i] = -1
            continue
        profile = base + amplitude * math.sin(2.0 * math.pi * frequency * (s * dt))
        delays[i] = max(min_steps, round((profile + float(jitter[i])) / dt))
    ok = delays >= 0
    arrival = np.where(ok, sends + delays, np.iinfo(int).max)
    held = np.empty(n + 1, dtype=int)
    for k in range(n + 1):
        # among the packets arrived by k (and, with a playout buffer, sent at or before k - N_p):
        # the one with the largest send step; else the t = 0 sample
        qualifies = ok & (arrival <= k) & (sends <= k - playout)
        held[k] = sends[qualifies].max() if qualifies.any() else -1
    ever_held = set(held[held >= 0].tolist())
    arrived = ok & (arrival <= n)
    stale = sum(1 for s in sends[arrived] if s not in ever_held)
    return Direction(sends, delays, held, int(sends.size), int((~ok).sum()), stale)


def network_figures(d: Direction, dt: float) -> dict:
    """summary.json's per-direction counters, counted over steps 0..n."""
    age = d.age()
    return {"sent": d.sent, "lost": d.lost, "stale": d.stale, "mean_age": float(age.mean()) * dt,
            "max_age": float(age.max()) * dt}


# -- arms ------------------------------------------------------------------------------------

def true_theta(arm) -> np.ndarray:
    return np.array([arm.m2 * arm.l2 ** 2, arm.m2 * arm.l1 * arm.l2, (arm.m1 + arm.m2) * arm.l1 ** 2])


def gravity(q: np.ndarray, theta: np.ndarray, l1: float, g: float) -> np.ndarray:
    """G(q; theta) = (g/l1) [theta3 c1 + theta2 c12, theta2 c12], per row of q."""
    q = np.atleast_2d(q)
    c1, c12 = np.cos(q[:, 0]), np.cos(q[:, 0] + q[:, 1])
    return (g / l1) * np.stack([theta[2] * c1 + theta[1] * c12, theta[1] * c12], axis=1)


def gravity_theta(mode: str, scenario, side: str) -> np.ndarray:
    if mode == "true":
        return true_theta(getattr(scenario, side))
    if mode == "estimate":
        return np.asarray(scenario.controller.theta_hat0, dtype=float)
    return np.zeros(3)


def tip_and_velocity(q: np.ndarray, dq: np.ndarray, l1: float, l2: float) -> tuple[np.ndarray, np.ndarray]:
    """Tip position and x' = J q' per row."""
    s1, c1 = np.sin(q[:, 0]), np.cos(q[:, 0])
    s12, c12 = np.sin(q[:, 0] + q[:, 1]), np.cos(q[:, 0] + q[:, 1])
    tip = np.stack([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12], axis=1)
    vx = (-l1 * s1 - l2 * s12) * dq[:, 0] - l2 * s12 * dq[:, 1]
    vy = (l1 * c1 + l2 * c12) * dq[:, 0] + l2 * c12 * dq[:, 1]
    return tip, np.stack([vx, vy], axis=1)


def regressor(q, dq, lam, l1: float, g: float) -> np.ndarray:
    """NOTES.md's Y(q, q'), written out row by row; ``lam`` one number or one per joint (MODELS.md 1).

    Per joint, Y theta = M Lambda q' + C Lambda q - G with Lambda = diag(lam), built column by column from
    M = theta1 M1 + theta2 M2 + theta3 M3, C = theta2 C2 and G = theta2 G2 + theta3 G3 (NOTES.md eq. 3).
    """
    if np.ndim(lam):
        q1, q2 = q
        d1, d2 = dq
        c2, s2, c1, c12 = math.cos(q2), math.sin(q2), math.cos(q1), math.cos(q1 + q2)
        gl = g / l1
        a, b = np.asarray(lam) * np.asarray(dq), np.asarray(lam) * np.asarray(q)
        m1, m2, m3 = np.array([[1, 1], [1, 1]]), np.array([[2 * c2, c2], [c2, 0]]), np.array([[1, 0], [0, 0]])
        c_2 = np.array([[-s2 * d2, -s2 * (d1 + d2)], [s2 * d1, 0.0]])
        g2, g3 = gl * np.array([c12, c12]), gl * np.array([c1, 0.0])
        return np.stack([m1 @ a, m2 @ a + c_2 @ b - g2, m3 @ a - g3], axis=1)
    q1, q2 = q
    d1, d2 = dq
    c2, s2, c1, c12 = math.cos(q2), math.sin(q2), math.cos(q1), math.cos(q1 + q2)
    gl = g / l1
    return np.array([
        [lam * (d1 + d2), lam * (2 * c2 * d1 + c2 * d2 - s2 * d2 * q1 - s2 * (d1 + d2) * q2) - gl * c12,
         lam * d1 - gl * c1],
        [lam * (d1 + d2), lam * (c2 * d1 + s2 * d1 * q1) - gl * c12, 0.0]])


def run_and_read(scenario, out, **kw):
    """simulate() into out; the run's state log and summary.json."""
    import json

    from telesurg.runner import simulate

    result = simulate(scenario, out, progress=False, **kw)
    assert result.status == "ok", result.message
    return read_state_log(out), json.loads((out / "summary.json").read_text())


def state_messages(out) -> list[bytes]:
    """The raw /telesurg/state message bytes of a run directory, in log order."""
    from mcap.reader import make_reader

    from telesurg.mcaplog import STATE_TOPIC

    with open(out / "run.mcap", "rb") as f:
        return [m.data for _, c, m in make_reader(f).iter_messages(topics=[STATE_TOPIC])]


def events(out) -> list[tuple[float, str]]:
    """(t, message) of every /telesurg/events entry of a run directory."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from telesurg.foxglove_scene import EVENTS_TOPIC

    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.log_time / 1e9, d.message)
                for _, _, m, d in reader.iter_decoded_messages(topics=[EVENTS_TOPIC])]


# -- motion (MODELS.md section 4) --------------------------------------------------------------

def cardiac_waveform(tissue, t: float) -> tuple[float, float]:
    """w(t) and its analytic derivative: heartbeat plus respiration harmonics, h from 1."""
    w = dw = 0.0
    for rate, weights, phases in ((tissue.heart_rate, tissue.cardiac_harmonics, tissue.cardiac_phases),
                                  (tissue.respiration_rate, tissue.respiration_harmonics,
                                   tissue.respiration_phases)):
        phases = phases or (0.0,) * len(weights)
        for h, (c, phi) in enumerate(zip(weights, phases), start=1):
            omega = h * 2.0 * math.pi * rate
            w += c * math.sin(omega * t + phi)
            dw += c * omega * math.cos(omega * t + phi)
    return w, dw


def motion(tissue, t: float) -> tuple[float, float, float]:
    """(a(t), surface displacement w_s(t), w_s'(t))."""
    if tissue.motion == "cardiac":
        w, dw = cardiac_waveform(tissue, t)
        return tissue.active_amplitude * w, tissue.surface_amplitude * w, tissue.surface_amplitude * dw
    a = tissue.active_amplitude * math.sin(tissue.active_omega * t)
    ws = tissue.surface_amplitude * math.sin(tissue.surface_omega * t)
    return a, ws, tissue.surface_amplitude * tissue.surface_omega * math.cos(tissue.surface_omega * t)


# -- tissue (MODELS.md section 3) --------------------------------------------------------------

def gl_weights(nu: float, n: int) -> np.ndarray:
    w = np.empty(n)
    w[0] = 1.0
    for j in range(1, n):
        w[j] = w[j - 1] * (1.0 - (nu + 1.0) / j)
    return w


class Model:
    """One axis of a tissue model, stepped by MODELS.md's table: force(delta, rate, a) -> F, then advance."""

    def __init__(self, tissue, dt: float) -> None:
        self.name = tissue.model
        self.t = tissue
        self.dt = dt
        self.state = 0.0
        self.history: list[float] = []
        if self.name == "fractional":
            f = tissue.fractional
            self.taps = round(f.memory / dt)
            self.w = gl_weights(f.order, self.taps)

    def fractional_derivative(self, delta: float) -> float:
        """dt^-nu sum_{j<L} w_j (delta(k-j) - delta(k-L)), delta(i) = 0 for i < 0."""
        self.history.append(delta)
        k = len(self.history) - 1
        f = self.t.fractional
        at = lambda i: self.history[i] if i >= 0 else 0.0  # noqa: E731
        tail = at(k - self.taps)
        return self.dt ** -f.order * sum(self.w[j] * (at(k - j) - tail) for j in range(self.taps))

    def force(self, delta: float, rate: float, a: float) -> float:
        t, dt = self.t, self.dt
        if self.name == "elastic":
            return t.elastic.stiffness * delta + a
        if self.name == "kelvin_voigt":
            return t.kelvin_voigt.stiffness * delta + t.kelvin_voigt.damping * rate + a
        if self.name == "hunt_crossley":
            h = t.hunt_crossley
            power = abs(delta) ** h.exponent
            return h.stiffness * power * np.sign(delta) + h.damping * power * rate + a
        if self.name == "fractional":
            f = t.fractional
            return f.stiffness * delta + f.coefficient * self.fractional_derivative(delta) + a
        if self.name == "kelvin_boltzmann":
            e = math.exp(-dt / t.relaxation_time)
            applied = self.state
            self.state = e * self.state + (1 - e) * (t.stiffness * delta + t.damping * rate + a)
            return applied
        if self.name == "maxwell":
            m = t.maxwell
            e = math.exp(-dt / (m.damping / m.stiffness))
            applied = self.state
            self.state = e * self.state + (1 - e) * m.damping * rate
            return applied + a
        raise ValueError(self.name)


def tissue_run(scenario, log) -> dict[str, np.ndarray]:
    """F_e, penetration, contact and a(t) of every logged step, from the logged slave tip alone."""
    t = scenario.tissue
    dt = scenario.simulation.timestep
    tip, vel = tip_and_velocity(log["slave.q"], log["slave.dq"], scenario.slave.l1, scenario.slave.l2)
    n = log.t.size
    force = np.zeros((n, 2))
    penetration = np.zeros(n)
    contact = np.zeros(n, dtype=bool)
    active = np.zeros(n)
    if t.contact == "attached":
        axes = [Model(t, dt), Model(t, dt)]
        for k in range(n):
            a, _, _ = motion(t, k * dt)
            active[k] = a
            for i in range(2):
                force[k, i] = axes[i].force(tip[k, i] - tip[0, i], vel[k, i], a)
        return {"force": force, "active": active, "tip": tip, "vel": vel}
    model = Model(t, dt)
    for k in range(n):
        a, ws, dws = motion(t, k * dt)
        active[k] = a
        p = (tip[0, 1] + t.surface_offset + ws) - tip[k, 1]
        penetration[k] = p
        contact[k] = p > 0
        if contact[k]:
            f = model.force(p, dws - vel[k, 1], a)
            force[k] = (0.0, -max(f, 0.0))
        else:
            model.force(0.0, 0.0, 0.0)  # driven with zeros; nothing applied
    return {"force": force, "active": active, "penetration": penetration, "contact": contact, "tip": tip,
            "vel": vel}


# -- operator (MODELS.md section 5) -------------------------------------------------------------

def minimum_jerk_target(waypoints, t: float) -> np.ndarray:
    """x_d(t) - x_home: minimum-jerk segments between waypoints, held before the first and after the last."""
    w = np.asarray(waypoints, dtype=float)
    if t <= w[0, 0]:
        return w[0, 1:].copy()
    if t >= w[-1, 0]:
        return w[-1, 1:].copy()
    i = int(np.searchsorted(w[:, 0], t, side="right")) - 1
    s = (t - w[i, 0]) / (w[i + 1, 0] - w[i, 0])
    return w[i, 1:] + (w[i + 1, 1:] - w[i, 1:]) * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
