"""What a run was, in words: the law, network, tissue, motion and operator a scenario chose.

`telesurg report` and `telesurg render` both describe a logged run from its
scenario alone with these lines, so a custom law, a unilateral contact or a
cardiac motion is named as it ran, never as the paper's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from telesurg.scenario import Scenario, is_import_path, toml_value

PAPER_LAW = "adaptive"


def user_component(kind: str, path: str, params: Mapping[str, Any]) -> str:
    """A user's component in words, from its recorded import path and ``custom`` table alone: a reader of a
    log never imports the module a log names (docs/guide/running.md, "Logs are data")."""
    given = ", ".join(f"{key} = {toml_value(value)}" for key, value in params.items())
    return f"custom {kind} {path} (a user's component, not imported)" + (f" with {{{given}}}" if given else "")


def law(s: Scenario) -> str:
    """The control law in words: its name (the paper's with its leakage, a base coupling, a custom class)."""
    name = s.controller.law
    if is_import_path(name):
        return user_component("law", name, s.controller.custom)
    if name == PAPER_LAW:
        leak = f", leakage {s.controller.leakage:g} 1/s" if s.controller.leakage else ""
        return f"adaptive (the paper's){leak}"
    if name in ("tdpa", "energy_tank"):
        return f"{name} on a {getattr(s.controller, name).base} base coupling"
    if name == "four_channel":
        c = s.controller.four_channel
        how = f"transparent, {c.nominal.replace('_', '-')} nominal" if c.transparent else "given channels"
        return f"four_channel ({how})"
    return name


def network(s: Scenario) -> str:
    """The channel in words: its base delays (ms), profile, jitter, loss, playout and preset, or a custom model."""
    c = s.channel
    if is_import_path(c.model):
        return user_component("channel", c.model, c.custom)
    parts = []
    if c.forward_trace_ms or c.backward_trace_ms:
        parts.append("traced delays" + ("" if c.forward_trace_ms and c.backward_trace_ms else " (one way)"))
    ms = f"{c.forward_delay * 1e3:g} / {c.backward_delay * 1e3:g} ms"
    parts.append(f"base {ms}" if c.random or c.delay_amplitude else f"constant {ms}")
    if c.delay_amplitude:
        parts.append(f"+ {c.delay_amplitude * 1e3:g} ms sin(2 pi {c.delay_frequency:g} t)")
    if c.jitter != "none":
        parts.append(f"{c.jitter} jitter {c.jitter_scale * 1e3:g} ms")
    if c.loss == "bernoulli":
        parts.append(f"bernoulli loss {c.loss_rate:.3g}")
    elif c.loss == "gilbert_elliott":
        parts.append(f"Gilbert-Elliott loss (p {c.ge_good_to_bad:g}, r {c.ge_bad_to_good:g})")
    if c.playout_delay:
        parts.append(f"playout {c.playout_delay * 1e3:g} ms")
    text = ", ".join(parts)
    return f"{c.preset} preset: {text}" if c.preset != "none" else text


def tissue(s: Scenario) -> str:
    """The tissue in words: its model and contact (attached, or unilateral with its surface and friction)."""
    t = s.tissue
    model = (user_component("tissue", t.model, t.custom) if is_import_path(t.model)
             else t.model.replace("_", "-"))
    if t.contact == "attached":
        return f"{model}, attached to the tip (the paper's contact)"
    if s.slave.arm != "planar2":
        shape = f"a dome of radius {t.dome_radius * 1e3:g} mm" if t.surface == "dome" else "a plane"
        normal = ", ".join(f"{v:g}" for v in t.normal)
        friction = (f", friction mu {t.friction:g}" if t.friction else "") + (
            f", viscous {t.viscous_friction:g} N s/m" if t.viscous_friction else "")
        where = ("at the tip's start" if t.surface_offset == 0 else
                 f"{t.surface_offset * 1e3:g} mm beyond the tip's start along the normal" if t.surface_offset > 0
                 else f"{-t.surface_offset * 1e3:g} mm short of the tip's start (a gap)")
        return f"{model}, unilateral contact on {shape}, normal ({normal}), rest surface {where}{friction}"
    where = ("at the tip's start" if t.surface_offset == 0 else
             f"{t.surface_offset * 1e3:g} mm above the tip's start (the tip starts inside)" if t.surface_offset > 0
             else f"{-t.surface_offset * 1e3:g} mm below the tip's start (a gap)")
    return f"{model}, unilateral contact, rest surface {where}"


def beats(s: Scenario) -> bool:
    """Whether a cardiac motion has a heartbeat (a respiration-only motion has all c_h zero)."""
    return any(c != 0.0 for c in s.tissue.cardiac_harmonics)


def motion(s: Scenario) -> str:
    """The heart motion in words: the sinusoids, or the cardiac rates (Hz, bpm) and amplitudes (N, mm)."""
    t = s.tissue
    if t.motion == "cardiac" and not beats(s):
        return (f"respiration only (cardiac motion, no heartbeat): {t.respiration_rate:g} Hz "
                f"({t.respiration_rate * 60:g} breaths/min); a(t) = {t.active_amplitude:g} N w(t), surface "
                f"{t.surface_amplitude * 1e3:g} mm w(t)")
    if t.motion == "cardiac":
        return (f"cardiac: heart {t.heart_rate:g} Hz ({t.heart_rate * 60:g} bpm), respiration "
                f"{t.respiration_rate:g} Hz; a(t) = {t.active_amplitude:g} N w(t), surface "
                f"{t.surface_amplitude * 1e3:g} mm w(t)")
    return (f"sinusoid: a(t) = {t.active_amplitude:g} N sin({t.active_omega:g} t), surface "
            f"{t.surface_amplitude * 1e3:g} mm sin({t.surface_omega:g} t)")


def operator(s: Scenario) -> str:
    """The operator's intent in words: the sinusoid F* (N, rad/s, direction), the waypoints, or a custom model."""
    o = s.operator
    if is_import_path(o.model):
        return user_component("operator", o.model, o.custom)
    if o.intent == "waypoints":
        w = o.waypoints
        deepest = min((p[2] for p in w), default=0.0)
        return (f"waypoints: {len(w)} tip targets over {w[-1][0]:g} s" if w else "waypoints: none") + (
            f", down to {-deepest * 1e3:g} mm below the start" if deepest < 0 else "")
    d = o.intent_direction
    return f"sinusoid: F* = {o.intent_amplitude:g} N sin({o.intent_omega:g} t) [{d[0]:g}, {d[1]:g}]"


def engine(s: Scenario) -> str:
    """The simulation in words: engine, integrator, timestep (ms) and duration (s)."""
    sim = s.simulation
    return f"{sim.engine} engine, {sim.integrator}, dt {sim.timestep * 1e3:g} ms, {sim.duration:g} s"


def arm_name(name: str) -> str:
    """A side's arm as a reader names it: a shipped arm by its name, a file of the user's by its file name."""
    from pathlib import Path

    return name if not name.lower().endswith(".xml") else f"{Path(name).name} (MJCF arm file)"


def arms(s: Scenario) -> str:
    """The arms in words: planar2 on both sides, or each side's arm (and, task-space, the mapping's scale)."""
    if s.master.arm == s.slave.arm == "planar2":
        return "planar2 on both sides: the paper's 2-link planar arm"
    if s.task_space:
        return (f"master {arm_name(s.master.arm)} ({len(s.master.q0)} joints), slave {arm_name(s.slave.arm)} "
                f"({len(s.slave.q0)} joints), coupled at their tips: motion scale {s.teleop.scale:g}, "
                f"{s.teleop.orientation} orientation")
    return f"master {arm_name(s.master.arm)}, slave {arm_name(s.slave.arm)} ({len(s.slave.q0)} joints each)"


def describe(s: Scenario) -> list[tuple[str, str]]:
    """(what, description) rows: arms, control law, network, tissue, motion, operator, simulation."""
    return [("arms", arms(s)), ("control law", law(s)), ("network", network(s)), ("tissue", tissue(s)),
            ("heart motion", motion(s)), ("operator", operator(s)), ("simulation", engine(s))]


def short_tissue(s: Scenario) -> str:
    """One short line for the video overlay: model, contact, motion."""
    t = s.tissue
    model = t.model.rpartition(":")[2] if is_import_path(t.model) else t.model.replace("_", "-")
    beat = ("sinusoid" if t.motion != "cardiac" else f"cardiac {t.heart_rate * 60:g} bpm" if beats(s)
            else f"breathing {t.respiration_rate * 60:g}/min")
    return f"{model}, {t.contact}, {beat}"


def short_law(s: Scenario) -> str:
    """The law's name for the video overlay: a custom law by its class name."""
    name = s.controller.law
    return name.rpartition(":")[2] + " (custom)" if is_import_path(name) else name
