"""A scenario's components as numbers, laid out in one buffer: what both engines run on.

:func:`pack` is the one place a scenario becomes parameter and state lists
(MuJoCo-free but for the arms' files); :func:`lay_out` puts them, with the
arms read from the compiled model, into the buffer of telesurg.layout -- its
header, the two sides' ports, every block -- sized by the model and the
components, with no fixed slots. The native engine copies the buffer into
``MjData.userdata``; the python engine keeps it as a list.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from telesurg import layout as L
from telesurg import metrics, motion, operator
from telesurg.arms import chain
from telesurg.arms import kernels as arm_kernels
from telesurg.arms.binding import ArmBinding, bind
from telesurg.control import LAWS, TASK_LAWS, Packed, SideContext
from telesurg.control import task as task_space
from telesurg.network import channel
from telesurg.network.plan import DirectionPlan, plan_direction
from telesurg.tissue import TISSUES, contact

SIDES = ("master", "slave")


def bound_arms(scenario) -> tuple[ArmBinding, ArmBinding]:
    """Both sides' arms (telesurg.arms.binding), bound once for everything a run packs."""
    return bind(scenario, "master"), bind(scenario, "slave")


def side_context(scenario, side: str, arms: tuple[ArmBinding, ArmBinding] | None = None) -> SideContext:
    """What one side's law is packed from: its arm, gravity, the delays (``arms``: :func:`bound_arms`)."""
    arms = arms or bound_arms(scenario)
    arm, master = arms[SIDES.index(side)], arms[0]
    peer = arms[1 - SIDES.index(side)]
    o = scenario.operator
    rotation = tuple((row[0], *row[4:7]) for row in o.waypoints if len(row) == 7) if o.intent == "waypoints" else ()
    return SideContext(side, scenario.simulation.timestep, scenario.simulation.gravity, arm.l1, arm.l2,
                       arm.true_theta, arm.theta_hat0(scenario.controller), master.q0,
                       scenario.channel.forward_delay, scenario.channel.backward_delay, arm.name, arm.n,
                       (0.0,) * arm.n if arm.planar else tuple(arm.file.home),
                       () if arm.planar else tuple(arm.file.joint_names), scenario.teleop,
                       o.rotational_stiffness, o.rotational_damping, rotation,
                       () if peer.planar else tuple(peer.file.joint_names))


@dataclass(frozen=True)
class Packs:
    """Every built-in component of a scenario as numbers (:func:`pack`); a user's own component is None.

    The law's code and both sides' packs, each channel direction's plan, the tissue's contact and
    model, the motion, the operator and the metric accumulators, with what sizes the buffer: the
    sides' contexts and arms, the parameters each side logs, and the law's message width, energy
    book, logged fields and summary entries.
    """

    law_code: int  # -1: a user's own law
    wave: bool  # the receiver's t = 0 message is the zero wave
    master: Packed | None  # None: a user's own law
    slave: Packed | None
    forward: DirectionPlan | None  # None: a user's own channel
    backward: DirectionPlan | None
    tissue: Packed | None  # contact + model; None: a user's own tissue
    unilateral: bool
    spatial: bool  # the tissue is in space (an MJCF slave), else in planar2's plane
    motion_code: int
    motion: list[float]
    operator: Packed | None  # None: a user's own operator
    accumulators: list[float]
    sides: tuple[SideContext, SideContext]
    arms: tuple[ArmBinding, ArmBinding]
    theta: tuple[int, int]  # parameters each side's law logs
    task: bool = False  # a task-space law (MODELS.md 8)
    law_message: int | None = None  # the law's own message width (None: 2 n)
    book: bool = False  # the law keeps the energy book (MODELS.md 9.1)
    #: What the law logs beyond the common row: (field, width, side, state entry, description)
    law_fields: tuple[tuple[str, int, int, int, str], ...] = ()
    summary_state: tuple[int, ...] = ()  # the slave state entries summary.json reports (the law's SUMMARY_STATE)

    @property
    def payload(self) -> int:
        """The doubles in a channel packet: the message, the master's q and tip, and E_in with an energy book."""
        return L.payload_width(self.arms[0].n, self.arms[0].dim, self.task, self.law_message, self.book)

    @property
    def message(self) -> int:
        """The doubles in the law's message: 2 n, the law's own width, or the task-space port's."""
        return L.message_width(self.arms[0].n, self.task, self.law_message)


