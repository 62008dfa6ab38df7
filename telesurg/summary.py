"""summary.json: what a run reports (docs/guide/outputs.md; MODELS.md section 6), from its accumulators.

A pure function of the scenario and the numbers the engine accumulated as it
ran (telesurg.metrics accumulators and the channels' counters), so memory
stays flat whatever the duration, and both engines report the same bits.
"""

from __future__ import annotations

import math

from telesurg import layout as L
from telesurg import metrics as M
from telesurg.control import LAWS
from telesurg.network.plan import network_summary
from telesurg.tissue import kelvin_boltzmann

SYNC_DEFINITION = ("q_master(s) - q_slave(t), rad, per joint; s the send step of the master sample the slave "
                   "holds (q_master(t - forward_delay) for a constant delay)")
SETTLING_DEFINITION = ("earliest logged t after which max_j |e_j(t)| <= settling_fraction * max_j |e_j(0)| "
                       "at every logged sample")


def settling_text(e: dict) -> str:
    """The settling time as a person reads it: "1.2 s", "never", or n/a when there was no error to settle."""
    settle, initial = e.get("settling_time"), e.get("initial")
    if settle is not None:
        return f"{settle:g} s"
    if initial is not None and max((abs(v) for v in initial), default=0.0) == 0.0:
        return "n/a (no error at t = 0 to settle from)"
    return "never"


def _or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _theta(a: list[float], joints: int) -> dict[str, list[float]]:
    count_m, count_s = int(a[M.THETA_COUNT_M]), int(a[M.THETA_COUNT_S])
    m, s = M.theta_m(joints), M.theta_s(joints, count_m)
    return {"master": a[m:m + count_m], "slave": a[s:s + count_s]}


def run_summary(scenario, *, status: str, message: str, steps: int, wall_seconds: float, engine: str,
                accumulators, channel_states, files: dict, diverged_at: float | None = None) -> dict:
    """summary.json for a run, from its scenario and what its engine accumulated (MODELS.md section 6).

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The scenario that ran.
    status : str
        "ok", "diverged", "failed" or "interrupted".
    message : str
        The one-line reason for a status other than "ok".
    steps : int
        Physics steps done.
    wall_seconds : float
        Wall-clock time of the loop, s.
    engine : str
        "native" or "python".
    accumulators : sequence of float
        The run's accumulators (telesurg.engine.run.BufferRun.accumulators).
    channel_states : sequence or None
        Each direction's final channel state, or None for a channel of the user's own.
    files : dict
        The files the run wrote, reported as they are.
    diverged_at : float, optional
        The sim time of the divergence, s.

    Returns
    -------
    dict
        The summary: status and times, ``sync_error``, ``theta_hat``, ``tissue``, ``energy``,
        ``network``, ``controller``, and for the laws that have them ``task``, ``passivity``,
        ``transparency`` and ``mmt``.
    """
    a = [float(v) for v in accumulators]
    dt = scenario.simulation.timestep
    sim_time = steps * dt
    n = a[M.N_LOGGED]
    has = n > 0
    joints = int(a[M.JOINTS])
    sumsq, first, last = M.sumsq_e(joints), M.e0(joints), M.e_last(joints)
    e = {
        "definition": SYNC_DEFINITION,
        "rms": [math.sqrt(a[sumsq + j] / n) for j in range(joints)] if has else None,
        "final": a[last:last + joints] if has else None,
        "initial": a[first:first + joints] if has else None,
        "settling_fraction": M.SETTLING_FRACTION,
        "settling_time": (None if a[M.UNSETTLED] else a[M.SETTLED_AT]) if has else None,
        "settling_definition": SETTLING_DEFINITION,
    }
    law = scenario.controller.law
    adaptive = law == "adaptive"
    t = scenario.tissue
    unilateral = t.contact == "unilateral"
    tissue = {
        "peak_force": a[M.PEAK_FORCE] if has else None,
        "rms_force": math.sqrt(a[M.SUMSQ_FORCE] / n) if has else None,
        "force_limit": scenario.metrics.force_limit,
        "time_above_limit": a[M.STEPS_ABOVE] * dt,
        "peak_penetration": a[M.PEAK_PENETRATION] if unilateral and has else None,
        "contact_losses": int(a[M.CONTACT_LOSSES]) if unilateral else 0,
        "passive": kelvin_boltzmann.passive(t) if t.model == "kelvin_boltzmann" else None,
    }
    energy = {"operator_in": a[M.OPERATOR_IN], "tissue_out": a[M.TISSUE_OUT],
              "lowest_net_input": a[M.LOWEST_NET]}
    samples = int(a[M.AGE_SAMPLES])
    network = {}
    for i, direction in enumerate(("forward", "backward")):
        age_sum, age_max = (a[M.AGE_SUM_F], a[M.AGE_MAX_F]) if i == 0 else (a[M.AGE_SUM_B], a[M.AGE_MAX_B])
        if channel_states is not None:
            counters = network_summary(channel_states[i], dt, samples)
        else:
            counters = {"sent": None, "lost": None, "stale": None}
        counters["mean_age"] = age_sum * dt / samples if samples else None
        counters["max_age"] = age_max * dt
        network[direction] = counters
    task = _task(scenario, a, joints) if scenario.task_space else None
    if task is not None:
        e["definition"] = TRACKING_DEFINITION
    margin = None
    if law in LAWS:
        module = LAWS[law]
        config = getattr(scenario.controller, law) if module.Config is not None else scenario.controller
        margin = module.margin(config, network, scenario)
        margin = None if margin is None else _or_none(margin)
    passivity, transparency = _passivity(scenario, a)
    return {
        "status": status,
        "message": message,
        "diverged_time": diverged_at,
        "engine": engine,
        "steps": steps,
        "sim_time": sim_time,
        "wall_seconds": wall_seconds,
        "real_time_factor": sim_time / wall_seconds if wall_seconds > 0 else None,
        "sync_error": e,
        "theta_hat": _theta(a, joints) if adaptive and has else None,
        "tissue": tissue,
        "energy": energy,
        "network": network,
        "controller": {"law": law, "margin": margin},
        **({"task": task} if task is not None else {}),
        **({"passivity": passivity} if passivity is not None else {}),
        **({"transparency": transparency} if transparency is not None else {}),
        **({"mmt": _mmt(scenario, a)} if law in ("mmt", "task_mmt") else {}),
        "files": files,
    }


