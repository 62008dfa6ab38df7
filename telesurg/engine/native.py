"""The native engine: the built-in models compiled into one mjcb_control, their state in MjData.userdata.

:func:`callback` compiles (or loads from cache) the numba ``@cfunc`` of
telesurg.engine._callback; :class:`NativeRun` lays a scenario out in
``MjData.userdata`` (telesurg.engine.layout) and steps it with
``mj_step(m, d, nstep)``, which releases the GIL, draining the logged rows
between chunks. The callback holds no state of its own, so one installed
callback serves any number of MjData stepping on native threads
(telesurg.batch).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import os
import re
import time
from pathlib import Path

import mujoco
import numpy as np

from telesurg import __version__
from telesurg.engine import layout as L
from telesurg.engine.checks import REASONS
from telesurg.engine.components import Packs, pack
from telesurg.engine.mjdata import verify
from telesurg.model import Plant, initial_data, plant_for, warning_names

_CALLBACK = None
#: Seconds the last callback() call took to compile or load, and whether it compiled.
LAST_LOAD = {"seconds": 0.0, "compiled": False}

_KERNEL_PACKAGES = ("control", "network", "tissue", "motion", "operator", "engine")
_KERNEL_MODULES = ("kernel.py", "dynamics.py", "metrics.py")


def cache_key() -> str:
    """Versions and kernel sources the compiled callback depends on (a cached function bakes in both)."""
    import numba

    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256(f"{mujoco.__version__}|{numba.__version__}|{__version__}".encode())
    files = [root / f for f in _KERNEL_MODULES] + sorted(
        f for p in _KERNEL_PACKAGES for f in (root / p).glob("*.py"))
    for f in files:
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


def packaged_cache_dir() -> Path:
    """The cache compiled when the package was built (setup.py), for exactly these versions and sources."""
    return Path(__file__).resolve().parent / "_cache" / f"native-{cache_key()}"


def user_cache_dir() -> Path:
    """Where a run compiles the callback when no packaged cache fits: $NUMBA_CACHE_DIR or ~/.cache."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME") or "~/.cache"
    return Path(base).expanduser() / "telesurg" / f"native-{cache_key()}"


def cache_dir() -> Path:
    """$TELESURG_NATIVE_CACHE if set, else the packaged cache if it holds the callback, else the user's."""
    if os.environ.get("TELESURG_NATIVE_CACHE"):
        return Path(os.environ["TELESURG_NATIVE_CACHE"]) / f"native-{cache_key()}"
    packaged = packaged_cache_dir()
    return packaged if any(packaged.glob("*.nbi")) else user_cache_dir()


_LOCATOR_TARGET: list[Path] = []