BOOK_DOCS = {
    "energy.master_in": "E_in at the master's port: energy the master side put in, J",
    "energy.master_out": "E_out at the master's port: energy the port gave the master side, J",
    "energy.slave_in": "E_in at the slave's port, J",
    "energy.slave_out": "E_out at the slave's port, J",
    "energy.master_dissipated": "what the law's damping or passivity controller removed at the master, J",
    "energy.slave_dissipated": "what it removed at the slave, J",
    "tank.master": "H_m, the master's energy tank, J",
    "tank.slave": "H_s, the slave's energy tank, J",
}


def law_fields(law, n: int, dim: int) -> tuple[tuple[str, int, int, int, str], ...]:
    """A built-in law's logged fields (MODELS.md 9.1): its energy book, its tank, then its own."""
    if law is None:
        return ()
    fields = []
    if getattr(law, "ENERGY_BOOK", False):
        fields += [(name, 1, side, entry, BOOK_DOCS[name]) for name, side, entry in L.BOOK_ROW_FIELDS]
    if getattr(law, "TANK", False):
        fields += [(name, 1, side, entry, BOOK_DOCS[name]) for name, side, entry in L.TANK_ROW_FIELDS]
    if hasattr(law, "log_fields"):
        fields += list(law.log_fields(n, dim))
    return tuple(fields)


def pack_tissue(scenario, planar: bool | None = None) -> Packed:
    """The contact's and model's parameters and initial state: in planar2's plane (``planar``; None:
    whether the slave is planar2), or in space."""
    t = scenario.tissue
    model = TISSUES[t.model]
    own = model.pack(t.model_config(), t, scenario.simulation.timestep)
    unilateral = t.contact == "unilateral"
    if bind(scenario, "slave").planar if planar is None else planar:
        params = [1.0 if unilateral else 0.0, t.surface_offset, float(model.CODE), float(len(own.state)),
                  *own.params]
        state = [0.0] * contact.AXES + list(own.state) * (1 if unilateral else 2)
        return Packed(params, state)
    normal = np.asarray(t.normal, dtype=float)
    normal = normal / np.linalg.norm(normal)
    params = [0.0] * contact.SPATIAL_PARAMS
    params[contact.S_MODE] = 1.0 if unilateral else 0.0
    params[contact.S_OFFSET] = t.surface_offset if unilateral else 0.0
    params[contact.S_MODEL] = float(model.CODE)
    params[contact.S_AXIS] = float(len(own.state))
    params[contact.S_GEOMETRY] = float(contact.DOME if t.surface == "dome" else contact.PLANE)
    params[contact.S_NX], params[contact.S_NY], params[contact.S_NZ] = normal.tolist()
    params[contact.S_RADIUS] = t.dome_radius
    params[contact.S_MU] = t.friction
    params[contact.S_VISCOUS] = t.viscous_friction
    params[contact.S_SMOOTHING] = t.friction_smoothing
    state = [0.0] * contact.SPATIAL_AXES + list(own.state) * (1 if unilateral else 3)
    return Packed([*params, *own.params], state)


