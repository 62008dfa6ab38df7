"""The flat layout both engines run on, computed from the compiled model and the chosen components.

Both engines keep a run in one buffer ``U`` of float64 (the native engine in
``MjData.userdata``, the python engine in a list)::

    [ header | sides | parameters | draws | state | initial state image | row | rows | events ]

- the **header** (the ``H_*`` indices below) holds the run's bookkeeping and
  the offset of every block;
- each **side** (master, slave) has a small block of ``SIDE_*`` offsets: where
  its arm's parameters and workspace are, its law's, and the fields of the
  current row it reads and writes -- its port;
- the **row** is everything one step computes, in the order :class:`RowLayout`
  gives for this run (sized by each arm's n and task dimension and the law's
  logged parameters); a sampled step copies it into the ring of **rows**, and
  one encoder (telesurg.engine.rows) turns a row into the /telesurg/state and
  /telesurg/pose messages, so the engines' logs agree byte for byte when
  their rows do;
- the **state** region (component states, accumulators, the row) is
  contiguous, so a new run (time back at 0, as ``mujoco.rollout`` starts each
  rollout) is one copy of its image.

Nothing here is fixed to two joints: every size comes from the model and the
components (:func:`row_layout`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

MAGIC = 7310573.0  # "telesurg" in no particular encoding: marks userdata as ours

# -- the header ---------------------------------------------------------------------------------
(H_MAGIC, H_SIZE, H_STATUS, H_DIVERGED_T, H_REASON, H_CALLS, H_CALLS_PER_STEP, H_STEP, H_FINAL,
 H_LAST_STEP, H_DT, H_LOG_EVERY, H_SAMPLE_EVERY,
 H_ROW_CAP, H_ROW_COUNT, H_ROWS, H_ROW_WIDTH, H_EVENT_CAP, H_EVENT_COUNT, H_EVENTS,
 H_STATE, H_STATE_SIZE, H_IMAGE,
 H_MASTER, H_SLAVE, H_ROW, H_NQ,
 H_WAVE, H_UNILATERAL, H_MOTION, H_USER_CHANNEL, H_USER_TISSUE, H_USER_OPERATOR,
 H_P_FORWARD, H_S_FORWARD, H_P_BACKWARD, H_S_BACKWARD, H_P_TISSUE, H_S_TISSUE, H_P_MOTION,
 H_P_OPERATOR, H_S_OPERATOR, H_ACCUMULATORS,
 H_TISSUE_BODY, H_CT, H_XFRC_T, H_TISSUE_AXIS,
 H_R_FH, H_R_FE, H_R_SYNC, H_R_HEIGHT, H_R_REMOTE, H_R_AGE_F, H_R_AGE_B, H_R_PENETRATION, H_R_CONTACT,
 H_R_ACTIVE, H_R_TISSUE_POS, H_R_TISSUE_QUAT, H_R_QPOS, H_PAYLOAD,
 H_TASK, H_MESSAGE, H_ZERO, H_R_TASK, H_TASK_ACC,
 H_BOOK, H_LOG_MAP, H_LOG_COUNT, H_PASSIVITY_ACC) = range(70)
HEADER = 70

# -- a side's port: absolute offsets into U, except the counts --------------------------------
(SIDE_ROLE, SIDE_N, SIDE_DIM, SIDE_LAW, SIDE_ARM, SIDE_WORK, SIDE_LAW_P, SIDE_LAW_S,
 SIDE_Q, SIDE_DQ, SIDE_TAU, SIDE_THETA, SIDE_NTHETA, SIDE_TIP, SIDE_QUAT, SIDE_TIPV, SIDE_FORCE,
 SIDE_OUT, SIDE_HELD, SIDE_SCRATCH, SIDE_USER, SIDE_TASK, SIDE_MEASURED, SIDE_BOOK) = range(24)
SIDE_FIELDS = 24
# SIDE_MEASURED: where this side's force sensor reads (the master: F_h, the row's operator_force; the slave:
# F_e, its tissue_force), absolute. SIDE_BOOK: where the held payload carries the other side's E_in (MODELS.md
# 9.1), absolute; -1 for a law without an energy book.
MASTER, SLAVE = 0.0, 1.0

# Run status (H_STATUS) and why a run diverged (H_REASON)
RUNNING, DIVERGED, FAILED = 0.0, 1.0, 2.0
REASON_TORQUE, REASON_NONFINITE, REASON_ANGLE, REASON_SPEED, REASON_THETA, REASON_WARNING = range(1, 7)

# An event: (t, kind); kinds
EVENT_WIDTH = 2
EVENT_CONTACT_LOST, EVENT_CONTACT_MADE = 0.0, 1.0

# Row fields every layout starts with
R_STEP, R_T = 0, 1


# -- the task-space port (telesurg.control.task; MODELS.md 8) ---------------------------------------
TASK_MESSAGE = 33  # both directions' messages, padded to one width (field offsets: telesurg.control.task)
TASK_ZERO_WAVE = 3  # the wave leads each message: before any wave arrives a receiver holds zeros there
#: The task block of a task-space run's row, after the others: (field, width)
TASK_ROW_FIELDS = (("target", 3), ("target_quaternion", 4), ("orientation_error", 1), ("feedback_force", 3),
                   ("feedback_error", 3), ("clutch", 1), ("held_clutch", 1), ("jaw_target", 1), ("rcm_drift", 1),
                   ("operator_torque", 3))


def message_width(n: int, task: bool = False, law: int | None = None) -> int:
    """A law's message: 2 n floats in joint space (``law``: a law's own width, when it sends more); the
    task-space port's else."""
    if task:
        return TASK_MESSAGE
    return 2 * n if law is None else law


