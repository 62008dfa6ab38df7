"""Scenario: the TOML file a run is made from, parsed once into frozen configs.

Every key, its type, unit, default and bounds is listed in the scenario reference (docs/reference/scenario.md,
generated from these declarations; ``telesurg scenario --reference`` prints it); the defaults are the paper's Section 5
values, so an empty scenario is the paper's experiment. Parsing validates
everything at the edge and raises :class:`ScenarioError` with one line that
names the key and says what is allowed. Model families contribute their own
tables (``[controller.pd]``, ``[tissue.fractional]``, ...), declared next to
the model in its own file.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import json
import math
import os
import re
import tomllib
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from telesurg.config import ConfigError, Gain, KeyRow, build, name_shown, plain, shown, spec, to_dict
from telesurg.config import reference_rows as config_rows
from telesurg.control import LAWS, TASK_LAWS
from telesurg.network.config import ChannelConfig, apply_preset, embed_traces
from telesurg.tissue import TISSUES

#: A delay (or any duration that must be whole timesteps) may miss a whole number by this much (s).
DELAY_TOLERANCE = 1e-9

#: The derived 3D scene rate stays at or below 50 Hz: smooth, and cheap to log.
DEFAULT_SCENE_PERIOD = 1.0 / 50.0

Integrator = Literal["euler", "rk4", "implicitfast", "implicit"]
Engine = Literal["native", "python"]
Contact = Literal["attached", "unilateral"]
Motion = Literal["sinusoid", "cardiac"]
Intent = Literal["sinusoid", "waypoints"]
Surface = Literal["plane", "dome"]
Reference = Literal["zero", "home"]

ScenarioError = ConfigError

#: ``package.module:ClassName``: a user's own component, imported by the python engine.
IMPORT_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*:[A-Za-z_][A-Za-z0-9_]*$")


def is_import_path(name: str) -> bool:
    """Whether ``name`` names a user's component by import path, ``"package.module:Class"``."""
    return bool(IMPORT_PATH.match(name))


def _component_name(registry: Mapping[str, Any], builtin_word: str = "") -> Any:
    names = list(registry) + ([builtin_word] if builtin_word else [])

    def check(key: str, value: str) -> None:
        if value not in names and not is_import_path(value):
            raise ConfigError(f"{key} = {shown(value)}: allowed values are "
                              f"{', '.join(map(repr, names))}, or \"package.module:ClassName\"")
    return check


@dataclass(frozen=True)
class SimulationConfig:
    """``[simulation]``: duration, time step, integrator, engine and the log's rates (NOTES.md, Section 5)."""

    duration: float = spec(20.0, "s", gt=0.0, le=1e6, doc="simulated time")
    timestep: float = spec(0.001, "s", ge=1e-6, le=0.1, doc="physics step")
    integrator: Integrator = spec("euler", doc="MuJoCo integrator")
    engine: Engine = spec("native", doc="native: the compiled loop; python: any Python component (slower)")
    log_rate: float = spec(100.0, "Hz", gt=0.0, doc="rate of /telesurg/state")
    pose_rate: float = spec(0.0, "Hz", ge=0.0, doc="rate of /telesurg/pose (replay and video); 0: log_rate")
    scene_rate: float = spec(
        0.0, "Hz", ge=0.0, doc="rate of the Foxglove 3D scene; 0: the fastest <= 50 Hz that divides log_rate")
    gravity: float = spec(9.81, "m/s^2", ge=0.0, doc="gravity, pointing down")


@dataclass(frozen=True)
class _Controller:
    """The control law of both sides (MODELS.md sections 1, 8 and 9): which law, and the paper's adaptive law's
    own keys (NOTES.md eqs. 6 to 13)."""

    law: str = spec("adaptive", check=_component_name(LAWS), doc="control law (MODELS.md 1)")
    lambda_: Gain = spec(10.0, "1/s", gt=0.0, doc="adaptive: lambda in r = q' + lambda q")
    coupling_gain: Gain = spec(3.0, "N m s/rad", gt=0.0, doc="adaptive: K")
    adaptation_gain: float = spec(0.1, "", gt=0.0, doc="adaptive: Gamma = value * I")
    leakage: float = spec(0.0, "1/s", ge=0.0, le=1e6, doc="adaptive: sigma-modification (0: the paper)")
    theta_hat0: tuple[float, ...] = spec(
        (0.4, 0.8, 1.0), "kg m^2",
        doc="initial estimate of theta (also gravity = \"estimate\"): planar2's 3; an MJCF arm's 10 per moving "
            "body and 1 per joint, or [] (its default) for theta_hat0_scale x the arm's theta")
    theta_hat0_scale: float = spec(0.5, "", ge=0.0, le=100.0,
                                   doc="MJCF arms, theta_hat0 = []: theta_hat(0) = this x the arm file's theta")
    reference: Reference = spec("zero", doc="adaptive: q_ref in r = q' + lambda (q - q_ref): the joints' zero "
                                            "(planar2, the paper's), or the arm file's home (MJCF arms' default)")



def _arm_name(key: str, value: str) -> None:
    """A shipped arm's name, or a path that names an .xml file (checked with the rest of the scenario)."""
    from telesurg.arms import shipped

    if value in shipped():
        return
    if not value or not value.lower().endswith(".xml") or "\0" in value:
        raise ConfigError(f"{key} = {shown(value)}: allowed values are {', '.join(map(repr, shipped()))}, or "
                          "the path of an MJCF arm file (.xml)")


@dataclass(frozen=True)
class ArmConfig:
    """``[master]`` or ``[slave]``: the side's arm (planar2 or an MJCF file, MODELS.md section 7), its initial
    state and, for planar2, the paper's masses and lengths (NOTES.md, eq. 3)."""

    arm: str = spec("planar2", check=_arm_name,
                    doc='"planar2" (the paper\'s), "psm", "mtm", "panda", or the path of an MJCF arm file')
    q0: tuple[float, ...] = spec((0.0, 0.0), "rad", min_length=1,
                                 doc="initial joint positions (m for a slide); an MJCF arm: its file's home unless set")
    dq0: tuple[float, ...] = spec((0.0, 0.0), "rad/s", min_length=1,
                                  doc="initial joint speeds (m/s for a slide); an MJCF arm: zeros unless set")
    m1: float = spec(2.3, "kg", gt=0.0, le=1e4, doc="planar2: point mass at link 1's tip")
    m2: float = spec(4.6, "kg", gt=0.0, le=1e4, doc="planar2: point mass at link 2's tip")
    l1: float = spec(0.5, "m", gt=0.0, le=5.0, doc="planar2: link 1 length")
    l2: float = spec(0.5, "m", gt=0.0, le=5.0, doc="planar2: link 2 length")