PASSIVITY_DEFINITION = ("max over steps of E_out(k) - A(k) per side (J): the energy a port put out beyond its "
                        "allowance, the other side's E_in in the held packet (energy_tank: its tank above H_min); "
                        "<= 0 is passive (MODELS.md 9.1)")
TRANSPARENCY_DEFINITION = ("RMS |tau_h - tau_e| / RMS |tau_e| over logged samples in contact, tau_h = J_m^T F_h and "
                           "tau_e = J_s^T F_e (N m; Lawrence's ideal F_h = F_e, in the joints the laws couple; "
                           "MODELS.md 9.4)")


def _tail(scenario, a: list[float]) -> list[float] | None:
    """The accumulators' last entries (telesurg.engine.run): the passivity block, both books, then the
    slave state entries the law reports (its SUMMARY_STATE)."""
    law = LAWS.get(scenario.controller.law)
    extra = len(getattr(law, "SUMMARY_STATE", ()))
    size = L.PASSIVITY_ACCUMULATORS + 2 * L.BOOK + extra
    return a[-size:] if len(a) >= size else None


def _passivity(scenario, a: list[float]) -> tuple[dict | None, dict | None]:
    """summary.json "passivity" (laws with an energy book) and "transparency" (joint-space runs)."""
    tail = _tail(scenario, a)
    if tail is None:
        return None, None
    book = LAWS.get(scenario.controller.law)
    transparency = None
    if not scenario.task_space:
        count, force_sq = tail[L.P_TRANSPARENCY_N], tail[L.P_FORCE_SQ]
        transparency = {
            "definition": TRANSPARENCY_DEFINITION,
            "samples": int(count),
            "torque_error_rms": math.sqrt(tail[L.P_TRANSPARENCY_SQ] / count) if count else None,
            "relative_error": math.sqrt(tail[L.P_TRANSPARENCY_SQ] / force_sq) if force_sq > 0.0 else None,
        }
    if book is None or not getattr(book, "ENERGY_BOOK", False):
        return None, transparency
    at = L.PASSIVITY_ACCUMULATORS
    books = {side: tail[at + i * L.BOOK:at + (i + 1) * L.BOOK] for i, side in enumerate(("master", "slave"))}
    violation = {side: (None if math.isinf(tail[L.P_VIOLATION_M + i]) else tail[L.P_VIOLATION_M + i])
                 for i, side in enumerate(("master", "slave"))}
    out = {
        "definition": PASSIVITY_DEFINITION,
        "violation": violation,
        "allowance": {side: b[L.B_ALLOWANCE] for side, b in books.items()},
        "energy": {f"{side}_{name}": b[entry] for side, b in books.items()
                   for name, entry in (("in", L.B_IN), ("out", L.B_OUT), ("dissipated", L.B_DISSIPATED))},
    }
    if getattr(book, "TANK", False):
        out["tank"] = {side: b[L.B_TANK] for side, b in books.items()}
        tank_min = getattr(scenario.controller, scenario.controller.law).tank_min
        out["tank_lowest"] = {side: (None if v is None else tank_min - v) for side, v in violation.items()}
    return out, transparency