def payload_width(n: int, dim: int, task: bool = False, law: int | None = None, book: bool = False) -> int:
    """What a channel packet carries: the sender's message, the master's q (n) and its tip (dim), then,
    for a law with an energy book (MODELS.md 9.1), the sender's E_in."""
    return message_width(n, task, law) + n + dim + (1 if book else 0)


# -- the energy book (MODELS.md 9.1): the head of a book-keeping law's state ------------------------------
B_IN, B_OUT, B_DISSIPATED, B_ALLOWANCE, B_TANK = range(5)
BOOK = 5
#: The book's fields in a row, after the others: (field, side, state entry)
BOOK_ROW_FIELDS = (("energy.master_in", 0, B_IN), ("energy.master_out", 0, B_OUT),
                   ("energy.slave_in", 1, B_IN), ("energy.slave_out", 1, B_OUT),
                   ("energy.master_dissipated", 0, B_DISSIPATED), ("energy.slave_dissipated", 1, B_DISSIPATED))
TANK_ROW_FIELDS = (("tank.master", 0, B_TANK), ("tank.slave", 1, B_TANK))
# The passivity accumulators: each side's largest E_out - allowance (every step), then over logged
# samples in contact: sum |F_h - F_e|^2, sum |F_e|^2 and their count (the transparency, MODELS.md 9.4).
(P_VIOLATION_M, P_VIOLATION_S, P_TRANSPARENCY_SQ, P_FORCE_SQ, P_TRANSPARENCY_N) = range(5)
PASSIVITY_ACCUMULATORS = 5


def scratch_size(n: int, p: int) -> int:
    """A side's scratch: the laws' joint vectors (5 n) and a gradient of theta (p)."""
    return 5 * n + p


@dataclass(frozen=True)
class SideRow:
    """Where one side's fields sit in the row (relative to its start)."""

    q: int
    dq: int
    tau: int
    theta: int
    tip: int
    quat: int  # -1: no orientation logged (planar2)


@dataclass(frozen=True)
class RowLayout:
    """The row of one run: its fields, in order, and each one's offset and width.

    For the paper's planar2 arms and law it is the same row as ever (n = 2, a 2-vector tip, three
    parameters), so the logs it encodes keep their bytes.
    """

    n: tuple[int, int]  # joints, master and slave
    dim: tuple[int, int]  # task dimension (2: planar2's plane, 3: space)
    theta: tuple[int, int]  # parameters logged per side (the law's estimate)
    quaternion: tuple[bool, bool]  # whether each tip's orientation is logged
    nq: int
    task: bool = False  # a task-space law: the task block, and sync_error is the tip's tracking error (3)
    law_fields: tuple[tuple[str, int], ...] = ()  # a law's own fields (energy book, estimates), after the rest
    offsets: dict[str, int] = field(default_factory=dict)
    widths: dict[str, int] = field(default_factory=dict)

    @property
    def width(self) -> int:
        """The row's length in doubles: every field, then the scene's qpos."""
        return self.offsets["qpos"] + self.nq

    def side(self, i: int) -> SideRow:
        """Where side ``i``'s fields sit (0 master, 1 slave): their offsets, -1 for no tip quaternion."""
        name = ("master", "slave")[i]
        o = self.offsets
        return SideRow(o[f"{name}.q"], o[f"{name}.dq"], o[f"{name}.tau"], o[f"{name}.theta_hat"],
                       o[f"{name}.tip"], o.get(f"{name}.tip_quaternion", -1))

    def field(self, name: str) -> slice:
        """The slice of the row holding the field ``name`` ("master.q", "tissue_force", ...)."""
        at = self.offsets[name]
        return slice(at, at + self.widths[name])


def row_layout(n: tuple[int, int], dim: tuple[int, int], theta: tuple[int, int], quaternion: tuple[bool, bool],
               nq: int, task: bool = False, law_fields: tuple[tuple[str, int], ...] = ()) -> RowLayout:
    """The row for arms of n joints and task dimension dim, laws logging theta parameters, nq positions;
    ``task``: a task-space law's block (TASK_ROW_FIELDS) after the others; ``law_fields``: the law's own
    ("group.name", width), last (the energy book: BOOK_ROW_FIELDS)."""
    fields: list[tuple[str, int]] = [("step", 1), ("t", 1)]
    for i, side in enumerate(("master", "slave")):
        fields += [(f"{side}.q", n[i]), (f"{side}.dq", n[i]), (f"{side}.tau", n[i]),
                   (f"{side}.theta_hat", theta[i]), (f"{side}.tip", dim[i])]
    fields += [("operator_force", dim[0]), ("tissue_force", dim[1]), ("sync_error", dim[1] if task else n[1]),
               ("height", 1),
               ("remote_tip", dim[0]), ("forward_age", 1), ("backward_age", 1), ("penetration", 1),
               ("in_contact", 1), ("active_force", 1), ("tissue_position", 3), ("tissue_quaternion", 4)]
    for i, side in enumerate(("master", "slave")):
        if quaternion[i]:
            fields.append((f"{side}.tip_quaternion", 4))
    if task:
        fields += [(f"task.{name}", width) for name, width in TASK_ROW_FIELDS]
    fields += list(law_fields)
    layout = RowLayout(n, dim, theta, quaternion, nq, task, tuple(law_fields))
    at = 0
    for name, width in fields:
        layout.offsets[name] = at
        layout.widths[name] = width
        at += width
    layout.offsets["qpos"] = at
    layout.widths["qpos"] = nq
    return layout