@dataclass(frozen=True)
class OperatorConfig:
    """``[operator]``: the surgeon's hand at the master tip, an impedance around an intent (NOTES.md eq. 5;
    MODELS.md section 5), or a user's own operator."""

    model: str = spec("impedance", check=_component_name({"impedance": None}),
                      doc='"impedance" (eq. 5) or "package.module:Class" (python engine)')
    stiffness: float = spec(100.0, "N/m", ge=0.0, doc="K_h")
    damping: float = spec(2.0, "N s/m", ge=0.0, doc="B_h")
    mass: float = spec(0.01, "kg", ge=0.0, doc="M_h (0 removes the x'' term)")
    intent: Intent = spec("sinusoid", doc="the surgeon's intent F*")
    intent_amplitude: float = spec(5.0, "N", doc="sinusoid: A in F* = A sin(omega t) d")
    intent_omega: float = spec(0.1, "rad/s", ge=0.0, doc="sinusoid: omega of F*")
    intent_direction: tuple[float, ...] = spec(
        (1.0, 1.0), "", min_length=2,
        doc="sinusoid: d, multiplies each Cartesian component: [horizontal, vertical], or [x, y, z] (MJCF arms)")
    waypoints: tuple[tuple[float, ...], ...] = spec(
        (), "s, m, m", row_widths=(3, 4, 7),
        doc="waypoints: [[t, dx, dy], ...] tip targets relative to the start (horizontal, vertical), or "
            "[[t, dx, dy, dz], ...] in world axes (MJCF arms), or [[t, dx, dy, dz, rx, ry, rz], ...] with the "
            "handle's orientation as an axis-angle (rad) from its start (task-space laws); first t = 0")
    rotational_stiffness: float = spec(0.02, "N m/rad", ge=0.0, le=1e4,
                                       doc="K_r: task-space laws, the hand's hold on the handle's orientation")
    rotational_damping: float = spec(0.0005, "N m s/rad", ge=0.0, le=1e4, doc="B_r: task-space laws")
    custom: Mapping[str, Any] = spec({}, doc="[operator.custom]: parameters of an imported operator")


@dataclass(frozen=True)
class _Tissue:
    """The tissue under the slave tip: its model, its contact and its motion (MODELS.md sections 3 and 4), with
    Kelvin-Boltzmann's keys, the paper's (NOTES.md eq. 2)."""

    model: str = spec("kelvin_boltzmann", check=_component_name(TISSUES), doc="tissue model (MODELS.md 3)")
    contact: Contact = spec("attached", doc="contact model, attached is the paper's")
    stiffness: float = spec(100.76, "N/m", ge=0.0, doc="kelvin_boltzmann: beta")
    damping: float = spec(30.76, "N s/m", ge=0.0, doc="kelvin_boltzmann: alpha")
    relaxation_time: float = spec(0.06, "s", gt=0.0, doc="kelvin_boltzmann: gamma")
    motion: Motion = spec("sinusoid", doc="heart motion and active force (MODELS.md 4)")
    active_amplitude: float = spec(0.1, "N", doc="A_a: a(t) = A_a sin(omega_a t), or A_a w(t) (cardiac)")
    active_omega: float = spec(2.0, "rad/s", ge=0.0, doc="sinusoid: omega_a")
    surface_offset: float = spec(
        0.0, "m", ge=-1.0, le=1.0,
        doc="unilateral: rest surface height above the slave tip's start, along the normal (> 0: the tip starts "
            "that deep in the tissue; < 0: a gap)")
    surface: Surface = spec("plane", doc="MJCF arms, unilateral: the surface's shape (planar2: its plane's "
                                         "horizontal line)")
    normal: tuple[float, float, float] = spec(
        (0.0, 0.0, 1.0), "", length=3, doc="MJCF arms: the surface's outward normal in world axes (made unit); "
                                           "the heart motion moves the surface along it")
    dome_radius: float = spec(0.05, "m", gt=0.0, le=10.0, doc="dome: radius of the spherical cap")
    friction: float = spec(0.0, "", ge=0.0, le=10.0, doc="MJCF arms, unilateral: Coulomb coefficient mu")
    viscous_friction: float = spec(0.0, "N s/m", ge=0.0, doc="MJCF arms, unilateral: tangential damping b_t")
    friction_smoothing: float = spec(0.001, "m/s", gt=0.0, le=1.0,
                                     doc="eps in mu F_n v_t / sqrt(|v_t|^2 + eps^2), the Coulomb term's smoothing")
    surface_amplitude: float = spec(0.005, "m", ge=0.0, le=0.5,
                                    doc="surface motion amplitude (unilateral; attached: the drawn beat)")
    surface_omega: float = spec(2.0, "rad/s", ge=0.0,
                                doc="sinusoid: surface motion frequency (unilateral; attached: the drawn beat)")
    heart_rate: float = spec(1.2, "Hz", gt=0.0, le=20.0, doc="cardiac: f_c")
    respiration_rate: float = spec(0.25, "Hz", gt=0.0, le=5.0, doc="cardiac: f_r")
    cardiac_harmonics: tuple[float, ...] = spec((1.0, 0.5, 0.25, 0.12, 0.06), "", min_length=1,
                                                doc="cardiac: c_h, h = 1, 2, ...")
    respiration_harmonics: tuple[float, ...] = spec((1.2, 0.25), "", doc="cardiac: r_h")
    cardiac_phases: tuple[float, ...] = spec((), "rad", doc="cardiac: phi_h ([]: zeros)")
    respiration_phases: tuple[float, ...] = spec((), "rad", doc="cardiac: psi_h ([]: zeros)")

    def model_config(self) -> Any:
        """The chosen built-in model's own table (None for kelvin_boltzmann)."""
        return getattr(self, self.model, None) if self.model in TISSUES else None


