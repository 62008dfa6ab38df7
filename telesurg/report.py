"""The paper's Section 6 claims, each measured on a run's log and given a verdict.

Measures (defined once here, quoted in report.md):

- TRACKING: the settling time of ``max_j |e_j(t)|``, e = q_m(t - T_f) - q_s(t),
  to 5% of ``max_j |e_j(0)|``: the earliest logged t after which it stays below.
- CONVERGENCE: max over the final 5 s of ``max_j |e_j|`` divided by ``max_j |e_j(0)|``;
  "converges towards zero" when below 1%.
- VELOCITY TRACKING: the settling time of the velocity error
  q_m'(t - T_f) - q_s'(t) to 5% of its peak (both arms start at rest).
- TRANSPARENCY: over the final 5 s, mean ``|f_h1 - f_c1|`` divided by
  mean ``(|f_h1| + |f_c1|) / 2``; "converge to each other" when below 10%.
- PARAMETER SETTLING: the earliest t after which ``|theta_hat'|`` <= 1% of
  ``|theta_hat|`` per second at every logged sample, for each side; "about 2 s"
  when within [1, 3] s.
- STATE NORM: ``|X(t)|``, X = [q_m, q_s, q_m', q_s', e_m, e_s] with
  e_m = q_s(t - T_b) - q_m(t), e_s = q_m(t - T_f) - q_s(t) (NOTES.md, eq. 11);
  the peak is its max over the run, the ultimate sup its max over the final 5 s.

The claims are the paper's, about its adaptive law: a run of any other law
(pd, passive_pd, wave, or a law of the user's own) gets no verdicts, only the
metrics table (MODELS.md section 6), which every report has: from the
summary.json beside the log when it tells of this run, else recomputed from
the log's samples (:func:`log_metrics`). report.md opens with what the run
was (:mod:`telesurg.describe`).

A task-space run (MODELS.md 8) couples two different arms at their tips, and
its sync error is the tip's tracking error p* - p_s (m): its table gives the
task metrics (tracking, orientation, force-feedback error, clutch presses, RCM
drift) instead of the joint sync-error rows, and its report the tip's
tracking instead of the joint state norm.

A law with an energy book (MODELS.md 9.1) adds the passivity violation per
side (<= 0 is passive), its final book and, for energy_tank, the lowest tanks
to the table, and energy.png to the figures; a joint-space run adds
transparency's relative error (9.4), an mmt run its final estimate of the
tissue and the estimate's error against the tissue's true values (9.5), with
mmt_estimate.png. A run whose law logs none of these gets none of the rows.

Everything is computed from the MCAP log; nothing here runs the simulator
except :func:`reproduce`, which runs the scenarios and then reads their logs
like any other.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from telesurg import describe
from telesurg.dynamics import theta_from_masses, tip_jacobian
from telesurg.figures import (
    FIGURES,
    PASSIVITY_FIGURES,
    TASK_FIGURES,
    Format,
    draw_delay_sweep,
    draw_figures,
    figure_title,
    force_magnitude,
    force_scale,
    has_energy_book,
    has_mmt_estimate,
    has_tanks,
    lost_packet_times,
    mmt_truth,
    velocity_error,
)
from telesurg.mcaplog import LogError, StateLog, read_state_log, resolve_log_path, scenario_of
from telesurg.metrics import (
    SETTLING_FRACTION,
    ULTIMATE_WINDOW,
    delayed,
    final_window,
    parameter_settling_time,
    rms,
    settling_time,
    settling_time_to,
    state_norm,
)
from telesurg.outputs import RUN_DERIVED, remove_stale, write_text_atomic
from telesurg.scenario import Scenario
from telesurg.summary import settling_text
from telesurg.theory import UltimateBound, theorem2_bound

TRACKING_FRACTION = 0.05
CONVERGED_FRACTION = 0.01
TRANSPARENCY_FRACTION = 0.10
PARAMETER_RATE = 0.01  # per second
SWEEP_DELAYS = (0.0, 0.1, 0.5, 1.0, 2.0)


#: A claim of the paper's Section 6 speaks of the first 3 s, then of a final ULTIMATE_WINDOW:
#: a finished run shorter than this gets the verdict "n/a".
CLAIM_HORIZON = 3.0  # s
MIN_CLAIM_DURATION = CLAIM_HORIZON + ULTIMATE_WINDOW


@dataclass(frozen=True)
class Claim:
    """One claim of the paper's Section 6 and what a run says about it.

    ``claim`` the paper's words, ``measured`` the run's number, ``definition`` how it is measured
    (the module docstring's measures), ``agrees`` the verdict (None: the run cannot speak to it)
    and ``note`` why, when it needs saying.
    """

    claim: str
    measured: str
    definition: str
    agrees: bool | None  # None: the run cannot speak to this claim (verdict "n/a", note says why)
    note: str = ""

    @property
    def verdict(self) -> str:
        """The verdict in report.md: "agrees", "differs" or "n/a"."""
        return "n/a" if self.agrees is None else "agrees" if self.agrees else "differs"


@dataclass(frozen=True)
class RunStatus:
    """How a logged run ended, read from its log (and its summary.json, if beside it, for the reason)."""

    finished: bool  # the log reaches t = duration
    end_time: float  # s, last logged /telesurg/state
    duration: float  # s, the scenario's
    message: str  # "" when finished; else what stopped it

    def claims_note(self) -> str:
        """Why no claim of this run gets a verdict ('' when they can)."""
        if not self.finished:
            return f"the run did not finish ({self.message})"
        if self.duration < MIN_CLAIM_DURATION - 1e-9:
            return (f"the run lasts {self.duration:g} s, and a claim needs at least {MIN_CLAIM_DURATION:g} s "
                    f"({CLAIM_HORIZON:g} s to settle, then the final {ULTIMATE_WINDOW:g} s)")
        return ""


def run_status(log: StateLog, log_path: str | Path | None = None) -> RunStatus:
    """Whether the log's run finished: its last sample is at t = duration (a run that diverged, failed
    or was interrupted stops logging early). The reason comes from summary.json beside the log when it
    tells of this run, else the message says only where the log ends."""
    s = log.scenario()
    duration, end = s.simulation.duration, float(log.t[-1])
    if end >= duration - 0.5 * s.simulation.timestep:
        return RunStatus(True, end, duration, "")
    message = f"its log ends at t = {end:.3g} s of {duration:g} s: it diverged, failed or was interrupted"
    if log_path is not None:
        summary = Path(log_path).parent / "summary.json"
        try:
            data = json.loads(summary.read_text())
            told = str(data["message"]) if data["status"] in ("diverged", "failed", "interrupted") else ""
            if told and abs(float(data["sim_time"]) - end) <= 0.05 * duration + 0.1:
                message = told.removeprefix("run ")
        except (OSError, ValueError, KeyError, TypeError):
            pass
    return RunStatus(False, end, duration, message)


_SYNCHRONISED = ("The run starts synchronised (e(0) = 0): a settling time or a ratio to a fraction "
                 "of e(0) is undefined.")


def _not_applicable(claims: list[Claim], note: str) -> list[Claim]:
    note = f"{note[0].upper()}{note[1:]}, so it cannot speak to this claim."
    return [dataclasses.replace(c, agrees=None, note=note) for c in claims]


def _fmt(value: float | None, unit: str = "s") -> str:
    return "never" if value is None else f"{value:.3g} {unit}".strip()


def state_norm_of(log: StateLog) -> np.ndarray:
    """``|X(t)|`` of a run (see module doc)."""
    ch = log.scenario().channel
    qm, qs = log["master.q"], log["slave.q"]
    e_m = delayed(log.t, qs, ch.backward_delay) - qm
    e_s = delayed(log.t, qm, ch.forward_delay) - qs
    return state_norm(qm, qs, log["master.dq"], log["slave.dq"], e_m, e_s)


def _initial_conditions(s: Scenario) -> str:
    return (f"q_m(0) = {list(s.master.q0)} rad, q_s(0) = {list(s.slave.q0)} rad, both at rest")


def run_claims(log: StateLog, status: RunStatus | None = None) -> list[Claim]:
    """The claims one run can speak to (Figs. 4-9), "n/a" when the run did not finish or is too short
    (see :class:`RunStatus`); ``status`` defaults to :func:`run_status` of the log alone."""
    status = status or run_status(log)
    with np.errstate(all="ignore"):  # a degenerate run (one sample, all zero) yields nan, not noise
        claims = _run_claims(log)
    note = status.claims_note()
    return _not_applicable(claims, note) if note else claims


def _run_claims(log: StateLog) -> list[Claim]:
    s = log.scenario()
    t, e = log.t, log["sync_error"]
    e0 = float(np.max(np.abs(e[0])))
    final = final_window(t)
    claims = []

    track = settling_time_to(t, e, TRACKING_FRACTION * e0)
    tracked = track is not None and track < 3.0
    claims.append(Claim(
        "Joint tracking is reached in under 3 s from different initial conditions (Figs. 4, 5)",
        f"{_fmt(track)} (max abs e(0) = {e0:.3g} rad)",
        f"settling time of max_j abs(e_j) to {TRACKING_FRACTION:.0%} of max_j abs(e_j(0))",
        tracked if e0 > 0 else None,
        _SYNCHRONISED if e0 == 0 else "" if tracked else
        f"The paper gives no initial conditions; ours are {_initial_conditions(s)}. The error "
        "decays as a lightly damped oscillation (Fig. 5) whose envelope, not its first zero "
        "crossing, sets this time; the paper may have judged tracking by eye from Fig. 4."))

    ratio = float(np.max(np.abs(e[final]))) / e0 if e0 > 0 else math.nan
    claims.append(Claim(
        "The position error then converges towards zero (Fig. 5)",
        f"{ratio:.2e} of max abs e(0) over the final {ULTIMATE_WINDOW:g} s",
        f"max over the final {ULTIMATE_WINDOW:g} s of max_j abs(e_j), over max_j abs(e_j(0)); "
        f"towards zero when < {CONVERGED_FRACTION:.0%}",
        ratio < CONVERGED_FRACTION if e0 > 0 else None, _SYNCHRONISED if e0 == 0 else ""))

    ev = velocity_error(log)
    peak = float(np.max(np.abs(ev)))
    vtrack = settling_time_to(t, ev, TRACKING_FRACTION * peak)
    vtracked = vtrack is not None and vtrack < 3.0 if peak > 0 else None
    claims.append(Claim(
        "Velocities track likewise, in under 3 s (Figs. 6, 7)",
        f"{_fmt(vtrack)} (peak {peak:.3g} rad/s)",
        f"settling time of max_j abs(q_m'(t - T_f) - q_s'(t)) to {TRACKING_FRACTION:.0%} of its peak",
        vtracked,
        "The velocity error is zero throughout: there is nothing to settle." if vtracked is None else
        "" if vtracked else
        "The velocities ring down with the positions (Fig. 7); see the tracking row."))

    fh, fc = log["operator_force"][:, 0], log["tissue_force"][:, 0]
    gap = float(np.mean(np.abs(fh[final] - fc[final])))
    scale = float(np.mean((np.abs(fh[final]) + np.abs(fc[final])) / 2.0))
    relative = gap / scale if scale > 0 else math.inf
    # The same measure against -F_e, the tissue's force on the slave (each robot's external force).
    reaction_gap = float(np.mean(np.abs(fh[final] + fc[final]))) / scale if scale > 0 else math.inf
    agrees = relative < TRANSPARENCY_FRACTION
    claims.append(Claim(
        "Operator and environment forces f_h1 and f_c1 converge to each other (Fig. 8)",
        f"f_h1 -> {fh[-1]:.3g} N, f_c1 -> {fc[-1]:.3g} N; relative gap {relative:.2f} "
        f"({reaction_gap:.2f} against -f_c1)",
        f"mean abs(f_h1 - f_c1) over the final {ULTIMATE_WINDOW:g} s over the mean of "
        f"(abs(f_h1) + abs(f_c1))/2; converged when < {TRANSPARENCY_FRACTION:.0%}",
        agrees,
        "" if agrees else
        "f_h is the operator's force on the master, f_c = F_e the slave tip's force on the tissue "
        "(NOTES.md's signs, the plant's eq. 3). Both arms settle where the operator's and the "
        "tissue's springs balance the coupling, and the horizontal components end with opposite "
        f"signs. Against -F_e, the tissue's force on the slave, the same gap is {reaction_gap:.2f}"
        + (", which would count as converged" if reaction_gap < TRANSPARENCY_FRACTION else "")
        + ". The paper states no sign convention for Fig. 8 and calls this convergence unproven."))

    times = [parameter_settling_time(t, log[f"{side}.theta_hat"], PARAMETER_RATE)
             for side in ("master", "slave")]
    ok = all(x is not None and 1.0 <= x <= 3.0 for x in times)
    true = {side: theta_from_masses(a.m1, a.m2, a.l1, a.l2)
            for side, a in (("master", s.master), ("slave", s.slave))}
    final_error = {side: float(np.linalg.norm(log[f"{side}.theta_hat"][-1] - true[side])
                               / np.linalg.norm(true[side])) for side in true}
    near = [settling_time_to(t, (log[f"{side}.theta_hat"] - log[f"{side}.theta_hat"][-1])
                             / np.linalg.norm(log[f"{side}.theta_hat"][-1]), 0.1)
            for side in ("master", "slave")]
    claims.append(Claim(
        "Parameter estimates settle to steady values in about 2 s; they need not reach the "
        "true values (Fig. 9)",
        f"master {_fmt(times[0])}, slave {_fmt(times[1])} (within 10% of their final values from "
        f"{_fmt(near[0])}, {_fmt(near[1])}); final relative error from true theta: "
        f"master {final_error['master']:.2f}, slave {final_error['slave']:.2f}",
        f"earliest t after which abs(theta_hat') <= {PARAMETER_RATE:.0%} of abs(theta_hat) per "
        "second at every sample; about 2 s when in [1, 3] s",
        ok,
        "" if ok else
        "The estimates keep adapting while the arms still ring (Fig. 9): theta_hat' = Gamma Y^T r "
        "is driven by r = q' + lambda q, which only vanishes once the arms come to rest."))
    return claims


@dataclass(frozen=True)
class SweepPoint:
    """One run of the Theorem 1 delay sweep: its delay, its status, its state norm's peak and ultimate sup.

    The delay is in s, both ways; the ultimate sup is the norm's max over the final ULTIMATE_WINDOW s.
    """

    delay: float
    status: str
    peak: float
    ultimate: float


def theorem1_claim(points: list[SweepPoint]) -> Claim:
    """Theorem 1's claim (NOTES.md, Claims of Section 6): trajectories ultimately bounded for any delay.

    It agrees when every point of the delay sweep finished and ended below its peak state norm.
    """
    ok = all(p.status == "ok" and math.isfinite(p.ultimate) and p.ultimate < p.peak for p in points)
    measured = "; ".join(f"T = {p.delay:g} s: {p.ultimate:.3g}" for p in points)
    return Claim(
        "Theorem 1: trajectories are ultimately bounded for any constant delay",
        f"ultimate sup of the state norm: {measured}",
        f"sup of the state norm over the final {ULTIMATE_WINDOW:g} s, for the paper scenario at "
        "each delay (both ways); ultimately bounded when no run diverges and each ends below its "
        "peak",
        ok, "" if ok else "at least one delay diverged or ended at its peak state norm")


def theorem2_claim(bound: UltimateBound, measured_ultimate: float, measured_peak: float) -> Claim:
    """Theorem 2's claim (no delay, NOTES.md, Claims of Section 6): the ISS ultimate bound against the run.

    ``bound`` is telesurg.theory's computed bound; it agrees when ``measured_ultimate``, the run's
    ultimate sup of the state norm, stays under it (``measured_peak`` is reported beside it).
    """
    ok = measured_ultimate <= bound.bound
    return Claim(
        "Theorem 2 (no delay): ISS, ultimate bound c1^-1(c2(2 alpha_1 / (K_min omega)))",
        f"bound {bound.bound:.4g} vs measured ultimate sup {measured_ultimate:.3g} (peak "
        f"{measured_peak:.3g}): conservative by {bound.bound / measured_ultimate:.3g}x",
        f"telesurg.theory with omega = {bound.omega:g}, beta_m = {bound.beta_m:g}, beta_s = "
        f"{bound.beta_s:g}, K_min = {bound.k_min:g}, alpha_1 = {bound.alpha_1:.4g}, "
        f"sqrt(p_max/p_min) = {math.sqrt(bound.p_max / bound.p_min):.4g}",
        ok,
        "The measured state stays under the bound, which is consistent with Theorem 2 but does "
        "not prove the number a valid bound: eq. 15 (kept as printed) drops the operator's "
        "K_h x and M_h x'' and the tissue's beta x terms, and beta_m = B_h ignores that Cartesian "
        "damping gives no joint damping at q2 = 0, where the arms end up." if ok else
        "the measured state leaves the computed bound: check the choices")


def markdown(claims: list[Claim], title: str, extra: str = "", status: str = "", heading: str = "#") -> str:
    """The claims table under ``heading title``, then why some differ or are n/a (one level down)."""
    lines = [f"{heading} {title}", ""]
    sub = heading + "#"
    if status:
        lines += [f"**{status}**", ""]
    lines += ["| claim | measured | definition | verdict |", "|---|---|---|---|"]
    for c in claims:
        lines.append(f"| {c.claim} | {c.measured} | {c.definition} | **{c.verdict}** |")
    notes = [c for c in claims if c.note and c.agrees is not None]
    if notes:
        lines += ["", f"{sub} Where the simulation differs from the paper, and why", ""]
        lines += [f"- **{c.claim}** -- {c.note}" for c in notes]
    unmeasured = [c for c in claims if c.agrees is None]
    if unmeasured and len(unmeasured) == len(claims) and len({c.note for c in claims}) == 1:
        lines += ["", f"{sub} Why the verdicts are n/a", "",
                  unmeasured[0].note.replace("this claim", "any of these claims")]
    elif unmeasured:
        lines += ["", f"{sub} Why some verdicts are n/a", ""]
        lines += [f"- **{c.claim}** -- {c.note}" for c in unmeasured]
    return "\n".join(lines) + "\n" + (f"\n{extra}\n" if extra else "")


# -- Metrics (MODELS.md section 6), for every run -----------------------------------------------


def summary_beside(log: StateLog, log_path: str | Path | None) -> dict | None:
    """summary.json beside the log, if it tells of this run: the same law, the same end time and the
    same final sync error as the log's last sample (else None: it is another run's, or unreadable)."""
    if log_path is None:
        return None
    try:
        data = json.loads((Path(log_path).parent / "summary.json").read_text())
        s = log.scenario()
        same = (data["controller"]["law"] == s.controller.law
                and abs(float(data["sim_time"]) - float(log.t[-1])) <= 0.5 * s.simulation.timestep
                and np.allclose(data["sync_error"]["final"], log["sync_error"][-1], rtol=1e-12, atol=0.0)
                and isinstance(data.get("tissue"), dict) and isinstance(data.get("network"), dict))
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        return None
    return data if same else None


def log_metrics(log: StateLog) -> dict:
    """summary.json's metrics (MODELS.md 6), recomputed from the log's samples alone.

    Peaks, RMS and the sync error are over logged samples, as in summary.json;
    what summary.json sums over every physics step (time above the limit, the
    energies) or counts per step (sample ages, contact losses) is taken at the
    logged samples instead, each sample standing for one log period. Packets
    lost come from the scenario's draws; sent and stale are left unknown.
    """
    s = log.scenario()
    t, e = log.t, log["sync_error"]
    period = 1.0 / s.simulation.log_rate
    steps = slice(0, -1) if t[-1] >= s.simulation.duration - 0.5 * s.simulation.timestep else slice(None)
    force = force_magnitude(log)
    limit = s.metrics.force_limit
    contact = "penetration" in log.fields
    tissue = {
        "peak_force": float(force.max()), "rms_force": float(np.sqrt(np.mean(force * force))),
        "force_limit": limit, "time_above_limit": float(np.sum(force[steps] > limit)) * period,
        "peak_penetration": float(max(log["penetration"].max(), 0.0)) if contact else None,
        "contact_losses": (int(np.sum((log["in_contact"][:-1] != 0) & (log["in_contact"][1:] == 0)))
                           if contact and "in_contact" in log.fields else 0),
        "passive": (s.tissue.damping >= s.tissue.stiffness * s.tissue.relaxation_time
                    if s.tissue.model == "kelvin_boltzmann" else None),
    }
    power, jacobians = {}, {side: tip_jacobians(log, side) for side in ("master", "slave")}
    for side, key in (("master", "operator_force"), ("slave", "tissue_force")):
        velocity = np.einsum("kij,kj->ki", jacobians[side], log[f"{side}.dq"])
        power[side] = np.sum(log[key] * velocity, axis=1)[steps]
    net = np.cumsum(power["master"] - power["slave"]) * period
    energy = {"operator_in": float(np.sum(power["master"]) * period),
              "tissue_out": float(np.sum(power["slave"]) * period),
              "lowest_net_input": float(min(net.min(), 0.0)) if net.size else 0.0}
    network = {}
    for direction in ("forward", "backward"):
        key = f"{direction}_age"
        lost = lost_packet_times(log, direction)
        network[direction] = {
            "sent": None, "stale": None,
            "lost": None if lost is None else int(np.sum(lost <= t[-1])),
            "mean_age": float(np.mean(log[key])) if key in log.fields else None,
            "max_age": float(np.max(log[key])) if key in log.fields else None}
    margin = None
    from telesurg.control import LAWS

    if s.controller.law in LAWS and all(network[d]["max_age"] is not None for d in network):
        module = LAWS[s.controller.law]
        config = getattr(s.controller, s.controller.law) if module.Config is not None else s.controller
        margin = module.margin(config, network, s)
        margin = None if margin is None or not math.isfinite(margin) else float(margin)
    theta = ({side: [float(v) for v in log[f"{side}.theta_hat"][-1]] for side in ("master", "slave")}
             if "master.theta_hat" in log.fields else None)
    settle = settling_time(t, e, SETTLING_FRACTION)
    return {
        "sync_error": {"rms": [float(v) for v in rms(e)], "initial": [float(v) for v in e[0]],
                       "final": [float(v) for v in e[-1]], "settling_time": settle},
        "theta_hat": theta, "tissue": tissue, "energy": energy, "network": network,
        "controller": {"law": s.controller.law, "margin": margin},
        **({"task": task_metrics(log)} if s.task_space and "task.target" in log.fields else {}),
        **({"passivity": passivity_metrics(log)} if has_energy_book(log) else {}),
        **({"transparency": transparency_metrics(log, jacobians)} if not s.task_space else {}),
        **({"mmt": mmt_metrics(log)} if has_mmt_estimate(log) else {}),
    }


def tip_jacobians(log: StateLog, side: str) -> np.ndarray:
    """J(q) of one side's tip at each logged sample, (samples, dim, n): planar2's 2x2 (NOTES.md), an MJCF
    arm's linear rows of MuJoCo's tip Jacobian of its file (telesurg.arms)."""
    s = log.scenario()
    arm, q = getattr(s, side), log[f"{side}.q"]
    if arm.arm == "planar2":
        return np.array([tip_jacobian(q[i], arm.l1, arm.l2) for i in range(len(log.t))])
    from telesurg.arms import load

    model = load(arm.arm, gravity=s.simulation.gravity)
    return np.array([model.tip_jacobian(q[i])[:3] for i in range(len(log.t))])


def passivity_metrics(log: StateLog) -> dict:
    """summary.json's "passivity" (MODELS.md 9.1) from the log's samples: the final energy book, and for
    energy_tank its tanks (the violation max H_min - H, taken at the samples). Another law's violation
    needs its allowance, which the log does not hold: None."""
    energy = {f"{side}_{name}": float(np.asarray(log[f"energy.{side}_{name}"]).reshape(-1)[-1])
              for side in ("master", "slave") for name in ("in", "out", "dissipated")}
    out = {"violation": {"master": None, "slave": None}, "allowance": None, "energy": energy}
    if has_tanks(log):
        tank_min = getattr(log.scenario().controller, log.scenario().controller.law).tank_min
        tanks = {side: np.asarray(log[f"tank.{side}"], dtype=float).reshape(-1) for side in ("master", "slave")}
        out["violation"] = {side: float(tank_min - h.min()) for side, h in tanks.items()}
        out["tank"] = {side: float(h[-1]) for side, h in tanks.items()}
        out["tank_lowest"] = {side: float(h.min()) for side, h in tanks.items()}
    return out


def transparency_metrics(log: StateLog, jacobians: dict[str, np.ndarray]) -> dict:
    """summary.json's "transparency" (MODELS.md 9.4) from the log's samples, the very samples summary.json
    sums over: those in contact (every one, attached), with the same number of joints on both sides."""
    s = log.scenario()
    jm, js = jacobians["master"], jacobians["slave"]
    if jm.shape[2] != js.shape[2]:
        return {"samples": 0, "torque_error_rms": None, "relative_error": None}
    tau_h = np.einsum("kij,ki->kj", jm, log["operator_force"])
    tau_e = np.einsum("kij,ki->kj", js, log["tissue_force"])
    keep = (np.ones(len(log.t), dtype=bool) if s.tissue.contact != "unilateral" or "in_contact" not in log.fields
            else np.asarray(log["in_contact"]).reshape(-1) != 0)
    gap, force = float(np.sum((tau_h - tau_e)[keep] ** 2)), float(np.sum(tau_e[keep] ** 2))
    count = int(np.sum(keep))
    return {"samples": count, "torque_error_rms": math.sqrt(gap / count) if count else None,
            "relative_error": math.sqrt(gap / force) if force > 0.0 else None}


def mmt_metrics(log: StateLog) -> dict:
    """summary.json's "mmt" (MODELS.md 9.5) from the log's last sample, and the tissue's true values."""
    k, b, rest, samples = (float(np.asarray(log[f"mmt.{name}"]).reshape(-1)[-1])
                           for name in ("stiffness", "damping", "rest", "samples"))
    true_k, true_b = mmt_truth(log.scenario())
    return {"stiffness": k, "damping": b, "rest": rest, "samples": int(samples),
            "true_stiffness": true_k, "true_damping": true_b,
            "stiffness_error": None if true_k is None else (k - true_k) / true_k,
            "damping_error": None if true_b is None else (b - true_b) / true_b}


