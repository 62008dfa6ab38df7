"""The native engine: the built-in models compiled into one mjcb_control, their state in MjData.userdata.

:func:`callback` compiles (or loads from cache) the numba ``@cfunc`` of
telesurg.engine._callback; :class:`NativeRun` lays a scenario out in
``MjData.userdata`` (telesurg.layout) and steps it with
``mj_step(m, d, nstep)``, which releases the GIL, draining the logged rows
between chunks. The callback holds no state of its own, so one installed
callback serves any number of MjData stepping on native threads
(telesurg.batch).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import time
from pathlib import Path

import mujoco

from telesurg import layout as L
from telesurg._version import __version__
from telesurg.engine.components import fill, lay_out, pack, repacked, without_draws
from telesurg.engine.mjdata import verify
from telesurg.engine.run import BufferRun
from telesurg.model import Plant, initial_data, plant_for

_CALLBACK = None
#: Seconds the last callback() call took to compile or load, and whether it compiled.
LAST_LOAD = {"seconds": 0.0, "compiled": False}

_KERNEL_PACKAGES = ("control", "network", "tissue", "motion", "operator", "engine", "arms")
_KERNEL_MODULES = ("kernel.py", "dynamics.py", "metrics.py", "layout.py")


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


#: MjData.userdata sizes are rounded up to a multiple of this (doubles).
USERDATA_QUANTUM = 4096


class RunSlot:
    """One thread's MjData, kept from run to run of a sweep with the buffer it last held.

    A run on a slot resets the MjData it had (``mj_resetDataKeyframe``, then ``mj_forward``: what a
    new MjData gets) instead of allocating one, and repacks only the blocks whose numbers differ
    from the last run's (telesurg.engine.components.repacked); runs of another composition get their
    own MjData. A slot serves one thread at a time.
    """

    def __init__(self, keep: int = 4) -> None:
        self.keep = keep
        self._data: dict[int, tuple[Plant, mujoco.MjData]] = {}  # id(plant) -> (plant, its MjData)
        self._last = None  # (buffer, packs, capacities and [simulation]) of the last run
        self.memo: dict = {}  # what pack() may reuse (telesurg.engine.components.pack)
        self.repacked = self.laid_out = 0  # how each run's buffer was made

    def prepare(self, scenario, packs, row_capacity: int, event_capacity: int):
        """(plant, data at the scenario's start with empty userdata, buffer) for the next run."""
        sizes = (row_capacity, event_capacity, scenario.simulation)
        buffer, plant = None, None
        if self._last is not None and self._last[2] == sizes:
            buffer = repacked(self._last[0], self._last[1], packs)
        if buffer is not None:
            self.repacked += 1
            plant = plant_for(scenario, buffer.size)
            if plant is not self._last[3]:
                fill(buffer, plant)  # the same layout on another compiled scene: its arm blocks and ids
        else:
            self.laid_out += 1
            buffer = lay_out(scenario, packs, row_capacity, event_capacity, USERDATA_QUANTUM)
            plant = plant_for(scenario, buffer.size)
            fill(buffer, plant)
        held = self._data.pop(id(plant), None)
        if held is not None and held[0] is plant:
            data = held[1]
            mujoco.mj_resetDataKeyframe(plant.model, data, plant.model.key("home").id)
            mujoco.mj_forward(plant.model, data)
        else:
            data = initial_data(plant)
            verify(plant.model, data)
        self._data[id(plant)] = (plant, data)
        while len(self._data) > self.keep:
            self._data.pop(next(iter(self._data)))
        self._last = (buffer, packs, sizes, plant)
        return plant, data, buffer


class NativeRun(BufferRun):
    """One scenario on the native engine: its buffer in MjData.userdata, stepped in chunks of physics steps.

    The callback (:func:`callback`) must be installed as mjcb_control while it steps.
    """

    engine = "native"

    def __init__(self, scenario, *, row_capacity: int, event_capacity: int = 4096,
                 plant: Plant | None = None, slot: RunSlot | None = None) -> None:
        packs = pack(scenario, memo=slot.memo if slot is not None else None)
        if slot is not None:
            plant, data, buffer = slot.prepare(scenario, packs, row_capacity, event_capacity)
        else:
            # Rounded up, so scenarios that differ only in sizes (delays, say) share one compiled model.
            buffer = lay_out(scenario, packs, row_capacity, event_capacity, USERDATA_QUANTUM)
            if plant is None or plant.model.nuserdata != buffer.size:
                plant = plant_for(scenario, buffer.size)
            fill(buffer, plant)
            data = initial_data(plant)
            verify(plant.model, data)
        data.userdata[:] = buffer.image
        super().__init__(scenario, without_draws(packs), plant, data, data.userdata, buffer)

    def advance(self, steps: int) -> None:
        """Integrate up to ``steps`` physics steps (GIL released); stops early only by going inert."""
        mujoco.mj_step(self.model, self.data, steps)

    def final_sample(self) -> None:
        """Sample step n, the state at t = duration, without integrating it."""
        self.U[L.H_FINAL] = 1.0
        self.U[L.H_CALLS] = 0.0
        mujoco.mj_forward(self.model, self.data)
