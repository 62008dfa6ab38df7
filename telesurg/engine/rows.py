"""Rows as messages: the one encoder of /telesurg/state and /telesurg/pose, for both engines.

orjson prints each float as its shortest round-tripping decimal, in Rust;
rows are Python lists of floats (a native block's ``tolist()``), so the same
row gives the same bytes whichever engine made it.
"""

from __future__ import annotations

from typing import Any

import orjson

from telesurg.engine.layout import (
    R_ACTIVE,
    R_AGE_B,
    R_AGE_F,
    R_CONTACT,
    R_DQM,
    R_DQS,
    R_FE,
    R_FH,
    R_HEIGHT,
    R_PENETRATION,
    R_QM,
    R_QPOS,
    R_QS,
    R_REMOTE,
    R_STEP,
    R_SYNC,
    R_T,
    R_TAUM,
    R_TAUS,
    R_THM,
    R_THS,
    R_TIPM,
    R_TIPS,
    R_TISSUE_POS,
    R_TISSUE_QUAT,
)

_dumps = orjson.dumps


class StateEncoder:
    """Encodes rows of one run: which optional fields its messages carry is fixed per run."""

    def __init__(self, theta_hat: bool, unilateral: bool) -> None:
        self.theta_hat = theta_hat
        self.unilateral = unilateral

    def message(self, r: list[float]) -> dict[str, Any]:
        master = {"q": r[R_QM:R_QM + 2], "dq": r[R_DQM:R_DQM + 2], "tau": r[R_TAUM:R_TAUM + 2]}
        slave = {"q": r[R_QS:R_QS + 2], "dq": r[R_DQS:R_DQS + 2], "tau": r[R_TAUS:R_TAUS + 2]}
        if self.theta_hat:
            master["theta_hat"] = r[R_THM:R_THM + 3]
            slave["theta_hat"] = r[R_THS:R_THS + 3]
        master["tip"] = r[R_TIPM:R_TIPM + 2]
        slave["tip"] = r[R_TIPS:R_TIPS + 2]
        msg = {"t": r[R_T], "master": master, "slave": slave, "operator_force": r[R_FH:R_FH + 2],
               "tissue_force": r[R_FE:R_FE + 2], "sync_error": r[R_SYNC:R_SYNC + 2],
               "forward_age": r[R_AGE_F], "backward_age": r[R_AGE_B], "active_force": r[R_ACTIVE]}
        if self.unilateral:
            msg["penetration"] = r[R_PENETRATION]
            msg["in_contact"] = r[R_CONTACT]
        return msg

    def state(self, r: list[float]) -> bytes:
        return _dumps(self.message(r))


def pose_message(r: list[float]) -> dict[str, Any]:
    return {"t": r[R_T], "qpos": r[R_QPOS:], "tissue_position": r[R_TISSUE_POS:R_TISSUE_POS + 3],
            "tissue_quaternion": r[R_TISSUE_QUAT:R_TISSUE_QUAT + 4]}


def encode_pose(r: list[float]) -> bytes:
    return _dumps(pose_message(r))


class Sample:
    """A row read by name (what the 3D scene and the tests use)."""

    __slots__ = ("row",)

    def __init__(self, row: list[float]) -> None:
        self.row = row

    def _pair(self, at: int) -> tuple[float, float]:
        r = self.row
        return r[at], r[at + 1]

    step = property(lambda self: int(self.row[R_STEP]))
    t = property(lambda self: self.row[R_T])
    q_master = property(lambda self: self._pair(R_QM))
    dq_master = property(lambda self: self._pair(R_DQM))
    tau_master = property(lambda self: self._pair(R_TAUM))
    theta_hat_master = property(lambda self: tuple(self.row[R_THM:R_THM + 3]))
    tip_master = property(lambda self: self._pair(R_TIPM))
    q_slave = property(lambda self: self._pair(R_QS))
    dq_slave = property(lambda self: self._pair(R_DQS))
    tau_slave = property(lambda self: self._pair(R_TAUS))
    theta_hat_slave = property(lambda self: tuple(self.row[R_THS:R_THS + 3]))
    tip_slave = property(lambda self: self._pair(R_TIPS))
    operator_force = property(lambda self: self._pair(R_FH))
    tissue_force = property(lambda self: self._pair(R_FE))
    sync_error = property(lambda self: self._pair(R_SYNC))
    tissue_height = property(lambda self: self.row[R_HEIGHT])
    remote_tip = property(lambda self: self._pair(R_REMOTE))
    forward_age = property(lambda self: self.row[R_AGE_F])
    backward_age = property(lambda self: self.row[R_AGE_B])
    penetration = property(lambda self: self.row[R_PENETRATION])
    in_contact = property(lambda self: self.row[R_CONTACT] != 0.0)
    active_force = property(lambda self: self.row[R_ACTIVE])
    qpos = property(lambda self: tuple(self.row[R_QPOS:]))
    tissue_position = property(lambda self: tuple(self.row[R_TISSUE_POS:R_TISSUE_POS + 3]))
    tissue_quaternion = property(lambda self: tuple(self.row[R_TISSUE_QUAT:R_TISSUE_QUAT + 4]))