def _locator_class():
    """A numba cache locator that keeps telesurg's callback in one folder, wherever the package lies.

    numba's own locators key the folder by the source file's absolute path, so
    a cache compiled in the build directory would never be found after
    install; this one uses the folder given by :func:`cache_dir` (keyed by
    versions and source content instead). Registered through numba's public
    ``NUMBA_CACHE_LOCATOR_CLASSES`` setting while the callback is decorated.
    """
    from numba.core.caching import _CacheLocator, _SourceFileBackedLocatorMixin

    class Locator(_SourceFileBackedLocatorMixin, _CacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(_LOCATOR_TARGET[-1])

        def get_cache_path(self):
            return self._cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            if not _LOCATOR_TARGET:
                return None
            return super().from_function(py_func, py_file)

    return Locator


TelesurgLocator = None  # numba imports it by name (NUMBA_CACHE_LOCATOR_CLASSES)


@contextlib.contextmanager
def _numba_cache_at(path: Path):
    global TelesurgLocator
    import numba

    path.mkdir(parents=True, exist_ok=True)
    TelesurgLocator = TelesurgLocator or _locator_class()
    previous = numba.config.CACHE_LOCATOR_CLASSES
    numba.config.CACHE_LOCATOR_CLASSES = f"{__name__}.TelesurgLocator"
    _LOCATOR_TARGET.append(path)
    try:
        yield
    finally:
        _LOCATOR_TARGET.pop()
        numba.config.CACHE_LOCATOR_CLASSES = previous


def callback():
    """The native mjcb_control as a ctypes function pointer (compiled once per process, cached on disk)."""
    global _CALLBACK
    if _CALLBACK is None:
        start = time.perf_counter()
        target = cache_dir()
        fresh = not any(target.glob("*.nbi"))
        try:
            with _numba_cache_at(target):
                from telesurg.engine import _callback
        except Exception as exc:  # numba's TypingError and kin: pages long, the kernel's file deep inside
            raise NativeCompileError(compile_error_line(exc)) from exc
        _CALLBACK = _callback.control.ctypes
        LAST_LOAD.update(seconds=time.perf_counter() - start, compiled=fresh, where=str(target))
    return _CALLBACK


class NativeCompileError(RuntimeError):
    """numba could not compile the native callback (a kernel outside the form telesurg/kernel.py states)."""


def compile_error_line(exc: BaseException) -> str:
    """One line for a failed compile: numba's first line and the innermost telesurg source it names."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    # numba nests one "Failed in nopython mode pipeline" per inlined call; the innermost says what failed
    failed = [i for i, line in enumerate(lines) if "Failed in nopython mode pipeline" in line]
    cause = lines[failed[-1] + 1] if failed and failed[-1] + 1 < len(lines) else (lines or [""])[0]
    places = re.findall(r'File "([^"]+)", line (\d+)', str(exc))  # innermost first
    where = f" at {places[0][0]}:{places[0][1]}" if places else ""
    return (f"the native engine did not compile ({type(exc).__name__}: {cause[:200]}){where}; every kernel must "
            "keep the form telesurg/kernel.py states; simulation.engine = \"python\" runs the same kernels as "
            "plain Python")


def compile_into(target: Path) -> None:
    """Compile the callback into ``target`` (setup.py calls this at build time, in a fresh process)."""
    with _numba_cache_at(target):
        from telesurg.engine import _callback  # noqa: F401


class Memory:
    """Builds the userdata image block by block, as float64 arrays (a channel's per-packet draws can
    be millions of doubles: never Python floats)."""

    def __init__(self) -> None:
        self.blocks: list[np.ndarray] = [np.zeros(L.HEADER)]
        self.size = L.HEADER

    def block(self, values) -> int:
        at = self.size
        array = np.asarray(values, dtype=np.float64).ravel()
        self.blocks.append(array)
        self.size += array.size
        return at

    def reserve(self, n: int) -> int:
        return self.block(np.zeros(n))

    def image(self, size: int) -> np.ndarray:
        """Every block in one array of ``size`` doubles (zero-padded)."""
        out = np.zeros(max(size, self.size))
        np.concatenate(self.blocks, out=out[:self.size])
        return out


def _layout(scenario, packs: Packs, row_capacity: int, event_capacity: int, nq: int, quantum: int = 1
            ) -> tuple[np.ndarray, dict]:
    """The userdata image (model ids left to :meth:`NativeRun._fill_ids`) and the block offsets.

    The image's length is rounded up to a multiple of ``quantum``.
    """
    from telesurg.network import channel

    mem = Memory()
    at = {}
    forward, backward = packs.forward, packs.backward
    at["p_master"] = mem.block(packs.master.params)
    at["p_slave"] = mem.block(packs.slave.params)
    p_forward, p_backward = list(forward.params), list(backward.params)
    at["p_forward"] = mem.reserve(len(p_forward))
    at["p_backward"] = mem.reserve(len(p_backward))
    at["p_tissue"] = mem.block(packs.tissue.params)
    at["p_motion"] = mem.block(packs.motion)
    at["p_operator"] = mem.block(packs.operator.params)
    p_forward[channel.DRAWS] = float(mem.block(forward.draws))
    p_backward[channel.DRAWS] = float(mem.block(backward.draws))
    state = mem.size
    at["s_master"] = mem.block(packs.master.state)
    at["s_slave"] = mem.block(packs.slave.state)
    at["s_forward"] = mem.block(forward.state)
    at["s_backward"] = mem.block(backward.state)
    at["s_tissue"] = mem.block(packs.tissue.state)
    at["s_operator"] = mem.block(packs.operator.state)
    at["accumulators"] = mem.block(packs.accumulators)
    size = mem.size - state
    image = mem.reserve(size)
    width = L.row_width(nq)
    rows = mem.reserve(row_capacity * width)
    events = mem.reserve(event_capacity * L.EVENT_WIDTH)
    h = mem.image(-(-mem.size // quantum) * quantum)
    h[at["p_forward"]:at["p_forward"] + len(p_forward)] = p_forward
    h[at["p_backward"]:at["p_backward"] + len(p_backward)] = p_backward
    h[image:image + size] = h[state:state + size]
    sim = scenario.simulation
    header = {
        L.H_MAGIC: L.MAGIC, L.H_SIZE: h.size, L.H_CALLS_PER_STEP: 4.0 if sim.integrator == "rk4" else 1.0,
        L.H_LAST_STEP: scenario.steps, L.H_DT: sim.timestep, L.H_LOG_EVERY: scenario.log_every,
        L.H_SAMPLE_EVERY: scenario.sample_every, L.H_ROW_CAP: row_capacity, L.H_ROWS: rows,
        L.H_ROW_WIDTH: width, L.H_EVENT_CAP: event_capacity, L.H_EVENTS: events, L.H_LAW: packs.law_code,
        L.H_WAVE: float(packs.wave), L.H_UNILATERAL: float(packs.unilateral), L.H_MOTION: packs.motion_code,
        L.H_P_MASTER: at["p_master"], L.H_S_MASTER: at["s_master"], L.H_P_SLAVE: at["p_slave"],
        L.H_S_SLAVE: at["s_slave"], L.H_P_FORWARD: at["p_forward"], L.H_S_FORWARD: at["s_forward"],
        L.H_P_BACKWARD: at["p_backward"], L.H_S_BACKWARD: at["s_backward"], L.H_P_TISSUE: at["p_tissue"],
        L.H_S_TISSUE: at["s_tissue"], L.H_P_MOTION: at["p_motion"], L.H_P_OPERATOR: at["p_operator"],
        L.H_S_OPERATOR: at["s_operator"], L.H_ACCUMULATORS: at["accumulators"],
        L.H_STATE: state, L.H_STATE_SIZE: size, L.H_IMAGE: image, L.H_NQ: nq,
    }
    for index, value in header.items():
        h[index] = float(value)
    return h, at


#: MjData.userdata sizes are rounded up to a multiple of this (doubles).
USERDATA_QUANTUM = 4096


class NativeRun:
    """One scenario on the native engine: its userdata, stepped in chunks of physics steps.

    The callback (:func:`callback`) must be installed as mjcb_control while it steps.
    """

    engine = "native"

    def __init__(self, scenario, *, row_capacity: int, event_capacity: int = 4096,
                 plant: Plant | None = None) -> None:
        self.scenario = scenario
        self.packs = pack(scenario)
        nq = 5  # both arms' two hinges and the tissue's slide (models/scene.xml), checked below
        # Rounded up, so scenarios that differ only in sizes (delays, say) share one compiled model.
        image, self.blocks = _layout(scenario, self.packs, row_capacity, event_capacity, nq, USERDATA_QUANTUM)
        size = image.size
        if plant is None or plant.model.nuserdata != size:
            plant = plant_for(scenario, size)
        self.plant = plant
        model = self.plant.model
        if model.nq != nq or model.nv != nq:
            raise RuntimeError(f"the native engine expects nq = nv = {nq}, the model has {model.nq}, {model.nv}")
        self.model = model
        self.data = initial_data(self.plant)
        self.image = image
        self._fill_ids()
        verify(model, self.data)
        self.U = self.data.userdata
        self.U[:] = self.image
        # The draws live in userdata now: the packs keep none (an hour of a random channel is 58 MB).
        self.packs = dataclasses.replace(self.packs, **{d: dataclasses.replace(getattr(self.packs, d),
                                                                               draws=np.zeros(0))
                                                        for d in ("forward", "backward")})
        self.width = int(self.image[L.H_ROW_WIDTH])
        self.rows_at = int(self.image[L.H_ROWS])
        self.events_at = int(self.image[L.H_EVENTS])
        del self.image  # from now on the userdata is the run's memory

    def _fill_ids(self) -> None:
        p, h = self.plant, self.image
        ids = {L.H_QM1: p.master.qpos[0], L.H_QM2: p.master.qpos[1], L.H_VM1: p.master.qvel[0],
               L.H_VM2: p.master.qvel[1], L.H_QS1: p.slave.qpos[0], L.H_QS2: p.slave.qpos[1],
               L.H_VS1: p.slave.qvel[0], L.H_VS2: p.slave.qvel[1], L.H_CM1: p.master.ctrl[0],
               L.H_CM2: p.master.ctrl[1], L.H_CS1: p.slave.ctrl[0], L.H_CS2: p.slave.ctrl[1],
               L.H_CT: p.tissue_ctrl, L.H_XFRC_M: 6 * p.master.tip_body, L.H_XFRC_S: 6 * p.slave.tip_body,
               L.H_XFRC_T: 6 * p.tissue_body, L.H_TISSUE_BODY: p.tissue_body, L.H_NU: self.model.nu,
               L.H_NBODY: self.model.nbody, L.H_L1M: p.master.lengths[0], L.H_L2M: p.master.lengths[1],
               L.H_L1S: p.slave.lengths[0], L.H_L2S: p.slave.lengths[1]}
        for index, value in ids.items():
            h[index] = float(value)

    # -- stepping ----------------------------------------------------------------------------
    @property
    def steps_done(self) -> int:
        """Physics steps integrated (the final sample at t = duration is not a step)."""
        return min(int(self.U[L.H_STEP]), self.scenario.steps)

    @property
    def running(self) -> bool:
        return self.U[L.H_STATUS] == L.RUNNING and self.U[L.H_MAGIC] == L.MAGIC

    def advance(self, steps: int) -> None:
        """Integrate up to ``steps`` physics steps (GIL released); stops early only by going inert."""
        mujoco.mj_step(self.model, self.data, steps)

    def final_sample(self) -> None:
        """Sample step n, the state at t = duration, without integrating it."""
        self.U[L.H_FINAL] = 1.0
        self.U[L.H_CALLS] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def drain(self) -> tuple[list[list[float]], list[tuple[float, bool]]]:
        """The rows (a float64 block) and contact events written since the last drain (then forgotten)."""
        U = self.U
        n, e = int(U[L.H_ROW_COUNT]), int(U[L.H_EVENT_COUNT])
        rows = U[self.rows_at:self.rows_at + n * self.width].reshape(n, self.width).copy() if n else []
        events = [(t, kind != 0.0) for t, kind in
                  U[self.events_at:self.events_at + 2 * e].reshape(e, 2).tolist()] if e else []
        U[L.H_ROW_COUNT] = 0.0
        U[L.H_EVENT_COUNT] = 0.0
        return rows, events

    def divergence(self) -> tuple[float, str] | None:
        """(sim time, reason) if the run diverged."""
        U = self.U
        if U[L.H_MAGIC] != L.MAGIC:
            return self.steps_done * self.scenario.simulation.timestep, "its userdata was reset mid-run"
        if U[L.H_STATUS] != L.DIVERGED:
            if int(self.data.warning.number.sum()) and self.running:
                # A warning MuJoCo raised after the last sample (it may also have reset the data).
                return self.steps_done * self.scenario.simulation.timestep, \
                    "MuJoCo warning " + ", ".join(warning_names(self.data))
            return None
        reason = REASONS[int(U[L.H_REASON])]
        if int(U[L.H_REASON]) == L.REASON_WARNING:
            reason += " " + ", ".join(warning_names(self.data))
        return float(U[L.H_DIVERGED_T]), reason

    def accumulators(self) -> np.ndarray:
        at = self.blocks["accumulators"]
        return self.U[at:at + len(self.packs.accumulators)].copy()

    def channel_states(self) -> tuple[np.ndarray, np.ndarray]:
        f, b = self.blocks["s_forward"], self.blocks["s_backward"]
        return (self.U[f:f + len(self.packs.forward.state)].copy(),
                self.U[b:b + len(self.packs.backward.state)].copy())