def pack(scenario, theta_counts: tuple[int, int] | None = None, memo: dict | None = None) -> Packs:
    """Every built-in component of the scenario as numbers; a user's own is None.

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The validated scenario.
    theta_counts : tuple of int, optional
        The parameters a user's own law logs per side (its ``theta_hat``), which only the
        constructed component knows; default: the built-in law's ``theta_logged``.
    memo : dict, optional
        A dict kept from run to run (telesurg.engine.native.RunSlot): the channel's plans are
        reused while the run's ``[channel]`` and ``[simulation]`` are the very objects they were
        made from (a sweep's runs share the sections their keys do not touch).

    Returns
    -------
    Packs
        The scenario's components as parameter and state lists.
    """
    law_name = scenario.controller.law
    law = LAWS.get(law_name)
    arms = bound_arms(scenario)
    sides = tuple(side_context(scenario, side, arms) for side in SIDES)

    def side(context: SideContext) -> Packed | None:
        if law is None:
            return None
        config = getattr(scenario.controller, law_name) if law.Config is not None else scenario.controller
        return law.pack(config, context)

    if theta_counts is None:
        theta_counts = tuple(law.theta_logged(c) if law is not None else 0 for c in sides)
    builtin_channel = scenario.channel.model == "packets"
    minimum = law.MIN_DELAY_STEPS if law is not None else 0
    task = law_name in TASK_LAWS
    own_width = law.message_width(arms[0].n, arms[0].dim) if hasattr(law, "message_width") else None
    book = bool(getattr(law, "ENERGY_BOOK", False))
    width = L.payload_width(arms[0].n, arms[0].dim, task, own_width, book)
    t = scenario.tissue
    chosen_motion = motion.MOTIONS[t.motion]
    op = None
    if scenario.operator.model == "impedance":
        op = operator.pack(scenario.operator, scenario.simulation.timestep, arms[0].dim)
    return Packs(
        law_code=law.CODE if law is not None else -1,
        wave=bool(getattr(law, "ZERO_INITIAL_MESSAGE", False)),
        master=side(sides[0]),
        slave=side(sides[1]),
        forward=_plan(scenario, "forward", minimum, width, memo) if builtin_channel else None,
        backward=_plan(scenario, "backward", minimum, width, memo) if builtin_channel else None,
        tissue=pack_tissue(scenario, arms[1].planar) if t.model in TISSUES else None,
        unilateral=t.contact == "unilateral",
        spatial=not arms[1].planar,
        motion_code=chosen_motion.CODE,
        motion=chosen_motion.pack(t),
        operator=op,
        accumulators=metrics.initial_accumulators(scenario.metrics.force_limit, 3 if task else arms[1].n,
                                                  *theta_counts),
        sides=sides,
        arms=arms,
        theta=tuple(theta_counts),
        task=task,
        law_message=own_width,
        book=book,
        law_fields=law_fields(law, arms[0].n, arms[1].dim),
        summary_state=tuple(getattr(law, "SUMMARY_STATE", ())),
    )


def _plan(scenario, direction: str, minimum: int, width: int, memo: dict | None) -> DirectionPlan:
    """plan_direction, or the plan made from these very [channel] and [simulation] objects before."""
    if memo is None:
        return plan_direction(scenario, direction, minimum, width)
    channel_config, simulation = scenario.channel, scenario.simulation
    key = ("plan", direction, id(channel_config), id(simulation), minimum, width)
    hit = memo.get(key)
    if hit is not None and hit[0] is channel_config and hit[1] is simulation:
        return hit[2]
    if len(memo) > 64:
        memo.clear()
    plan = plan_direction(scenario, direction, minimum, width)
    memo[key] = (channel_config, simulation, plan)  # holding the objects keeps their ids from being reused
    return plan


class Memory:
    """Builds the buffer block by block, as float64 arrays (a channel's per-packet draws can be
    millions of doubles: never Python floats)."""

    def __init__(self, size: int = 0) -> None:
        self.blocks: list[np.ndarray] = [np.zeros(size)]
        self.size = size

    def block(self, values) -> int:
        """Append ``values`` as a float64 block; return its offset in the buffer."""
        at = self.size
        array = np.asarray(values, dtype=np.float64).ravel()
        self.blocks.append(array)
        self.size += array.size
        return at

    def reserve(self, n: int) -> int:
        """Append a block of n zeros; return its offset in the buffer."""
        return self.block(np.zeros(n))

    def image(self, size: int) -> np.ndarray:
        """Every block in one array of ``size`` doubles (zero-padded)."""
        out = np.zeros(max(size, self.size))
        np.concatenate(self.blocks, out=out[:self.size])
        return out


def arm_block_size(binding: ArmBinding) -> int:
    """The size of an arm's parameter block, known before the scene is compiled (from its file alone)."""
    from telesurg.arms.binding import file_structure

    structure = file_structure(binding.path)
    extra = 3 if binding.planar else 0
    return len(structure.pack(0.0, binding.dim, 0, [0.0] * extra))


def arm_block(plant, side: str) -> list[float]:
    """An arm's parameter block from the compiled scene (telesurg.arms.kernels reads it)."""
    ids = plant.arm(side)
    if ids.planar:
        l1, l2 = ids.lengths
        gravity = float(-plant.model.opt.gravity[2])
        return ids.structure.pack(arm_kernels.PLANAR2, 2, ids.tip_body, [l1, l2, gravity / ids.binding.l1])
    return ids.structure.pack(arm_kernels.CHAIN, 3, ids.tip_body, [])


