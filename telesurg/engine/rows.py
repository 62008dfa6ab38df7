"""Rows as messages: the one encoder of /telesurg/state and /telesurg/pose, for both engines.

A row's fields and their widths come from its run's layout (telesurg.layout.RowLayout): n joints per arm,
the task dimension of each tip, the parameters the law logs. orjson prints each float as its shortest
round-tripping decimal, in Rust; rows are Python lists of floats (a block's ``tolist()``), so the same
row gives the same bytes whichever engine made it.
"""

from __future__ import annotations

from typing import Any

import orjson

from telesurg.layout import R_STEP, R_T, RowLayout

_dumps = orjson.dumps


class StateEncoder:
    """Encodes rows of one run: which optional fields its messages carry is fixed per run."""

    def __init__(self, row: RowLayout, theta_hat: bool, unilateral: bool) -> None:
        self.row = row
        self.theta_hat = theta_hat
        self.unilateral = unilateral
        f = row.field
        self._sides = []
        for side in ("master", "slave"):
            quaternion = f"{side}.tip_quaternion" in row.offsets
            self._sides.append((side, f(f"{side}.q"), f(f"{side}.dq"), f(f"{side}.tau"), f(f"{side}.theta_hat"),
                                f(f"{side}.tip"), f(f"{side}.tip_quaternion") if quaternion else None))
        self._fields = [(name, f(name)) for name in ("operator_force", "tissue_force", "sync_error")]
        o = row.offsets
        self._scalars = [(name, o[name]) for name in ("forward_age", "backward_age", "active_force")]
        self._penetration, self._contact = o["penetration"], o["in_contact"]
        # the grouped blocks after the common fields: "task.*" (MODELS.md 8), the law's "energy.*", "tank.*", ...
        self._groups: dict[str, list] = {}
        for name in row.offsets:
            group, dot, key = name.partition(".")
            if dot and group not in ("master", "slave"):
                self._groups.setdefault(group, []).append((key, row.widths[name] == 1, f(name)))

    def message(self, r: list[float]) -> dict[str, Any]:
        msg: dict[str, Any] = {"t": r[R_T]}
        for side, q, dq, tau, theta, tip, quaternion in self._sides:
            values = {"q": r[q], "dq": r[dq], "tau": r[tau]}
            if self.theta_hat:
                values["theta_hat"] = r[theta]
            values["tip"] = r[tip]
            if quaternion is not None:
                values["tip_quaternion"] = r[quaternion]
            msg[side] = values
        for name, at in self._fields:
            msg[name] = r[at]
        for name, at in self._scalars:
            msg[name] = r[at]
        if self.unilateral:
            msg["penetration"] = r[self._penetration]
            msg["in_contact"] = r[self._contact]
        for group, fields in self._groups.items():
            msg[group] = {name: r[at.start] if scalar else r[at] for name, scalar, at in fields}
        return msg

    def state(self, r: list[float]) -> bytes:
        return _dumps(self.message(r))


class PoseEncoder:
    """/telesurg/pose: what a replay needs, the whole qpos and the tissue body's pose."""

    def __init__(self, row: RowLayout) -> None:
        f = row.field
        self._qpos, self._position, self._quaternion = f("qpos"), f("tissue_position"), f("tissue_quaternion")

    def message(self, r: list[float]) -> dict[str, Any]:
        return {"t": r[R_T], "qpos": r[self._qpos], "tissue_position": r[self._position],
                "tissue_quaternion": r[self._quaternion]}

    def pose(self, r: list[float]) -> bytes:
        return _dumps(self.message(r))


class Sample:
    """A row read by name (what the 3D scene and the tests use)."""

    __slots__ = ("row", "layout")

    def __init__(self, row: list[float], layout: RowLayout) -> None:
        self.row = row
        self.layout = layout

    def _get(self, name: str) -> tuple[float, ...]:
        return tuple(self.row[self.layout.field(name)])

    def _one(self, name: str) -> float:
        return self.row[self.layout.offsets[name]]

    step = property(lambda self: int(self.row[R_STEP]))
    t = property(lambda self: self.row[R_T])
    q_master = property(lambda self: self._get("master.q"))
    dq_master = property(lambda self: self._get("master.dq"))
    tau_master = property(lambda self: self._get("master.tau"))
    theta_hat_master = property(lambda self: self._get("master.theta_hat"))
    tip_master = property(lambda self: self._get("master.tip"))
    q_slave = property(lambda self: self._get("slave.q"))
    dq_slave = property(lambda self: self._get("slave.dq"))
    tau_slave = property(lambda self: self._get("slave.tau"))
    theta_hat_slave = property(lambda self: self._get("slave.theta_hat"))
    tip_slave = property(lambda self: self._get("slave.tip"))
    operator_force = property(lambda self: self._get("operator_force"))
    tissue_force = property(lambda self: self._get("tissue_force"))
    sync_error = property(lambda self: self._get("sync_error"))
    tissue_height = property(lambda self: self._one("height"))
    remote_tip = property(lambda self: self._get("remote_tip"))
    forward_age = property(lambda self: self._one("forward_age"))
    backward_age = property(lambda self: self._one("backward_age"))
    penetration = property(lambda self: self._one("penetration"))
    in_contact = property(lambda self: self._one("in_contact") != 0.0)
    active_force = property(lambda self: self._one("active_force"))
    qpos = property(lambda self: self._get("qpos"))
    tissue_position = property(lambda self: self._get("tissue_position"))
    tissue_quaternion = property(lambda self: self._get("tissue_quaternion"))