def task_metrics(log: StateLog) -> dict:
    """summary.json's "task" (MODELS.md 8) from the log's samples: the same samples summary.json
    accumulates, but clutch presses are counted between logged samples."""
    s = log.scenario()
    tracking = np.linalg.norm(log["sync_error"], axis=1)
    orientation = np.asarray(log["task.orientation_error"], dtype=float).reshape(-1)
    feedback = np.linalg.norm(log["task.feedback_error"], axis=1)
    clutch = np.asarray(log["task.clutch"]).reshape(-1) != 0
    drift = np.asarray(log["task.rcm_drift"], dtype=float).reshape(-1)

    def root_mean_square(v: np.ndarray) -> float:
        return float(np.sqrt(np.mean(v * v)))

    return {
        "tracking_rms_mm": 1e3 * root_mean_square(tracking), "tracking_peak_mm": 1e3 * float(tracking.max()),
        "orientation_rms_deg": math.degrees(root_mean_square(orientation)),
        "orientation_peak_deg": math.degrees(float(orientation.max())),
        "feedback_rms": root_mean_square(feedback), "feedback_peak": float(feedback.max()),
        "force_scale": force_scale(log),
        "clutch_count": int(clutch[0]) + int(np.sum(clutch[1:] & ~clutch[:-1])),
        "rcm_drift_peak_mm": 1e3 * float(drift.max()), "scale": s.teleop.scale,
    }