def with_model_tables(base: type, registry: Mapping[str, Any], section: str, custom_doc: str) -> type:
    """``base`` with one table per registered model that has a Config (``[section.<name>]``), then the
    ``custom`` table of a user's own model: the family's registry owns its keys, so a new model's file
    brings its table with it."""
    fields = [(name, module.Config, spec(module.Config(), doc=f"[{section}.{name}]"))
              for name, module in registry.items() if getattr(module, "Config", None) is not None]
    fields.append(("custom", Mapping[str, Any], spec({}, doc=f"[{section}.custom]: {custom_doc}")))
    name = base.__name__.lstrip("_") + "Config"
    cls = dataclasses.make_dataclass(name, fields, bases=(base,), frozen=True)
    cls.__module__ = __name__  # so a scenario pickles (sweeps send them to processes and Ray) by name
    tables = ", ".join(f"``[{section}.{n}]``" for n, *_ in fields)
    cls.__doc__ = (f"``[{section}]``: {inspect.cleandoc(base.__doc__ or '')}\n\n"
                   f"One sub-table per registered model with keys ({tables}); only the chosen model's is read.")
    return cls


ControllerConfig = with_model_tables(_Controller, LAWS, "controller", "parameters of an imported law")
TissueConfig = with_model_tables(_Tissue, TISSUES, "tissue", "parameters of an imported tissue")


def _rotation(key: str, value: Any) -> None:
    matrix = np.asarray(value, dtype=float)
    if matrix.shape != (3, 3):
        raise ConfigError(f"{key} = {shown(value)}: expected a 3 x 3 rotation matrix, three rows of three")
    error = float(np.abs(matrix @ matrix.T - np.eye(3)).max())
    if not np.all(np.isfinite(matrix)) or error > 1e-6 or np.linalg.det(matrix) < 0.0:
        raise ConfigError(f"{key} = {shown(value)}: not a rotation (R R^T = I to 1e-6 and det R = +1 are "
                          f"needed; |R R^T - I| = {error:.3g}" + (", det R = -1" if np.linalg.det(matrix) < 0 else "")
                          + ")")


def _intervals(key: str, value: Any) -> None:
    previous = -math.inf
    for i, (t0, t1) in enumerate(value):
        if not (math.isfinite(t0) and math.isfinite(t1)) or t0 < 0.0 or not t1 > t0:
            raise ConfigError(f"{key}[{i}] = {shown([t0, t1])}: an interval [t0, t1] needs 0 <= t0 < t1, finite (s)")
        if t0 < previous:
            raise ConfigError(f"{key}[{i}] = {shown([t0, t1])}: intervals must be sorted and must not overlap "
                              f"(the one before ends at {previous!r} s)")
        previous = t1


def _rows_in_time(key: str, value: Any) -> None:
    for i in range(1, len(value)):
        if not value[i][0] > value[i - 1][0]:
            raise ConfigError(f"{key}[{i}] = {shown(list(value[i]))}: times must increase (after "
                              f"{value[i - 1][0]!r} s)")


Orientation = Literal["absolute", "relative"]


@dataclass(frozen=True)
class TeleopConfig:
    """The surgeon's console to the instrument: the dVRK mapping of the task-space laws (MODELS.md 8)."""

    registration: tuple[tuple[float, ...], ...] = spec(
        ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), "", row_widths=(3,), check=_rotation,
        doc="R: the master's frame into the slave's (rows); identity: both mounted upright, z up, the field seen "
            "with the console's axes")
    scale: float = spec(0.2, "", gt=0.0, le=100.0, doc="s: motion scaling, p_s* = a_s + s R (p_m - a_m)")
    orientation: Orientation = spec("absolute", doc="absolute: R_s* = R R_m R_align, R_align fixed at start; "
                                                    "relative: re-aligned at each clutch release")
    clutch: tuple[tuple[float, ...], ...] = spec((), "s", row_widths=(2,), check=_intervals,
                                                  doc="[[t0, t1], ...]: the pedal pressed for t0 <= t < t1")
    force_feedback: bool = spec(True, doc="the master renders F_m (false: none, as on the clinical da Vinci)")
    force_scale: float | None = spec(None, "", ge=0.0, le=1e4, doc="k_f in F_m = -k_f R^T F_e; default 1/scale")
    gripper_scale: float = spec(1.0, "", ge=-100.0, le=100.0, doc="k_g: q_jaw* = k_g x the gripper angle")
    gripper_joint: str = spec("gripper", doc="the master joint whose angle is sent (none if absent)")
    jaw_joint: str = spec("jaw", doc="the slave joint it drives (none if absent)")
    grip: tuple[tuple[float, ...], ...] = spec((), "s, rad", row_widths=(2,), check=_rows_in_time,
                                                doc="[[t, angle], ...]: the hand's grip, minimum-jerk; []: home")

    @property
    def resolved_force_scale(self) -> float:
        """k_f, the hand's force per force fed back (MODELS.md section 8): ``force_scale``, or 1/``scale``."""
        return 1.0 / self.scale if self.force_scale is None else self.force_scale


@dataclass(frozen=True)
class MetricsConfig:
    """``[metrics]``: the thresholds summary.json measures against (MODELS.md section 6)."""

    force_limit: float = spec(1.0, "N", gt=0.0, doc="tissue force above which time is counted")