def _mmt(scenario, a: list[float]) -> dict:
    """summary.json "mmt" (MODELS.md 9.5): the slave's final estimate, and the tissue's true values where
    its model has them (elastic: k; kelvin_voigt: k and b)."""
    tail = _tail(scenario, a)
    k, b, rest, samples = tail[-4:]
    out = {"stiffness": k, "damping": b, "rest": rest, "samples": int(samples),
           "true_stiffness": None, "true_damping": None, "stiffness_error": None, "damping_error": None}
    t = scenario.tissue
    config = t.model_config()
    if t.model in ("elastic", "kelvin_voigt"):
        out["true_stiffness"] = config.stiffness
        out["stiffness_error"] = (k - config.stiffness) / config.stiffness
    if t.model == "kelvin_voigt":
        out["true_damping"] = config.damping
        out["damping_error"] = (b - config.damping) / config.damping
    return out


TRACKING_DEFINITION = ("p* - p_s, m, per world axis: the slave tip's error against its target from the dVRK "
                       "mapping of the master sample it holds (MODELS.md 8)")


def _task(scenario, a: list[float], joints: int) -> dict | None:
    """summary.json "task" (MODELS.md 8) from the task accumulators after the metrics'."""
    from telesurg.control import task as T

    at = M.ARRAYS + 3 * joints + int(a[M.THETA_COUNT_M]) + int(a[M.THETA_COUNT_S])
    t = a[at:at + T.ACCUMULATORS]
    if len(t) < T.ACCUMULATORS:
        return None
    n = t[T.A_N]
    has = n > 0
    rms = (lambda v: math.sqrt(v / n)) if has else (lambda v: None)
    law = scenario.controller.law
    k_f = scenario.teleop.scale if law == "task_wave" else scenario.teleop.resolved_force_scale
    return {
        "tracking_rms_mm": _mm(rms(t[T.A_TRACK_SQ])),
        "tracking_peak_mm": 1e3 * t[T.A_TRACK_PEAK] if has else None,
        "orientation_rms_deg": _deg(rms(t[T.A_ORI_SQ])),
        "orientation_peak_deg": math.degrees(t[T.A_ORI_PEAK]) if has else None,
        "feedback_rms": rms(t[T.A_FB_SQ]),
        "feedback_peak": t[T.A_FB_PEAK] if has else None,
        "force_scale": k_f,
        "clutch_count": int(a[at + T.ACCUMULATORS]) if len(a) > at + T.ACCUMULATORS else 0,
        "rcm_drift_peak_mm": 1e3 * t[T.A_RCM_PEAK] if has else None,
        "scale": scenario.teleop.scale,
    }


def _mm(value: float | None) -> float | None:
    return None if value is None else 1e3 * value


def _deg(value: float | None) -> float | None:
    return None if value is None else math.degrees(value)