def run_metrics(log: StateLog, log_path: str | Path | None = None) -> tuple[dict, str]:
    """(metrics, where they come from): summary.json beside the log when it tells of this run, else
    :func:`log_metrics`."""
    summary = summary_beside(log, log_path)
    if summary is not None:
        return summary, "summary.json beside the log (every physics step)"
    return log_metrics(log), (f"recomputed from the log's samples at {log.scenario().simulation.log_rate:g} Hz "
                              "(no summary.json of this run beside it): time above the limit, energies, "
                              "ages and contact losses are sampled, not summed per step; a passivity violation "
                              "needs the allowance, which only summary.json holds (energy_tank's: its sampled tanks)")


def _number(value, unit: str = "", digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(f"{float(v):.{digits}g}" for v in value) + "]" + (f" {unit}" if unit else "")
    if isinstance(value, int):
        return f"{value:,}"
    return f"{float(value):.{digits}g}" + (f" {unit}" if unit else "")


def _margin_row(law: str, margin) -> tuple[str, str, str]:
    if law == "pd":
        return ("stability margin rho", _number(margin),
                "4 B^2 / (K^2 (a_f + a_b)^2), a the largest sample ages: stable for any such delay when > 1")
    if law == "passive_pd":
        return ("passivity margin", _number(margin), "K_dis / ((T_f + T_b)/2 K_P): passive when >= 1")
    return ("stability margin", "n/a", f"the {law} law reports none")


def metrics_rows(m: dict, scenario: Scenario) -> list[tuple[str, str, str]]:
    """(metric, value, definition) rows of the metrics table."""
    from telesurg.arms.binding import bind

    e, tissue, energy = m["sync_error"], m["tissue"], m["energy"]
    unilateral = scenario.tissue.contact == "unilateral"
    if scenario.task_space and isinstance(m.get("task"), dict):
        rows = task_rows(m["task"], e, scenario)
    else:
        radians = bind(scenario, "slave").file.unit_label("rad")
        settle = e.get("settling_time")
        rows = [
            ("RMS sync error", _number(e.get("rms"), radians), "per joint, over logged samples"),
            ("final sync error", _number(e.get("final"), radians), f"at t = {scenario.simulation.duration:g} s "
                                                                   "(or where the log ends)"),
            ("settling time", settling_text(e) if settle is None else _number(settle, "s"),
             f"max_j abs(e_j) stays within {SETTLING_FRACTION:.0%} of max_j abs(e_j(0))"),
        ]
    rows += [
        ("peak tissue force", _number(tissue["peak_force"], "N"), "max abs(F_e) over logged samples"),
        ("RMS tissue force", _number(tissue["rms_force"], "N"), "over logged samples"),
        ("time above the force limit", _number(tissue["time_above_limit"], "s"),
         f"abs(F_e) > metrics.force_limit = {tissue['force_limit']:g} N"),
        ("peak penetration", _number(None if tissue["peak_penetration"] is None
                                     else tissue["peak_penetration"] * 1e3, "mm"),
         "surface minus tip height, unilateral contact" if unilateral else "attached tissue: none"),
        ("contact losses", _number(tissue["contact_losses"]), "contact to no contact transitions"),
        ("tissue passive", _number(tissue["passive"]),
         "Kelvin-Boltzmann: alpha >= beta gamma" if scenario.tissue.model == "kelvin_boltzmann"
         else "defined for Kelvin-Boltzmann only"),
        ("operator energy in", _number(energy["operator_in"], "J"), "sum dt F_h . x_m'"),
        ("tissue energy out", _number(energy["tissue_out"], "J"), "sum dt F_e . x_s'"),
        ("lowest net input", _number(energy["lowest_net_input"], "J"),
         "min over time of (operator in - tissue out), <= 0"),
    ]
    for direction in ("forward", "backward"):
        n = m["network"][direction]
        age = (f"mean {_number(n['mean_age'] * 1e3 if n['mean_age'] is not None else None, 'ms')}, "
               f"max {_number(n['max_age'] * 1e3 if n['max_age'] is not None else None, 'ms')}")
        rows.append((f"{direction} packets", f"sent {_number(n['sent'])}, lost {_number(n['lost'])}, "
                     f"stale {_number(n['stale'])}; sample age {age}",
                     "master to slave" if direction == "forward" else "slave to master"))
    rows.append(_margin_row(m["controller"]["law"], m["controller"]["margin"]))
    rows += passivity_rows(m, scenario)
    theta = m.get("theta_hat")
    if theta and len(theta["master"]) <= 6:
        rows.append(("final theta_hat", f"master {_number(theta['master'])}, slave {_number(theta['slave'])}",
                     "kg m^2, the adaptive law's last estimates"))
    elif theta:  # an MJCF arm's 10 per link and one per joint: its link masses here, all in summary.json
        links = (len(theta["master"]) - len(scenario.master.q0)) // 10
        masses = {side: [theta[side][10 * b] for b in range(links)] for side in ("master", "slave")}
        rows.append(("final theta_hat, link masses", f"master {_number(masses['master'])}, "
                     f"slave {_number(masses['slave'])}",
                     f"kg, of the adaptive law's {len(theta['master'])} estimates per side (summary.json: all)"))
    return rows


def passivity_rows(m: dict, scenario: Scenario) -> list[tuple[str, str, str]]:
    """The passivity violation per side and the energy book (a law with one, MODELS.md 9.1), the transparency
    error (a joint-space run, 9.4) and mmt's final estimate (9.5): each only where the metrics have it."""
    rows = []
    passivity = m.get("passivity")
    if isinstance(passivity, dict):
        violation, energy = passivity.get("violation") or {}, passivity.get("energy") or {}
        tank = isinstance(passivity.get("tank_lowest"), dict)
        for side in ("master", "slave"):
            value = violation.get(side)
            rows.append((f"passivity violation, {side}", _number(value, "J"),
                         ("max over steps of H_min - H, the tank drawn below its floor (MODELS.md 9.3)" if tank else
                          "max over steps of E_out(k) - A(k), A the other side's E_in in the packet held "
                          "(MODELS.md 9.1)")
                         + ": <= 0 is passive, the port never put out more than it was given"
                         + ("" if value is not None else "; n/a: the allowance A is in summary.json, not the log")))
        for side in ("master", "slave"):
            if all(f"{side}_{name}" in energy for name in ("in", "out", "dissipated")):
                rows.append((f"energy book, {side}",
                             f"in {_number(energy[f'{side}_in'], 'J')}, out {_number(energy[f'{side}_out'], 'J')}, "
                             f"dissipated {_number(energy[f'{side}_dissipated'], 'J')}",
                             f"E_in, E_out and D at the {side}'s port at the end of the run (MODELS.md 9.1)"))
        if tank:
            lowest = passivity["tank_lowest"]
            floor = getattr(scenario.controller, scenario.controller.law).tank_min  # energy_tank or task_tank
            rows.append(("lowest tank", f"master {_number(lowest.get('master'), 'J')}, "
                         f"slave {_number(lowest.get('slave'), 'J')}",
                         f"min over steps of H_m, H_s; H_min = {floor:g} J"))
    transparency = m.get("transparency")
    if isinstance(transparency, dict):
        samples = transparency.get("samples")
        rows.append(("transparency, relative error", _number(transparency.get("relative_error")),
                     "RMS abs(tau_h - tau_e) / RMS abs(tau_e), tau_h = J_m^T F_h, tau_e = J_s^T F_e, over "
                     f"{_number(samples)} logged samples in contact; 0 is transparent (MODELS.md 9.4)"))
        rows.append(("transparency, RMS torque error", _number(transparency.get("torque_error_rms"), "N m"),
                     "RMS abs(tau_h - tau_e) over the same samples"))
    mmt = m.get("mmt")
    if isinstance(mmt, dict):
        rows.append(("MMT final estimate", f"k = {_number(mmt.get('stiffness'), 'N/m')}, "
                     f"b = {_number(mmt.get('damping'), 'N s/m')}, z_0 = {_number(mmt.get('rest'), 'm')}",
                     f"the slave's Kelvin-Voigt estimate along the contact normal, from {_number(mmt.get('samples'))} "
                     "physics steps in contact (MODELS.md 9.5)"))
        errors = []
        for symbol, name, unit in (("k", "stiffness", "N/m"), ("b", "damping", "N s/m")):
            error, true = mmt.get(f"{name}_error"), mmt.get(f"true_{name}")
            errors.append(f"{symbol} n/a" if error is None or true is None else
                          f"{symbol} {_number(error)} = {float(error):+.2%} (true {_number(true, unit)})")
        rows.append(("MMT estimate, relative error", ", ".join(errors),
                     f"(estimate - true) / true, the {scenario.tissue.model} tissue's own values "
                     "(elastic: k; kelvin_voigt: k and b; n/a where it has none)"))
    return rows


def task_rows(k: dict, e: dict, scenario: Scenario) -> list[tuple[str, str, str]]:
    """A task-space run's rows (MODELS.md 8) in place of the joint sync error's."""
    final = e.get("final")
    wave = scenario.controller.law == "task_wave"
    k_f = "k_f,eff = s (task_wave)" if wave else "k_f"
    clutched = (f"presses of the pedal, teleop.clutch = {[list(c) for c in scenario.teleop.clutch]} s"
                if scenario.teleop.clutch else "presses of the pedal (teleop.clutch: none)")

    def mm(value):
        return None if value is None else [1e3 * float(v) for v in value]

    return [
        ("tip tracking error, RMS", _number(k.get("tracking_rms_mm"), "mm"),
         "abs(e_p), e_p = p* - p_s, the slave tip against its target, over logged samples"),
        ("tip tracking error, peak", _number(k.get("tracking_peak_mm"), "mm"), "max abs(e_p) over logged samples"),
        ("final tip error", _number(mm(final), "mm"),
         f"e_p per world axis at t = {scenario.simulation.duration:g} s (or where the log ends)"),
        ("orientation error, RMS", _number(k.get("orientation_rms_deg"), "deg"),
         "the angle of R_s^T R*, over logged samples"),
        ("orientation error, peak", _number(k.get("orientation_peak_deg"), "deg"), "its max over logged samples"),
        ("force-feedback error, RMS", _number(k.get("feedback_rms"), "N"),
         f"abs(F_m + {k_f} R^T F_e,h), {k_f} = {_number(k.get('force_scale'))}"
         + ("" if scenario.teleop.force_feedback else "; force feedback off, F_m = 0")),
        ("force-feedback error, peak", _number(k.get("feedback_peak"), "N"), "its max over logged samples"),
        ("clutch presses", _number(k.get("clutch_count")), clutched),
        ("RCM drift, peak", _number(k.get("rcm_drift_peak_mm"), "mm"),
         "max abs(x_rcm(t) - x_rcm(0)), the slave's remote centre (0 without an rcm site)"),
        ("motion scale", _number(k.get("scale")), "s in p* = a_s + s R (p_m - a_m)"),
    ]


def metrics_markdown(m: dict, source: str, scenario: Scenario) -> str:
    """report.md's metrics table (MODELS.md section 6), from ``source`` (summary.json, or the log)."""
    lines = ["## Metrics", "", f"From {source}.", "", "| metric | value | definition |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in metrics_rows(m, scenario)]
    return "\n".join(lines) + "\n"


def description_markdown(scenario: Scenario) -> str:
    """report.md's table of what the run was (:func:`telesurg.describe.describe`)."""
    lines = ["## The run", "", "| | |", "|---|---|"]
    rows = describe.describe(scenario)
    if scenario.task_space:  # two different arms, each with its own joints, coupled at their tips
        rows = [(what, task_arms(scenario) if what == "arms" else text) for what, text in rows]
    lines += [f"| {what} | {text} |" for what, text in rows]
    return "\n".join(lines) + "\n"


def task_arms(scenario: Scenario) -> str:
    """A task-space run's arms: each side's own joint count, and the mapping between their tips."""
    from telesurg.arms.binding import bind

    t = scenario.teleop
    sides = ", ".join(f"{side} {describe.arm_name(getattr(scenario, side).arm)} ({bind(scenario, side).n} joints)"
                      for side in ("master", "slave"))
    return f"{sides}, coupled at their tips: motion scale {t.scale:g}, {t.orientation} orientation (MODELS.md 8)"


def not_judged_note(scenario: Scenario) -> str:
    """Why report.md judges no Section 6 claim: another law than the paper's, or its law on other arms."""
    law = describe.law(scenario)
    used = law if law.startswith("custom law") else f"the {law} law"
    if scenario.controller.law == "adaptive":
        return (f"This run used the paper's adaptive law on other arms ({describe.arms(scenario)}), not "
                "its planar2 arms: the paper's Section 6 claims are about its system, so none is judged "
                "here; the metrics above describe the run.")
    return (f"This run used {used}, not the paper's adaptive law: the "
            "paper's Section 6 claims are about its law, so none is judged here; the metrics above "
            "describe the run.")


@dataclass
class Report:
    """What :func:`report_run` and the reproduction wrote: the claims, the figures and report.md.

    With a run's status, its metrics (MODELS.md section 6) and their source, its law, and whether it
    is the paper's system (its claims judged).
    """

    claims: list[Claim]
    figures: list[Path]
    markdown_path: Path
    extra: dict = field(default_factory=dict)
    status: RunStatus | None = None  # report_run: how the run ended
    metrics: dict | None = None  # report_run: MODELS.md 6's metrics (run_metrics)
    metrics_source: str = ""
    law: str = ""  # report_run: controller.law of the run
    paper: bool = False  # report_run: the paper's system (its law on its arms): its claims were judged


def report_files() -> list[str]:
    """Every file report and reproduce write into their directory, in every format: what a new report
    removes first, as stale, and what an interrupted one removes again."""
    stems = [*FIGURES, *TASK_FIGURES, *PASSIVITY_FIGURES, "theorem1_delay_sweep"]
    return ["report.md"] + [f"{stem}.{fmt}" for stem in stems for fmt in ("png", "svg", "pdf")]


@contextlib.contextmanager
def _all_or_nothing(out: Path):
    """Clear the report files an earlier report left in out; if the block raises (an error, Ctrl-C,
    SIGTERM), remove the ones it wrote, so out holds a whole report or none."""
    out.mkdir(parents=True, exist_ok=True)
    remove_stale(out, report_files())
    try:
        yield
    except BaseException:
        remove_stale(out, report_files())
        raise


def report_run(run: str | Path, out_dir: str | Path, fmt: Format = "png") -> Report:
    """Figures and report.md for one run's log (RUN: directory or .mcap).

    A run that did not finish, or is shorter than MIN_CLAIM_DURATION, gets
    "n/a" verdicts and report.md says why at the top.
    """
    path = resolve_log_path(run)
    log = read_state_log(path)
    s = scenario_of(log, path)
    status = run_status(log, path)
    out = Path(out_dir)
    with _all_or_nothing(out), np.errstate(all="ignore"):
        figures = draw_figures(log, out, fmt)
        metrics, source = run_metrics(log, path)
        if s.task_space:  # two arms of different joints: the joint state norm means nothing
            norm = None
            extra = task_extra(log)
        else:
            norm = state_norm_of(log)
            extra = (f"State norm: peak {norm.max():.3g} at t = {log.t[int(norm.argmax())]:.3g} s, "
                     f"ultimate sup (final {ULTIMATE_WINDOW:g} s) {norm[final_window(log.t)].max():.3g}.")
        reason = status.claims_note()
        if not status.finished:
            headline = f"{reason[0].upper()}{reason[1:]}" + (": every verdict is n/a." if s.paper_law else ".")
        else:
            headline = f"{reason[0].upper()}{reason[1:]}: every verdict is n/a." if reason and s.paper_law else ""
        head = [f"# Report on {Path(run)}", ""] + ([f"**{headline}**", ""] if headline else [])
        head += [description_markdown(s), metrics_markdown(metrics, source, s)]
        figure_list = "## Figures\n\n" + "\n".join(
            f"- [{figure_title(log, p.stem)}]({p.name})" for p in figures) + "\n"
        if s.paper_law:
            claims = run_claims(log, status)
            if s.channel.forward_delay == 0.0 and s.channel.backward_delay == 0.0:
                bound = theorem2_bound(s)
                claims.append(theorem2_claim(bound, float(norm[final_window(log.t)].max()), float(norm.max())))
                if status.claims_note():
                    claims = claims[:-1] + _not_applicable(claims[-1:], status.claims_note())
            body = markdown(claims, "The paper's claims", extra, heading="##")
        else:
            claims = []
            body = f"## The paper's claims\n\n{not_judged_note(s)}\n\n{extra}\n"
        text = "\n".join(head) + "\n" + body + "\n" + figure_list
        path_md = write_text_atomic(out / "report.md", text)
    return Report(claims, figures, path_md, status=status, metrics=metrics, metrics_source=source,
                  law=s.controller.law, paper=s.paper_law)


def task_extra(log: StateLog) -> str:
    """A task-space run's tracking in words, in place of the joint state norm."""
    error = np.linalg.norm(log["sync_error"], axis=1) * 1e3
    final = error[final_window(log.t)]
    return (f"Tip tracking: peak abs(e_p) {error.max():.3g} mm at t = {log.t[int(error.argmax())]:.3g} s, "
            f"max over the final {ULTIMATE_WINDOW:g} s {final.max():.3g} mm (e_p = p* - p_s, MODELS.md 8).")


def _finished_logs_only(out: Path) -> None:
    """Remove every run.mcap under out that lacks its summary and index (and its summary.json):
    what a signal left if it landed before a run's log could be finished."""
    from telesurg.mcapcheck import inspect_log

    for log in sorted(out.glob("**/run.mcap")):
        try:
            complete = inspect_log(log).complete
        except (LogError, OSError):
            complete = False
        if not complete:
            log.unlink(missing_ok=True)
            (log.parent / "summary.json").unlink(missing_ok=True)


def delay_sweep():
    """Theorem 1's sweep: the paper scenario with the same constant delay both ways, logs kept."""
    from telesurg.sweep import load_sweep

    return load_sweep(data={"logs": "all", "grid": {"delay": {
        "keys": ["channel.forward_delay", "channel.backward_delay"], "values": list(SWEEP_DELAYS)}}})


def reproduce(out_dir: str | Path, fmt: Format = "png", progress: bool | None = None,
              phase: Callable[[str], None] | None = None) -> Report:
    """Run the paper scenario and the delay sweep; write figures, the sweep figure and report.md.

    ``phase`` is told what is being done ("running paper", "drawing figures", ...), for a message if
    it is interrupted. If anything raises (Ctrl-C, SIGTERM included), the report files written so far
    are removed, and so is any run.mcap left unfinished; finished run logs stay.
    """
    from telesurg.runner import simulate
    from telesurg.scenario import load_scenario
    from telesurg.sweep.run import log_dir, run_sweep
    from telesurg.sweep.table import read_table

    tell = phase or (lambda what: None)
    out = Path(out_dir)
    paper_dir = out / "paper"

    def run(scenario: Scenario, run_dir: Path):
        tell(f"running {run_dir.relative_to(out)}")
        remove_stale(run_dir, RUN_DERIVED, report_files())
        return simulate(scenario, run_dir, progress=progress)

    try:
        with _all_or_nothing(out):
            result = run(Scenario(), paper_dir)
            if result.status != "ok":
                raise RuntimeError(f"the paper scenario did not finish: {result.message}")
            log = read_state_log(paper_dir)
            tell("drawing the paper run's figures")
            figures = draw_figures(log, out, fmt)
            claims = run_claims(log)

            points, curves = [], {}
            tell("running the delay sweep")
            sweep_dir, sweep = out / "sweep", delay_sweep()
            if (sweep_dir / "sweep.json").is_file():  # an earlier reproduce's: this one makes its own
                shutil.rmtree(sweep_dir)
            run_sweep(sweep, sweep_dir, progress=progress)
            table = read_table(sweep_dir)
            statuses = dict(zip(table.column("run").to_pylist(), table.column("status").to_pylist()))
            for r in sweep.runs:
                swept = read_state_log(log_dir(sweep_dir, r.key))
                norm = state_norm_of(swept)
                ultimate = float(norm[final_window(swept.t)].max())
                delay = r.values["delay"]
                points.append(SweepPoint(delay, statuses[r.key], float(norm.max()), ultimate))
                curves[delay] = (swept.t, norm)
            claims.append(theorem1_claim(points))
            tell("drawing the delay sweep figure")
            figures.append(draw_delay_sweep(curves, {p.delay: p.ultimate for p in points},
                                            out / f"theorem1_delay_sweep.{fmt}"))

            no_delay = next(p for p in points if p.delay == 0.0)
            bound = theorem2_bound(load_scenario(None, ["channel.forward_delay=0",
                                                        "channel.backward_delay=0"]))
            claims.append(theorem2_claim(bound, no_delay.ultimate, no_delay.peak))

            sweep_table = ["## Theorem 1: measured ultimate bound over the delay sweep", "",
                           "| delay (s, both ways) | status | peak state norm | ultimate sup (final 5 s) |",
                           "|---|---|---|---|"]
            sweep_table += [f"| {p.delay:g} | {p.status} | {p.peak:.4g} | {p.ultimate:.4g} |" for p in points]
            sweep_table += ["", f"![Theorem 1 delay sweep](theorem1_delay_sweep.{fmt})", "",
                            "## Figures", ""]
            sweep_table += [f"- [{title}]({name}.{fmt})" for name, title in FIGURES.items()]
            sweep_table += ["", "## Theorem 2: the numbers behind the bound", "", "```",
                            json.dumps(bound.__dict__, indent=2), "```"]
            tell("writing report.md")
            path = write_text_atomic(out / "report.md", markdown(
                claims, "Reproduction of the seed paper's Section 6", "\n".join(sweep_table)))
    except BaseException:
        _finished_logs_only(out)
        raise
    return Report(claims, figures, path, {"sweep": points, "bound": bound})