@dataclass
class Buffer:
    """A run's buffer and where its blocks are (offsets into it)."""

    image: np.ndarray
    at: dict[str, int]
    row: L.RowLayout

    @property
    def size(self) -> int:
        """The buffer's length in doubles."""
        return int(self.image.size)


def lay_out(scenario, packs: Packs, row_capacity: int, event_capacity: int, quantum: int = 1) -> Buffer:
    """The buffer of a run, sized by the scenario's arms and components; arm blocks and model ids are
    left to :func:`fill` (they need the compiled model, whose userdata size this decides).

    The image's length is rounded up to a multiple of ``quantum``.
    """
    n_m, n_s = packs.arms[0].n, packs.arms[1].n
    dims = (packs.arms[0].dim, packs.arms[1].dim)
    nq = n_m + n_s + 1  # both arms' hinges and slides, then the tissue's slide (models/scene.xml)
    row = L.row_layout((n_m, n_s), dims, packs.theta, (not packs.arms[0].planar, not packs.arms[1].planar), nq,
                       packs.task, tuple((name, width) for name, width, *_ in packs.law_fields))
    mem = Memory(L.HEADER)
    at: dict[str, int] = {}
    at["side_master"] = mem.reserve(L.SIDE_FIELDS)
    at["side_slave"] = mem.reserve(L.SIDE_FIELDS)
    at["p_arm_master"] = mem.reserve(arm_block_size(packs.arms[0]))
    at["p_arm_slave"] = mem.reserve(arm_block_size(packs.arms[1]))
    # a user's law: no parameters; its state block mirrors its theta_hat (telesurg.engine.python)
    master = packs.master or Packed([], [0.0] * packs.theta[0])
    slave = packs.slave or Packed([], [0.0] * packs.theta[1])
    width = packs.payload
    user_channel = packs.forward is None
    forward = packs.forward or DirectionPlan(_user_channel_params(width), channel.initial_state(0, 0, width),
                                             np.zeros(0))
    backward = packs.backward or DirectionPlan(_user_channel_params(width), channel.initial_state(0, 0, width),
                                               np.zeros(0))
    spatial = packs.spatial
    tissue = packs.tissue or Packed([0.0] * (contact.SPATIAL_PARAMS if spatial else contact.MODEL_PARAMS),
                                    [0.0] * contact.AXES)
    op = packs.operator or Packed([], [])
    at["p_master"] = mem.block(master.params)
    at["p_slave"] = mem.block(slave.params)
    p_forward, p_backward = list(forward.params), list(backward.params)
    at["p_forward"] = mem.reserve(len(p_forward))
    at["p_backward"] = mem.reserve(len(p_backward))
    at["p_tissue"] = mem.block(tissue.params)
    at["p_motion"] = mem.block(packs.motion)
    at["p_operator"] = mem.block(op.params)
    p_forward[channel.DRAWS] = float(mem.block(forward.draws))
    p_backward[channel.DRAWS] = float(mem.block(backward.draws))
    at["log_map"] = mem.reserve(3 * len(packs.law_fields))
    state = mem.size
    at["s_master"] = mem.block(master.state)
    at["s_slave"] = mem.block(slave.state)
    at["s_forward"] = mem.block(forward.state)
    at["s_backward"] = mem.block(backward.state)
    at["s_tissue"] = mem.block(tissue.state)
    at["s_operator"] = mem.block(op.state)
    at["accumulators"] = mem.block(packs.accumulators)
    at["task_accumulators"] = mem.reserve(task_space.ACCUMULATORS if packs.task else 0)
    at["passivity_accumulators"] = mem.block(initial_passivity())
    at["row"] = mem.reserve(row.width)
    for i, side in enumerate(SIDES):
        arm = packs.arms[i]
        at[f"tipv_{side}"] = mem.reserve(arm.dim)
        at[f"force_{side}"] = mem.reserve(arm.dim)
        at[f"out_{side}"] = mem.reserve(width)
        at[f"scratch_{side}"] = mem.reserve(L.scratch_size(arm.n, len(packs.sides[i].true_theta)))
        at[f"work_{side}"] = mem.reserve(chain.workspace_size(arm.n))
        at[f"task_{side}"] = mem.reserve(task_space.workspace_size(arm.n) if packs.task else 0)
    size = mem.size - state
    image = mem.reserve(size)
    rows = mem.reserve(row_capacity * row.width)
    events = mem.reserve(event_capacity * L.EVENT_WIDTH)
    h = mem.image(-(-mem.size // quantum) * quantum)
    h[at["p_forward"]:at["p_forward"] + len(p_forward)] = p_forward
    h[at["p_backward"]:at["p_backward"] + len(p_backward)] = p_backward
    sim = scenario.simulation
    r = at["row"]
    o = row.offsets
    book_at = packs.message + n_m + dims[0]  # the sender's E_in in a payload (MODELS.md 9.1)
    header = {
        L.H_MAGIC: L.MAGIC, L.H_SIZE: h.size, L.H_CALLS_PER_STEP: 4.0 if sim.integrator == "rk4" else 1.0,
        L.H_LAST_STEP: scenario.steps, L.H_DT: sim.timestep, L.H_LOG_EVERY: scenario.log_every,
        L.H_SAMPLE_EVERY: scenario.sample_every, L.H_ROW_CAP: row_capacity, L.H_ROWS: rows,
        L.H_ROW_WIDTH: row.width, L.H_EVENT_CAP: event_capacity, L.H_EVENTS: events,
        L.H_STATE: state, L.H_STATE_SIZE: size, L.H_IMAGE: image,
        L.H_MASTER: at["side_master"], L.H_SLAVE: at["side_slave"], L.H_ROW: r, L.H_NQ: nq,
        L.H_WAVE: float(packs.wave), L.H_UNILATERAL: float(packs.unilateral and packs.tissue is not None),
        L.H_MOTION: packs.motion_code, L.H_USER_CHANNEL: float(user_channel),
        L.H_USER_TISSUE: float(packs.tissue is None), L.H_USER_OPERATOR: float(packs.operator is None),
        L.H_P_FORWARD: at["p_forward"], L.H_S_FORWARD: at["s_forward"], L.H_P_BACKWARD: at["p_backward"],
        L.H_S_BACKWARD: at["s_backward"], L.H_P_TISSUE: at["p_tissue"], L.H_S_TISSUE: at["s_tissue"],
        L.H_P_MOTION: at["p_motion"], L.H_P_OPERATOR: at["p_operator"], L.H_S_OPERATOR: at["s_operator"],
        L.H_ACCUMULATORS: at["accumulators"], L.H_TISSUE_AXIS: 1.0 if spatial else 0.0,
        L.H_R_FH: r + o["operator_force"], L.H_R_FE: r + o["tissue_force"], L.H_R_SYNC: r + o["sync_error"],
        L.H_R_HEIGHT: r + o["height"], L.H_R_REMOTE: r + o["remote_tip"], L.H_R_AGE_F: r + o["forward_age"],
        L.H_R_AGE_B: r + o["backward_age"], L.H_R_PENETRATION: r + o["penetration"],
        L.H_R_CONTACT: r + o["in_contact"], L.H_R_ACTIVE: r + o["active_force"],
        L.H_R_TISSUE_POS: r + o["tissue_position"], L.H_R_TISSUE_QUAT: r + o["tissue_quaternion"],
        L.H_R_QPOS: r + o["qpos"], L.H_PAYLOAD: width,
        L.H_TASK: float(packs.task), L.H_MESSAGE: packs.message,
        L.H_ZERO: task_space.ZERO_WAVE if packs.task else 2 * n_m,
        L.H_R_TASK: r + o["task.target"] if packs.task else -1.0, L.H_TASK_ACC: at["task_accumulators"],
        L.H_BOOK: book_at if packs.book else -1.0, L.H_LOG_MAP: at["log_map"],
        L.H_LOG_COUNT: len(packs.law_fields), L.H_PASSIVITY_ACC: at["passivity_accumulators"],
    }
    log_map = []
    for name, width, side, entry, _ in packs.law_fields:
        log_map += [r + o[name], at[f"s_{SIDES[side]}"] + entry, width]
    h[at["log_map"]:at["log_map"] + len(log_map)] = log_map
    for index, value in header.items():
        h[index] = float(value)
    for i, side in enumerate(SIDES):
        s = at[f"side_{side}"]
        fields = row.side(i)
        user_law = packs.law_code < 0
        held = at["s_backward" if side == "master" else "s_forward"] + channel.HELD
        port = {
            L.SIDE_ROLE: float(i), L.SIDE_N: packs.arms[i].n, L.SIDE_DIM: packs.arms[i].dim,
            L.SIDE_LAW: float(packs.law_code), L.SIDE_ARM: at[f"p_arm_{side}"], L.SIDE_WORK: at[f"work_{side}"],
            L.SIDE_LAW_P: at[f"p_{side}"], L.SIDE_LAW_S: at[f"s_{side}"], L.SIDE_Q: r + fields.q,
            L.SIDE_DQ: r + fields.dq, L.SIDE_TAU: r + fields.tau, L.SIDE_THETA: r + fields.theta,
            L.SIDE_NTHETA: packs.theta[i], L.SIDE_TIP: r + fields.tip,
            L.SIDE_QUAT: r + fields.quat if fields.quat >= 0 else -1.0, L.SIDE_TIPV: at[f"tipv_{side}"],
            L.SIDE_FORCE: at[f"force_{side}"], L.SIDE_OUT: at[f"out_{side}"], L.SIDE_HELD: held,
            L.SIDE_SCRATCH: at[f"scratch_{side}"], L.SIDE_USER: float(user_law),
            L.SIDE_TASK: at[f"task_{side}"] if packs.task else -1.0,
            L.SIDE_MEASURED: r + o["operator_force" if side == "master" else "tissue_force"],
            L.SIDE_BOOK: held + book_at if packs.book else -1.0,
        }
        for index, value in port.items():
            h[s + index] = float(value)
    return Buffer(h, at, row)


def initial_passivity() -> list[float]:
    """The passivity accumulators (telesurg.layout P_*): no violation yet (-inf), no transparency sample."""
    block = [0.0] * L.PASSIVITY_ACCUMULATORS
    block[L.P_VIOLATION_M] = block[L.P_VIOLATION_S] = -np.inf
    return block


def _user_channel_params(width: int) -> list[float]:
    params = [0.0] * channel.PARAMS
    params[channel.WIDTH] = float(width)
    return params


def fill(buffer: Buffer, plant) -> None:
    """Write what needs the compiled model: both arms' blocks, the tissue's ids; then the state image."""
    h, at = buffer.image, buffer.at
    for side in SIDES:
        block = arm_block(plant, side)
        start = at[f"p_arm_{side}"]
        size = (at["p_arm_slave"] if side == "master" else at["p_master"]) - start
        if len(block) != size:
            raise RuntimeError(f"the {side} arm's block has {len(block)} entries in the scene, {size} in its file")
        h[start:start + size] = block
    if h[L.H_TASK] != 0.0:
        for side in SIDES:
            fill_task_workspace(h, at[f"task_{side}"], plant, side)
    h[L.H_TISSUE_BODY] = float(plant.tissue_body)
    h[L.H_CT] = float(plant.tissue_ctrl)
    h[L.H_XFRC_T] = float(6 * plant.tissue_body)
    state, size, image = int(h[L.H_STATE]), int(h[L.H_STATE_SIZE]), int(h[L.H_IMAGE])
    h[image:image + size] = h[state:state + size]


def fill_task_workspace(h: np.ndarray, at: int, plant, side: str) -> None:
    """A task-space side's constants from the compiled scene: the rcm site and the shaft's slide joint,
    the tip chain's joints, and where each entry of its mass matrix sits in MuJoCo's ``mjData.M`` (the
    lower triangle in compressed rows: M_rowadr, M_rownnz, M_colind)."""
    model, s = plant.model, plant.arm(side).structure
    n = s.n
    on_chain = [0.0] * n
    j = s.tip_dof
    while j >= 0:
        on_chain[j] = 1.0
        j = s.parent[j]
    shaft = next((s.joint_ids[j] for j in range(n) if on_chain[j] and s.kinds[j] != chain.HINGE), -1)
    h[at + task_space.W_RCM] = float(s.rcm_site)
    h[at + task_space.W_SHAFT] = float(shaft if s.rcm_site >= 0 else -1)
    h[at + task_space.W_CHAIN:at + task_space.W_CHAIN + n] = on_chain
    index = np.full((n, n), -1.0)
    for a, dof_a in enumerate(s.dofs):
        for b, dof_b in enumerate(s.dofs):
            row, col = max(dof_a, dof_b), min(dof_a, dof_b)
            start = int(model.M_rowadr[row])
            columns = model.M_colind[start:start + int(model.M_rownnz[row])]
            hit = np.flatnonzero(columns == col)
            index[a, b] = float(start + hit[0]) if hit.size else -1.0
    m = at + task_space.W_CHAIN + 7 * n + n * n
    h[m:m + n * n] = index.ravel()


def without_draws(packs: Packs) -> Packs:
    """The packs once their draws live in the buffer (an hour of a random channel is 58 MB)."""
    return dataclasses.replace(packs, **{d: dataclasses.replace(getattr(packs, d), draws=np.zeros(0))
                                         for d in ("forward", "backward") if getattr(packs, d) is not None})


# -- repacking a buffer for the next run of a sweep ------------------------------------------------

#: Packs fields that only change the numbers in their blocks: (field, (params block, state block)).
#: Any other field differing (the law, the arms, the logged fields...) changes the layout itself.
_PATCHABLE = (("master", ("p_master", "s_master")), ("slave", ("p_slave", "s_slave")),
              ("tissue", ("p_tissue", "s_tissue")), ("operator", ("p_operator", "s_operator")))
_LAYOUT_FIELDS = tuple(f.name for f in dataclasses.fields(Packs)
                       if f.name not in {"master", "slave", "tissue", "operator", "forward", "backward",
                                         "motion", "accumulators", "arms", "sides"})


def _shape(packs: Packs) -> tuple:
    """What of the arms and the sides' contexts sizes the layout (the rest reaches it through the packs)."""
    return (tuple((a.name, str(a.path), a.n, a.dim) for a in packs.arms),
            tuple(len(c.true_theta) for c in packs.sides))


def repacked(previous: Buffer, before: Packs, after: Packs) -> Buffer | None:
    """The buffer ``after`` lays out, made from ``previous`` (laid out and filled from ``before``) by
    rewriting only the blocks whose numbers differ; None when the layout itself differs.

    Equal, bit for bit, to ``fill(lay_out(...))`` of ``after`` on the same plant, capacities and
    ``[simulation]`` (the caller checks those): tests/test_sweep_scale.py compares them over sweeps.
    """
    if before is None or _shape(before) != _shape(after) or any(
            getattr(before, f) != getattr(after, f) for f in _LAYOUT_FIELDS):
        return None
    at, h = previous.at, previous.image.copy()
    writes: list[tuple[str, list[float] | np.ndarray, int]] = []
    for name, (p_block, s_block) in _PATCHABLE:
        old, new = getattr(before, name), getattr(after, name)
        if (old is None) != (new is None):
            return None
        if new is None:
            continue
        if len(old.params) != len(new.params) or len(old.state) != len(new.state):
            return None
        writes += [(p_block, new.params, len(old.params)), (s_block, new.state, len(old.state))]
    for direction in ("forward", "backward"):
        old, new = getattr(before, direction), getattr(after, direction)
        if (old is None) != (new is None):
            return None
        if new is None:
            continue
        if len(old.params) != len(new.params) or len(old.state) != len(new.state) or \
                old.draws.size != new.draws.size:
            return None
        params = list(new.params)
        params[channel.DRAWS] = h[at[f"p_{direction}"] + channel.DRAWS]  # where its draws already lie
        draws_at = int(params[channel.DRAWS])
        h[draws_at:draws_at + new.draws.size] = new.draws
        writes += [(f"p_{direction}", params, len(params)), (f"s_{direction}", new.state, len(old.state))]
    if len(before.motion) != len(after.motion) or len(before.accumulators) != len(after.accumulators):
        return None
    writes += [("p_motion", after.motion, len(after.motion)),
               ("accumulators", after.accumulators, len(after.accumulators))]
    for block, values, size in writes:
        h[at[block]:at[block] + size] = values
    state, size, image = int(h[L.H_STATE]), int(h[L.H_STATE_SIZE]), int(h[L.H_IMAGE])
    h[image:image + size] = h[state:state + size]
    return Buffer(h, at, previous.row)
