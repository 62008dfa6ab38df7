"""The ``[channel]`` table (MODELS.md section 2): keys, presets and traces.

A preset fills, key by key, what the scenario does not set (both directions'
base delay, jitter and loss); a trace file is read once at load time and its
delays are embedded in the scenario (``forward_trace_ms``), so a logged run
re-runs without the file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from telesurg.config import ConfigError, shown, spec

Jitter = Literal["none", "uniform", "normal", "exponential", "pareto"]
Loss = Literal["none", "bernoulli", "gilbert_elliott"]
Preset = Literal["none", "lan", "metro_5g", "transatlantic", "satellite"]

#: One-way figures from published telesurgery links (MODELS.md section 2).
PRESETS: dict[str, dict[str, Any]] = {
    # hospital LAN
    "lan": {"forward_delay": 0.002, "backward_delay": 0.002, "jitter": "normal", "jitter_scale": 0.0005,
            "loss": "bernoulli", "loss_rate": 0.001},
    # 5G trials, ~18 ms motion-command latency (Moustris 2023)
    "metro_5g": {"forward_delay": 0.015, "backward_delay": 0.015, "jitter": "normal",
                 "jitter_scale": 0.003, "loss": "bernoulli", "loss_rate": 0.005},
    # Operation Lindbergh, 155 ms round trip (Marescaux 2001)
    "transatlantic": {"forward_delay": 0.078, "backward_delay": 0.078, "jitter": "normal",
                      "jitter_scale": 0.005, "loss": "gilbert_elliott", "ge_good_to_bad": 0.005,
                      "ge_bad_to_good": 0.5},
    # GEO satellite link, ~600 ms round trip (Rayman 2005)
    "satellite": {"forward_delay": 0.3, "backward_delay": 0.3, "jitter": "normal", "jitter_scale": 0.02,
                  "loss": "gilbert_elliott", "ge_good_to_bad": 0.02, "ge_bad_to_good": 0.5},
}
PRESET_SOURCES = {"lan": "hospital LAN", "metro_5g": "5G trials (Moustris 2023)",
                  "transatlantic": "Operation Lindbergh (Marescaux 2001)",
                  "satellite": "GEO satellite link (Rayman 2005)"}


def _probability(name: str, doc: str, default: float) -> Any:
    return spec(default, "", ge=0.0, le=1.0, doc=doc)


@dataclass(frozen=True)
class ChannelConfig:
    """The ``[channel]`` table: each direction's packet stream (MODELS.md section 2).

    Base delays T_f, T_b, the send period, a sinusoidal delay profile and the playout delay are in
    s (whole steps where stated); ``jitter`` with ``jitter_scale`` w (s) and ``pareto_shape``;
    ``loss`` ("bernoulli" with ``loss_rate``, or "gilbert_elliott" with its four probabilities);
    trace files of one-way delays in ms, embedded at load as ``*_trace_ms``; a ``seed``; a
    ``preset`` that fills what is not set; ``model`` "packets" or a user's own
    ("package.module:Class", with its ``custom`` table).
    """

    model: str = spec("packets", doc='"packets" (MODELS.md section 2) or "package.module:Class" (python engine)')
    preset: Preset = spec("none", doc="fills base delays, jitter and loss not set here")
    forward_delay: float = spec(0.1, "s", ge=0.0, le=1e4, doc="master to slave base delay, T_f")
    backward_delay: float = spec(0.1, "s", ge=0.0, le=1e4, doc="slave to master base delay, T_b")
    send_period: float | None = spec(None, "s", gt=0.0, le=1e4, doc="time between packets; derived: one step")
    delay_amplitude: float = spec(0.0, "s", ge=0.0, le=1e4, doc="A in T(t) = base + A sin(2 pi f t)")
    delay_frequency: float = spec(0.0, "Hz", ge=0.0, le=1e6, doc="f of the delay profile")
    jitter: Jitter = spec("none", doc="per-packet jitter J added to T(t)")
    jitter_scale: float = spec(0.0, "s", ge=0.0, le=1e4, doc="w: uniform half-width, normal sd, exponential mean, "
                                                              "pareto scale")
    pareto_shape: float = spec(3.0, "", gt=0.0, le=1e6, doc="Lomax shape of pareto jitter")
    loss: Loss = spec("none", doc="packet loss model")
    loss_rate: float = _probability("loss_rate", "bernoulli: probability a packet is lost", 0.0)
    ge_good_to_bad: float = _probability("ge_good_to_bad", "gilbert_elliott: p, Good to Bad per packet", 0.01)
    ge_bad_to_good: float = _probability("ge_bad_to_good", "gilbert_elliott: r, Bad to Good per packet", 0.5)
    ge_loss_good: float = _probability("ge_loss_good", "gilbert_elliott: loss probability in Good", 0.0)
    ge_loss_bad: float = _probability("ge_loss_bad", "gilbert_elliott: loss probability in Bad", 1.0)
    playout_delay: float = spec(0.0, "s", ge=0.0, le=1e4, doc="T_p: jitter buffer, hold only samples >= T_p old")
    forward_trace: str = spec("", doc="file of one-way delays in ms, one per packet, 'lost' or empty = lost; "
                                      "relative to the scenario file (by --set: to the working directory)")
    backward_trace: str = spec("", doc="as forward_trace, slave to master")
    forward_trace_ms: tuple[float, ...] = spec((), "ms", ge=0.0, le=1e7, nan_ok=True,
                                               doc="the forward trace's delays, embedded at load (nan: lost)")
    backward_trace_ms: tuple[float, ...] = spec((), "ms", ge=0.0, le=1e7, nan_ok=True,
                                                doc="the backward trace's delays, embedded at load (nan: lost)")
    seed: int = spec(0, "", ge=0, le=2 ** 63 - 1, doc="seeds jitter and loss, each direction its own streams")
    custom: Mapping[str, Any] = spec({}, doc="[channel.custom]: parameters of an imported network model")

    def trace_ms(self, direction: str) -> tuple[float, ...]:
        """A direction's embedded trace: one-way delays in ms, one per packet in send order, NaN for lost.

        ``direction`` is "forward" or "backward"; the tuple is empty when that direction has no trace.
        """
        return getattr(self, f"{direction}_trace_ms")

    @property
    def random(self) -> bool:
        """Whether any packet's delay or loss is drawn or traced (else the channel is a formula)."""
        return self.jitter != "none" or self.loss != "none" or bool(self.forward_trace_ms) \
            or bool(self.backward_trace_ms)