@dataclass(frozen=True)
class Scenario:
    """A whole scenario: one frozen, validated config per section (``[simulation]``, ``[channel]``,
    ``[controller]``, ``[master]``, ``[slave]``, ``[operator]``, ``[tissue]``, ``[teleop]``, ``[metrics]``).

    Build one with :func:`load_scenario` (a TOML file and ``--set`` overrides), :func:`scenario_from_dict`
    or :func:`telesurg.api.make_scenario`; every key is in the scenario reference. Equal scenarios give the
    same run bit for bit; :meth:`to_toml` and :meth:`to_json` give it back as data.
    """

    simulation: SimulationConfig = SimulationConfig()
    channel: ChannelConfig = ChannelConfig()
    controller: ControllerConfig = ControllerConfig()
    master: ArmConfig = ArmConfig(q0=(0.3, 0.2))
    slave: ArmConfig = ArmConfig(q0=(-0.2, 0.5))
    operator: OperatorConfig = OperatorConfig()
    tissue: TissueConfig = TissueConfig()
    teleop: TeleopConfig = TeleopConfig()
    metrics: MetricsConfig = MetricsConfig()

    @property
    def task_space(self) -> bool:
        """A task-space law: the arms are coupled at their tips (MODELS.md 8)."""
        return self.controller.law in TASK_LAWS

    @property
    def steps(self) -> int:
        """Number of physics steps in the run."""
        return round(self.simulation.duration / self.simulation.timestep)

    @property
    def log_every(self) -> int:
        """Physics steps between two /telesurg/state messages."""
        return round(1.0 / (self.simulation.log_rate * self.simulation.timestep))

    @property
    def pose_every(self) -> int:
        """Physics steps between two /telesurg/pose messages (pose_rate 0: as /telesurg/state)."""
        rate = self.simulation.pose_rate
        return round(1.0 / (rate * self.simulation.timestep)) if rate else self.log_every

    @property
    def scene_every(self) -> int:
        """Physics steps between two 3D scene updates (telesurg.foxglove_scene).

        scene_rate 0: every n-th log step, n the smallest with a period >= 1/50 s.
        """
        rate = self.simulation.scene_rate
        if rate:
            return round(1.0 / (rate * self.simulation.timestep))
        log_period = self.log_every * self.simulation.timestep
        return self.log_every * max(1, math.ceil(DEFAULT_SCENE_PERIOD / log_period - 1e-9))

    @property
    def sample_every(self) -> int:
        """Physics steps between two samples (the bounds checks run at every sample)."""
        return math.gcd(self.log_every, self.pose_every, self.scene_every)

    def delay_steps(self, which: Literal["forward", "backward"]) -> int:
        """A direction's base delay in whole physics steps, N = T / dt (MODELS.md section 2)."""
        return round(getattr(self.channel, f"{which}_delay") / self.simulation.timestep)

    def python_components(self) -> list[tuple[str, str]]:
        """(key, import path) of every component that only the python engine can run."""
        keys = [("controller.law", self.controller.law), ("channel.model", self.channel.model),
                ("tissue.model", self.tissue.model), ("operator.model", self.operator.model)]
        return [(k, v) for k, v in keys if is_import_path(v)]

    @property
    def paper_law(self) -> bool:
        """The paper's system: its adaptive law on its planar2 arms (what the Section 6 claims are about)."""
        return self.controller.law == "adaptive" and self.master.arm == self.slave.arm == "planar2"

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The resolved scenario as TOML-shaped data (keys as written in TOML)."""
        return {f.name: to_dict(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def to_json(self) -> str:
        """The scenario as compact JSON with sorted keys: the text its sha256 (the log's hash) is taken of."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    def to_toml(self) -> str:
        """The scenario as a TOML file that :func:`load_scenario` reads back to an equal scenario."""
        lines: list[str] = []
        for section, values in self.to_dict().items():
            _toml_table(lines, section, values)
        return "\n".join(lines)


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def _toml_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_value(value: Any) -> str:
    """One value in TOML (floats as repr, NaN as nan, tables inline)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value != value:
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_toml_key(str(k))} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"not a TOML value: {value!r}")


def _toml_table(lines: list[str], name: str, values: Mapping[str, Any]) -> None:
    lines.append(f"[{name}]")
    tables = {}
    for key, value in values.items():
        if isinstance(value, Mapping):
            tables[key] = value
        else:
            lines.append(f"{_toml_key(key)} = {toml_value(value)}")
    lines.append("")
    for key, value in tables.items():
        _toml_table(lines, f"{name}.{_toml_key(key)}", value)


def _check_whole_steps(key: str, seconds: float, timestep: float) -> None:
    steps = seconds / timestep
    n = round(steps) if math.isfinite(steps) else 0  # a subnormal rate's period overflows to inf
    if not math.isfinite(steps) or abs(n * timestep - seconds) > DELAY_TOLERANCE:
        raise ScenarioError(
            f"{key} = {seconds!r}: must be a whole number of timesteps "
            f"({timestep!r} s) to within {DELAY_TOLERANCE:g} s")


def _check_channel(s: Scenario) -> None:
    c, dt = s.channel, s.simulation.timestep
    for key in ("forward_delay", "backward_delay", "playout_delay"):
        _check_whole_steps(f"channel.{key}", getattr(c, key), dt)
    if c.send_period is not None:
        _check_whole_steps("channel.send_period", c.send_period, dt)
        if round(c.send_period / dt) < 1:
            raise ScenarioError(f"channel.send_period = {c.send_period!r}: must be at least one timestep")
    slope = 2.0 * math.pi * c.delay_amplitude * c.delay_frequency
    if slope >= 1.0:
        raise ScenarioError(
            f"channel.delay_amplitude = {c.delay_amplitude!r}, channel.delay_frequency = "
            f"{c.delay_frequency!r}: 2 pi A f = {slope:.3g} must be < 1 (else packets overtake each other)")
    if s.controller.law == "wave":
        for direction in ("forward", "backward"):
            if not c.trace_ms(direction) and s.delay_steps(direction) < 1:
                raise ScenarioError(
                    f"channel.{direction}_delay = {getattr(c, f'{direction}_delay')!r}: controller.law = "
                    "\"wave\" needs at least one timestep each way (a zero delay is an algebraic loop)")


#: The most Grunwald-Letnikov taps a fractional tissue may use: 24 MB of history, 2e6 products a step.
MAX_FRACTIONAL_TAPS = 1_000_000


def _check_motion_and_intent(s: Scenario) -> None:
    t = s.tissue
    if t.model == "fractional":
        from telesurg.tissue.fractional import taps

        memory, n = t.fractional.memory, taps(t.fractional, s.simulation.timestep)
        if n < 1:
            raise ScenarioError(f"tissue.fractional.memory = {memory!r}: must be at least half a timestep "
                                f"({s.simulation.timestep!r} s), else the window L = round(memory/dt) is empty")
        if n > MAX_FRACTIONAL_TAPS:
            raise ScenarioError(f"tissue.fractional.memory = {memory!r}: L = round(memory/dt) = {n} taps; at most "
                                f"{MAX_FRACTIONAL_TAPS} are allowed (a shorter memory or a longer timestep)")
    for series in ("cardiac", "respiration"):
        phases, harmonics = getattr(t, f"{series}_phases"), getattr(t, f"{series}_harmonics")
        if phases and len(phases) != len(harmonics):
            raise ScenarioError(f"tissue.{series}_phases = {shown(list(phases))}: needs {len(harmonics)} "
                                f"entries, one per tissue.{series}_harmonics, or [] for zeros")
    o = s.operator
    if o.intent == "waypoints":
        w = o.waypoints
        if not w:
            raise ScenarioError("operator.waypoints = []: operator.intent = \"waypoints\" needs at least one "
                                "[t, dx, dy] row, the first at t = 0")
        if w[0][0] != 0.0:
            raise ScenarioError(f"operator.waypoints[0] = {shown(list(w[0]))}: the first time must be 0")
        for i in range(1, len(w)):
            if not w[i][0] > w[i - 1][0]:
                raise ScenarioError(f"operator.waypoints[{i}] = {shown(list(w[i]))}: times must increase "
                                    f"(after {w[i - 1][0]!r} s)")


#: The methods each kind of component must have (docs/tutorials/own-law.md).
COMPONENT_METHODS = {"controller.law": ("message", "torque"), "channel.model": ("receive", "send"),
                     "tissue.model": ("force",), "operator.model": ("force",)}


def import_component(key: str, path: str) -> type:
    """The class at ``package.module:ClassName``; ScenarioError when it cannot be used."""
    module_name, _, class_name = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # any failure to import is bad input, said in one line
        raise ScenarioError(f"{key} = {shown(path)}: cannot import {module_name} "
                            f"({type(exc).__name__}: {shown(str(exc))})") from None
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        raise ScenarioError(f"{key} = {shown(path)}: {module_name} has no class {class_name}")
    missing = [m for m in COMPONENT_METHODS[key] if not callable(getattr(cls, m, None))]
    if missing:
        raise ScenarioError(f"{key} = {shown(path)}: {class_name} lacks the method(s) {', '.join(missing)} "
                            f"(a {key.split('.')[0]} needs {', '.join(COMPONENT_METHODS[key])})")
    return cls


def load_components(s: Scenario) -> None:
    """Import and check every user component ``s`` names (ScenarioError in one line): run its code."""
    for key, path in s.python_components():
        import_component(key, path)


def unimported_components(s: Scenario) -> list[tuple[str, str]]:
    """(key, import path) of each user component whose module this process has not imported yet: what
    running a scenario read from a log would import (code the log names, run only with the user's consent)."""
    import sys

    return [(key, path) for key, path in s.python_components() if path.partition(":")[0] not in sys.modules]


def _check_components(s: Scenario, import_components: bool = True) -> None:
    custom = s.python_components()  # each an import path, its syntax checked by the key's own check
    if import_components:
        load_components(s)
    if custom and s.simulation.engine == "native":
        key, path = custom[0]
        raise ScenarioError(f"{key} = {shown(path)} is a Python component, which the native engine cannot "
                            "run: set simulation.engine = \"python\"")


def _check_consistency(s: Scenario, import_components: bool = True) -> None:
    dt = s.simulation.timestep
    _check_whole_steps("simulation.duration", s.simulation.duration, dt)
    if s.steps < 1:
        raise ScenarioError(f"simulation.duration = {s.simulation.duration!r}: must be at least one "
                            f"timestep ({dt!r} s)")
    for key in ("log_rate", "pose_rate", "scene_rate"):
        rate = getattr(s.simulation, key)
        if key != "log_rate" and rate == 0.0:
            continue  # derived from log_rate
        if rate * dt > 1.0 + 1e-12:
            raise ScenarioError(f"simulation.{key} = {rate!r}: must be <= 1/timestep = {1 / dt:g} Hz")
        _check_whole_steps(f"simulation.{key} (as its period 1/{key})", 1.0 / rate, dt)
    _check_channel(s)
    _check_motion_and_intent(s)
    _check_components(s, import_components)


SECTIONS = {f.name: f for f in dataclasses.fields(Scenario)}
SIDES = ("master", "slave")


@dataclass(frozen=True)
class _ArmChoice:
    """What parsing needs to know of one side's arm before the tables that depend on it."""

    name: str
    n: int
    home: tuple[float, ...]
    ranges: tuple[tuple[float, float], ...]
    theta: int  # p: the size of its theta (planar2: the paper's 3)
    label: str
    slides: tuple[bool, ...] = ()

    @property
    def planar(self) -> bool:
        return self.name == "planar2"

    def joints(self) -> str:
        """What a length message adds: nothing for planar2 (as ever), else whose joints."""
        if self.planar:
            return ""
        slides = [str(j + 1) for j, slide in enumerate(self.slides) if slide]
        metres = f" (joint{'s' if len(slides) > 1 else ''} {', '.join(slides)}: m, a slide)" if slides else ""
        return f", one per joint of arm {self.label!r}{metres}"


def _arm_choice(side: str, values: Any, base: ArmConfig) -> _ArmChoice:
    """The side's arm, checked: a shipped one or a readable arm file (exit 2 naming the fix otherwise)."""
    from telesurg.arms import ArmFileError, arm_path, check_arm_file, is_shipped
    from telesurg.arms.binding import file_theta

    raw = values.get("arm", base.arm) if isinstance(values, Mapping) else base.arm
    key = f"{side}.arm"
    name = build(ArmConfig, {"arm": raw}, side).arm if raw != base.arm else raw
    if name == "planar2":
        return _ArmChoice(name, 2, (), ((-math.inf, math.inf),) * 2, 3, name)
    try:
        checked = check_arm_file(arm_path(name))
        theta = len(file_theta(checked.path))
    except ArmFileError as exc:
        raise ScenarioError(f"{key} = {shown(name)}: {exc}") from None
    ranges = _file_ranges(checked.path)
    return _ArmChoice(name, checked.n, checked.home, ranges, theta, name if is_shipped(name) else checked.path.name,
                      checked.slides)


@functools.cache
def _gain_fields(cls: type) -> tuple[str, ...]:
    """A config class's per-joint gains (Gain fields: a number, or a list with one per joint)."""
    from telesurg.config import _fields_of, _is_gain

    hints, _ = _fields_of(cls)
    return tuple(f.name for f in dataclasses.fields(cls) if _is_gain(hints[f.name]) and f.name != "theta_hat0")


_RANGES: dict[tuple, tuple[tuple[float, float], ...]] = {}


def _file_ranges(path: Path) -> tuple[tuple[float, float], ...]:
    """An arm file's joint ranges (cached by path, mtime and size: reading them compiles the file)."""
    from telesurg.arms import load

    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    known = _RANGES.get(key)
    if known is None:
        known = _RANGES[key] = tuple(map(tuple, load(str(path)).joint_ranges.tolist()))
    return known


def _check_arms(s: Scenario, arms: dict[str, _ArmChoice]) -> None:
    """Arms and the keys sized by them agree: n, q0 in range, gains, theta_hat0, the task space."""
    m, sl = arms["master"], arms["slave"]
    if s.task_space:
        _check_task_space(s, arms)
    elif m.planar != sl.planar or m.n != sl.n:
        raise ScenarioError(
            f"master.arm = {shown(m.name)} ({m.n} joints) and slave.arm = {shown(sl.name)} ({sl.n} joints): "
            f"controller.law = {shown(s.controller.law)} couples the arms joint to joint, so both need the same "
            "number of joints (and planar2 pairs only with planar2); a task-space law (" + ", ".join(sorted(TASK_LAWS))
            + ") "
            "couples their tips instead")
    for side in SIDES:
        arm, config = arms[side], getattr(s, side)
        for i, (value, (low, high)) in enumerate(zip(config.q0, arm.ranges)):
            if not low - 1e-9 <= value <= high + 1e-9:
                raise ScenarioError(f"{side}.q0[{i}] = {value!r}: outside joint {i} of arm {arm.label!r}, whose "
                                    f"range is [{low:g}, {high:g}]")
    n = m.n
    c = s.controller
    joint_tables = () if s.task_space else (("", c), *((f"{name}.", getattr(c, name)) for name, law in LAWS.items()
                                                      if law.Config is not None and name not in TASK_LAWS))
    for table, config in joint_tables:
        for name in _gain_fields(type(config)):
            value = getattr(config, name)
            if isinstance(value, tuple) and len(value) != n:
                raise ScenarioError(f"controller.{table}{name.rstrip('_')} = {shown(list(value))}: expected one "
                                    f"number for every joint, or a list of {n}{m.joints()}")
    _check_passivity_laws(s)
    if m.planar and c.reference != "zero":
        raise ScenarioError(f"controller.reference = {shown(c.reference)}: planar2's adaptive law is the paper's, "
                            "about q = 0; \"home\" is for MJCF arms")
    if not m.planar:
        if len(c.theta_hat0) not in (0, m.theta) or m.theta != sl.theta and c.theta_hat0:
            raise ScenarioError(
                f"controller.theta_hat0 = {shown(list(c.theta_hat0))}: expected [] (controller.theta_hat0_scale x "
                f"the arm's own theta) or a list of {m.theta} finite numbers (kg, kg m, kg m^2), 10 per moving body "
                f"of arm {m.label!r} and 1 per joint")
    o = s.operator
    dim = 2 if m.planar else 3
    if len(o.intent_direction) not in ((2,) if m.planar else (2, 3)):
        raise ScenarioError(f"operator.intent_direction = {shown(list(o.intent_direction))}: expected 2 "
                            "numbers (horizontal, vertical)" + ("" if m.planar else ", or 3 (x, y, z)"))
    if o.waypoints and len(o.waypoints[0]) == 7 and not s.task_space:
        raise ScenarioError(f"operator.waypoints[0] = {shown(list(o.waypoints[0]))}: 7-column rows carry the "
                            "handle's orientation, which only task-space laws (" + ", ".join(sorted(TASK_LAWS))
                            + ") use: "
                            "[t, dx, dy, dz]")
    if o.waypoints and len(o.waypoints[0]) == 4 and dim == 2:
        raise ScenarioError(f"operator.waypoints[0] = {shown(list(o.waypoints[0]))}: planar2 moves in its plane: "
                            "[t, dx, dy] rows")
    t = s.tissue
    if sl.planar:
        spatial = [(k, getattr(t, k)) for k, default in (("surface", "plane"), ("normal", (0.0, 0.0, 1.0)),
                                                           ("friction", 0.0), ("viscous_friction", 0.0))
                   if getattr(t, k) != default]
        if spatial:
            key, value = spatial[0]
            raise ScenarioError(f"tissue.{key} = {shown(value if not isinstance(value, tuple) else list(value))}: "
                                "planar2 presses along its plane's vertical; surfaces, normals and friction are "
                                "for MJCF arms")
    elif math.hypot(*t.normal) < 1e-9:
        raise ScenarioError(f"tissue.normal = {shown(list(t.normal))}: must not be zero")


def _check_passivity_laws(s: Scenario) -> None:
    """energy_tank's tank levels are ordered; four_channel's transparent channels are derived, not given."""
    c = s.controller
    if c.law in ("energy_tank", "task_tank"):
        e = getattr(c, c.law)
        if not e.tank_min < e.tank_initial <= e.tank_max:
            raise ScenarioError(f"controller.{c.law}: tank_min = {e.tank_min!r}, tank_initial = "
                                f"{e.tank_initial!r}, tank_max = {e.tank_max!r}: expected tank_min < tank_initial "
                                "<= tank_max (J)")
    if c.law in ("four_channel", "task_four_channel") and getattr(c, c.law).transparent:
        from telesurg.control.four_channel import DERIVED

        table = getattr(c, c.law)
        given = [name for name in DERIVED if getattr(table, name) is not None]
        if given:
            raise ScenarioError(f"controller.{c.law}.{given[0]} = {shown(getattr(table, given[0]))}: "
                                "transparent = true derives C_1..C_4 from Lawrence's conditions; set "
                                f"controller.{c.law}.transparent = false to give them yourself")


def _check_task_space(s: Scenario, arms: dict[str, _ArmChoice]) -> None:
    """A task-space law needs two MJCF arms with a tip site in space (checked by the arm file's reader)."""
    for side in SIDES:
        if arms[side].planar:
            raise ScenarioError(f"{side}.arm = \"planar2\": controller.law = {shown(s.controller.law)} couples the "
                                "tips in space, so it needs MJCF arms with a `tip` site (psm, mtm, panda, or a file)")
    c = s.channel
    if s.controller.law == "task_wave":
        for direction in ("forward", "backward"):
            if not c.trace_ms(direction) and s.delay_steps(direction) < 1:
                raise ScenarioError(
                    f"channel.{direction}_delay = {getattr(c, f'{direction}_delay')!r}: controller.law = "
                    "\"task_wave\" needs at least one timestep each way (a zero delay is an algebraic loop)")


def scenario_from_dict(data: Mapping[str, Any], *, import_components: bool = True) -> Scenario:
    """Build and validate a scenario from TOML-shaped data (missing keys take defaults).

    Each side's arm is read first: it sizes q0 and dq0 (an MJCF arm fills them from its file's
    home keyframe when they are not given) and theta_hat0 ([] on MJCF arms, for
    controller.theta_hat0_scale times the arm's own theta).

    ``import_components`` (a scenario the user wrote): import each user component it names
    (``"package.module:Class"``) and check its methods. False (a scenario read from a log or any
    file that is data): check each import path's syntax only, and import nothing; a reader
    describes the component by its path (:mod:`telesurg.describe`), and running it needs
    :func:`load_components` first (``telesurg run --from --trust-components``).
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"a scenario is a table of sections, got {shown(data)}")
    base = Scenario()
    for name in data:
        if name not in SECTIONS:
            raise ScenarioError(f"[{name_shown(str(name))}]: unknown section; allowed sections are "
                                f"{', '.join(SECTIONS)}")
    arms = {side: _arm_choice(side, data.get(side, {}), getattr(base, side)) for side in SIDES}
    changes = {}
    for name, values in data.items():
        lengths = None
        if name == "channel" and isinstance(values, Mapping):
            values = apply_preset(dict(values))
        if name in SIDES and isinstance(values, Mapping):
            arm = arms[name]
            lengths = {"q0": (arm.n, arm.joints()), "dq0": (arm.n, arm.joints())}
            if not arm.planar:
                values = {"q0": list(arm.home), "dq0": [0.0] * arm.n, **values}
        if name == "controller" and isinstance(values, Mapping):
            if arms["master"].planar:
                lengths = {"theta_hat0": (3, "")}
            else:
                values = {"theta_hat0": [], "reference": "home", **values}
        changes[name] = build(type(getattr(base, name)), values, name, base=getattr(base, name), lengths=lengths)
    for side in SIDES:  # an MJCF arm whose table is absent: its defaults are its file's
        if side not in changes and not arms[side].planar:
            changes[side] = build(ArmConfig, {"arm": arms[side].name, "q0": list(arms[side].home),
                                              "dq0": [0.0] * arms[side].n}, side, base=getattr(base, side))
    if "controller" not in changes and not arms["master"].planar:
        changes["controller"] = dataclasses.replace(base.controller, theta_hat0=(), reference="home")
    scenario = dataclasses.replace(base, **changes)
    _check_arms(scenario, arms)
    _check_consistency(scenario, import_components)
    return scenario


#: Keys that change how other keys are read: an arm sizes q0, dq0 and the per-joint gains, and a preset
#: fills the channel's keys. :func:`replace_keys` leaves them to :func:`scenario_from_dict`.
STRUCTURAL_KEYS = frozenset({"master.arm", "slave.arm", "channel.preset"})


def replace_keys(base: Scenario, values: Mapping[str, Any], *, check: bool = True) -> Scenario:
    """``base`` with dotted keys (``section.key``, ``section.table.key``) set, validated.

    The same scenario, and the same errors, as :func:`scenario_from_dict` of base's data with
    those keys set, at a fraction of its cost: only the keys given are coerced, then every check
    that spans keys runs on the result. A sweep builds each run's scenario this way. A key in
    :data:`STRUCTURAL_KEYS` raises ValueError: give it to scenario_from_dict. ``check=False`` skips
    the checks across keys, for a scenario already built once with them (a sweep's run, validated
    before the sweep started, built again where it runs).
    """
    sections: dict[str, dict[str, Any]] = {}
    for key, value in values.items():
        if key in STRUCTURAL_KEYS:
            raise ValueError(f"{key} changes how other keys are read: build the scenario with scenario_from_dict")
        parts = key.split(".")
        if len(parts) < 2 or not all(parts):
            raise ScenarioError(f"{shown(key)}: not a scenario key (section.key)")
        if parts[0] not in SECTIONS:
            raise ScenarioError(f"[{name_shown(parts[0])}]: unknown section; allowed sections are "
                                f"{', '.join(SECTIONS)}")
        table = sections.setdefault(parts[0], {})
        for part in parts[1:-1]:
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                raise ScenarioError(f"{shown(key)}: not a scenario key")
        table[parts[-1]] = value
    arms = _arms_of(base) if check or any(name in SIDES or name == "controller" for name in sections) else None
    changes = {}
    for name, table in sections.items():
        lengths = None
        if name in SIDES:
            arm = arms[name]
            lengths = {"q0": (arm.n, arm.joints()), "dq0": (arm.n, arm.joints())}
        elif name == "controller" and arms["master"].planar:
            lengths = {"theta_hat0": (3, "")}
        changes[name] = build(type(getattr(base, name)), table, name, base=getattr(base, name), lengths=lengths)
    scenario = dataclasses.replace(base, **changes)
    if check:
        _check_arms(scenario, arms)
        _check_consistency(scenario)
    return scenario


def _arms_of(scenario: Scenario) -> dict[str, _ArmChoice]:
    """Both sides' arm choices, cached by the side's table and its arm file's mtime and size."""
    from telesurg.arms import arm_path

    out = {}
    for side in SIDES:
        config = getattr(scenario, side)
        try:
            stat = os.stat(arm_path(config.arm))
            stamp = (stat.st_mtime_ns, stat.st_size)
        except OSError:
            out[side] = _arm_choice(side, {}, config)  # says what is wrong with the file
            continue
        out[side] = _cached_arm_choice(side, config, stamp)
    return out


@functools.lru_cache(maxsize=256)
def _cached_arm_choice(side: str, config: ArmConfig, stamp: tuple[int, int]) -> _ArmChoice:
    return _arm_choice(side, {}, config)


def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``section.key=value`` (or ``section.table.key=value``); value is TOML, or a bare string."""
    name, sep, raw = text.partition("=")
    path = [p.strip() for p in name.strip().split(".")]
    if not sep or len(path) < 2 or not all(path):
        raise ScenarioError(f"--set {shown(text)}: expected section.key=value, e.g. channel.forward_delay=0.5")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except (tomllib.TOMLDecodeError, ValueError, RecursionError):  # not TOML: a bare string
        value = raw.strip()
    return path, value


def with_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """TOML-shaped data with each ``section.key=value`` override written in (in place)."""
    for text in overrides:
        path, value = parse_override(text)
        table = data
        for i, part in enumerate(path[:-1]):
            table = table.setdefault(part, {})
            if not isinstance(table, dict):
                raise ScenarioError(f"[{name_shown('.'.join(path[:i + 1]))}]: expected a table of keys, "
                                    f"got {shown(table)}")
        table[path[-1]] = value
        if path[:1] == ["channel"] and len(path) == 2 and path[1] in ("forward_trace", "backward_trace"):
            table.pop(f"{path[1]}_ms", None)  # a new trace file: its content replaces the one embedded
    return data


MAX_SCENARIO_BYTES = 1 << 20  # a scenario file is a few kB; anything past 1 MiB is not one
_MCAP_MAGIC = b"\x89MCAP"


def _read_scenario_text(p: Path) -> str:
    """The text of a scenario file; ScenarioError (one line) for anything that is not a readable one.

    Refuses what is not a regular file before opening it (a FIFO would block,
    /dev/zero never end), and an MCAP log with a hint to use --from. A UTF-8
    byte order mark is accepted and dropped.
    """
    import os
    import stat

    try:
        info = os.stat(p)
        if stat.S_ISDIR(info.st_mode):
            raise ScenarioError(f"{p}: is a directory, expected a .toml scenario file")
        if not stat.S_ISREG(info.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a socket" if stat.S_ISSOCK(info.st_mode)
                    else "a device" if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode)
                    else "not a regular file")
            raise ScenarioError(f"{p}: is {kind}, expected a .toml scenario file")
        with open(p, "rb") as f:
            if f.read(len(_MCAP_MAGIC)) == _MCAP_MAGIC:  # a log of any size: say how to use it
                raise ScenarioError(f"{p}: is an MCAP log, not a scenario file; to use the scenario it was "
                                    f"run with, give --from {p}")
            if info.st_size > MAX_SCENARIO_BYTES:
                raise ScenarioError(f"{p}: {info.st_size:,} bytes, too large for a scenario file "
                                    f"(at most {MAX_SCENARIO_BYTES:,})")
            f.seek(0)
            raw = f.read(MAX_SCENARIO_BYTES + 1)
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such scenario file") from None
    except OSError as exc:  # ELOOP, EACCES, ENAMETOOLONG, EISDIR, ...
        raise ScenarioError(f"{p}: cannot read it ({exc.strerror or type(exc).__name__})") from None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ScenarioError(f"{p}: is UTF-16 text (it starts with a UTF-16 byte order mark); "
                            "save it as UTF-8")
    try:
        return raw.decode("utf-8-sig")  # drops a UTF-8 byte order mark
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{p}: not a UTF-8 text file (byte {exc.start} is not UTF-8)") from None


def read_scenario_file(path: str | Path) -> dict[str, Any]:
    """TOML data of a scenario file, with trace files embedded; ScenarioError in one line."""
    from telesurg.outputs import short_text

    p = Path(path)
    text = _read_scenario_text(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{p}: malformed TOML: {short_text(str(exc), 200)}") from None
    except (ValueError, RecursionError) as exc:  # a 5000-digit integer, thousands of nested arrays
        raise ScenarioError(f"{p}: malformed TOML: {short_text(str(exc) or type(exc).__name__, 200)}") from None
    if isinstance(data.get("channel"), dict):
        data["channel"] = embed_traces(data["channel"], p.parent)
    resolve_arm_paths(data, p.parent)
    return data


def resolve_arm_paths(data: dict[str, Any], folder: Path) -> None:
    """An arm file named by a relative path is relative to ``folder`` (the scenario file's, or the working
    directory's for --set): written in as an absolute path, so the resolved scenario names the file."""
    from telesurg.arms import shipped

    for side in SIDES:
        table = data.get(side)
        if isinstance(table, dict) and isinstance(table.get("arm"), str):
            name = table["arm"]
            if name not in shipped() and name.lower().endswith(".xml") and not Path(name).expanduser().is_absolute():
                table["arm"] = str((folder / Path(name).expanduser()).resolve())


def load_scenario(path: str | Path | None = None, overrides: list[str] = ()) -> Scenario:
    """Read a scenario file (or the defaults when path is None) and apply overrides."""
    data = read_scenario_file(path) if path is not None else {}
    data = with_overrides(data, list(overrides))
    if isinstance(data.get("channel"), dict):
        data["channel"] = embed_traces(data["channel"], Path.cwd())
    resolve_arm_paths(data, Path.cwd())
    return scenario_from_dict(data)


#: One scenario key: its section, then config.KeyRow's fields (its key within the section, default, unit,
#: doc, type, bounds), so the two row types cannot drift apart.
ReferenceRow = typing.NamedTuple("ReferenceRow", [("section", str), *typing.get_type_hints(KeyRow).items()])
ReferenceRow.__doc__ = "One scenario key: its section, its key within the section, and its declaration (config.KeyRow)."


def reference_rows() -> list[ReferenceRow]:
    """Every scenario key, in the order of the sections and their fields: the scenario reference's rows.

    Read from the config classes' field declarations (:func:`telesurg.config.spec`), so the reference
    cannot drift from what :func:`scenario_from_dict` accepts.
    """
    rows = []
    base = Scenario()
    for section in dataclasses.fields(base):
        for row in config_rows(getattr(base, section.name), section.name):
            rows.append(ReferenceRow(section.name, *row._replace(key=row.key.partition(".")[2])))
    return rows


def _cell(text: str) -> str:
    """Text for a Markdown table cell: pipes escaped."""
    return text.replace("|", "\\|")


def reference_table() -> str:
    """The scenario reference as a Markdown table: key, type, default, unit, allowed values, meaning."""
    lines = ["| key | type | default | unit | allowed | meaning |", "|---|---|---|---|---|---|"]
    for row in reference_rows():
        lines.append(f"| `{row.section}.{row.key}` | {row.type} | `{_cell(row.default)}` | {_cell(row.unit)} | "
                     f"{_cell(row.bounds)} | {_cell(row.doc)} |")
    return "\n".join(lines)


__all__ = ["Scenario", "ScenarioError", "load_scenario", "scenario_from_dict", "plain"]
