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
        """A row as its /telesurg/state message: t, each side's q, dq, tau (theta_hat), tip, then the rest.

        The dict that is encoded as JSON (and that telesurg.run_outputs.Signals flattens): every
        field in its unit (s, rad, rad/s, N m, m, N), the optional fields only when the run has them.
        """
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
        """The row's /telesurg/state message as JSON bytes (orjson)."""
        return _dumps(self.message(r))


class PoseEncoder:
    """/telesurg/pose: what a replay needs, the whole qpos and the tissue body's pose."""

    def __init__(self, row: RowLayout) -> None:
        f = row.field
        self._qpos, self._position, self._quaternion = f("qpos"), f("tissue_position"), f("tissue_quaternion")

    def message(self, r: list[float]) -> dict[str, Any]:
        """A row as its /telesurg/pose message: t (s), the whole qpos, the tissue body's position (m) and quaternion."""
        return {"t": r[R_T], "qpos": r[self._qpos], "tissue_position": r[self._position],
                "tissue_quaternion": r[self._quaternion]}

    def pose(self, r: list[float]) -> bytes:
        """The row's /telesurg/pose message as JSON bytes (orjson)."""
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

    step = property(lambda self: int(self.row[R_STEP]), doc="The sampled step k.")
    t = property(lambda self: self.row[R_T], doc="Its sim time t = k dt, s.")
    q_master = property(lambda self: self._get("master.q"), doc="The master's joint positions, rad (m for a slide).")
    dq_master = property(lambda self: self._get("master.dq"),
                         doc="The master's joint velocities, rad/s (m/s for a slide).")
    tau_master = property(lambda self: self._get("master.tau"),
                          doc="The master's applied torques, N m (N for a slide).")
    theta_hat_master = property(lambda self: self._get("master.theta_hat"),
                                doc="The master law's parameter estimate (empty when none is logged).")
    tip_master = property(lambda self: self._get("master.tip"),
                          doc="The master's tip, m (planar2: in its plane; else from its mount, world axes).")
    q_slave = property(lambda self: self._get("slave.q"), doc="The slave's joint positions, rad (m for a slide).")
    dq_slave = property(lambda self: self._get("slave.dq"),
                        doc="The slave's joint velocities, rad/s (m/s for a slide).")
    tau_slave = property(lambda self: self._get("slave.tau"), doc="The slave's applied torques, N m (N for a slide).")
    theta_hat_slave = property(lambda self: self._get("slave.theta_hat"),
                               doc="The slave law's parameter estimate (empty when none is logged).")
    tip_slave = property(lambda self: self._get("slave.tip"), doc="The slave's tip, m.")
    operator_force = property(lambda self: self._get("operator_force"),
                              doc="F_h, the hand's force on the master tip, N.")
    tissue_force = property(lambda self: self._get("tissue_force"),
                            doc="F_e, the force the slave tip applies to the tissue, N.")
    sync_error = property(lambda self: self._get("sync_error"),
                          doc="q_m(s) - q_s(k) per joint, rad (a task-space law: the tip's tracking error, m).")
    tissue_height = property(lambda self: self._one("height"), doc="The drawn tissue's height, m.")
    remote_tip = property(lambda self: self._get("remote_tip"),
                          doc="The master tip the slave holds (from the held packet), m.")
    forward_age = property(lambda self: self._one("forward_age"),
                           doc="The age (k - s) dt of the sample the slave holds, s.")
    backward_age = property(lambda self: self._one("backward_age"), doc="The age of the sample the master holds, s.")
    penetration = property(lambda self: self._one("penetration"),
                           doc="The tip's penetration into the tissue, m (unilateral contact).")
    in_contact = property(lambda self: self._one("in_contact") != 0.0, doc="Whether the tip touches the tissue.")
    active_force = property(lambda self: self._one("active_force"), doc="a(t), the tissue's active force, N.")
    qpos = property(lambda self: self._get("qpos"), doc="The scene's whole qpos (both arms and the tissue body).")
    tissue_position = property(lambda self: self._get("tissue_position"), doc="The tissue body's position, m.")
    tissue_quaternion = property(lambda self: self._get("tissue_quaternion"),
                                 doc="The tissue body's orientation, unit quaternion (w, x, y, z).")