def apply_preset(table: dict[str, Any]) -> dict[str, Any]:
    """The [channel] table with its preset's keys filled where the table does not set them."""
    name = table.get("preset", "none")
    if name == "none" or not isinstance(name, str) or name not in PRESETS:
        return table  # an unknown name is refused by validation, with the list of names
    return {**PRESETS[name], **table}


def preset_keys() -> set[str]:
    """Every key a preset fills."""
    return {key for preset in PRESETS.values() for key in preset}


def refill_preset(table: dict[str, Any], given: set[str]) -> dict[str, Any]:
    """The [channel] table without the keys a preset fills, except those in ``given``.

    For a preset set on top of a complete scenario (a log's, a sweep's base that writes every key):
    there it would fill nothing; after this it fills what was not given alongside it.
    """
    drop = preset_keys() - given
    return {k: v for k, v in table.items() if k not in drop}


def read_trace(key: str, path: Path) -> tuple[float, ...]:
    """One-way delays (ms) from a trace file, NaN for a lost packet; ConfigError naming the line."""
    try:
        if not path.is_file():
            raise ConfigError(f"{key} = {shown(str(path))}: no such trace file")
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{key} = {shown(str(path))}: not a UTF-8 text file") from None
    except OSError as exc:
        raise ConfigError(f"{key} = {shown(str(path))}: cannot read it ({exc.strerror})") from None
    delays = []
    for number, line in enumerate(text.splitlines(), start=1):
        item = line.strip()
        if item == "" or item.lower() == "lost":
            delays.append(math.nan)
            continue
        try:
            value = float(item)
        except ValueError:
            value = math.nan
            ok = False
        else:
            ok = math.isfinite(value) and value >= 0.0
        if not ok:
            raise ConfigError(f"{key} = {shown(str(path))}: line {number} is {shown(item)}; expected a "
                              "delay in ms >= 0, 'lost' or an empty line")
        delays.append(value)
    if not delays:
        raise ConfigError(f"{key} = {shown(str(path))}: the trace is empty")
    return tuple(delays)


def embed_traces(table: dict[str, Any], base_dir: Path) -> dict[str, Any]:
    """The [channel] table with each trace file read into its ``*_trace_ms`` key."""
    out = dict(table)
    for direction in ("forward", "backward"):
        path = table.get(f"{direction}_trace")
        if isinstance(path, str) and path and f"{direction}_trace_ms" not in table:
            p = Path(path)
            out[f"{direction}_trace_ms"] = list(read_trace(f"channel.{direction}_trace", p if p.is_absolute()
                                                           else base_dir / p))
    return out
