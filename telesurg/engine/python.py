"""The python engine: the same step composer (telesurg.engine.step), run as Python, with a user's components.

:class:`ClosedLoop` is a Python ``mjcb_control``: it calls
:func:`telesurg.engine.step.control_call` -- the function the native engine
compiles -- as ordinary Python over a list holding the run's buffer, so the
two engines run one composer in one order and their logs agree bit for bit.
Where the scenario names a component of the user's own
(``controller.law = "package.module:Class"``; docs/tutorials/own-law.md), the composer hands that stage
to :meth:`ClosedLoop.user_stage` (telesurg.engine.hooks), which calls the component with tuples of the run's
values and writes its result back; the rest are the built-in kernels.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import signal
import threading

import mujoco
import numpy as np

from telesurg import layout as L
from telesurg.config import shown
from telesurg.control import LAWS, task
from telesurg.engine import hooks
from telesurg.engine.components import Buffer, fill, lay_out, pack, side_context, without_draws
from telesurg.engine.run import BufferRun
from telesurg.engine.step import control_call
from telesurg.model import Plant, initial_data, plant_for
from telesurg.network import channel
from telesurg.scenario import COMPONENT_METHODS, import_component
from telesurg.tissue import contact


class Diverged(RuntimeError):
    """The run left its documented bounds; ``t`` is the sim time it was caught at."""

    def __init__(self, t: float, reason: str) -> None:
        super().__init__(f"run diverged at t = {t:.3f} s: {reason}")
        self.t = t
        self.reason = reason


class ComponentContext:
    """What a user's own component is constructed with: ``Class(params, context)``.

    docs/tutorials/own-law.md. The component's own parameters come as ``params`` (its kind's
    ``custom`` table, ``[controller.custom]`` say, as a dict); this is the rest of what it may know.

    Parameters
    ----------
    scenario : telesurg.scenario.Scenario
        The run's scenario (``context.scenario``).
    role : str
        Which component it is: "master" or "slave" (a controller), "forward" or "backward" (a
        channel direction), "tissue" or "operator" (``context.role``).

    Attributes
    ----------
    timestep : float
        The physics step dt, s.
    side : telesurg.control.base.SideContext or None
        A controller's side (its arm, gravity, delays); None for the other roles.
    """

    def __init__(self, scenario, role: str) -> None:
        self.scenario = scenario
        self.role = role  # "master"/"slave" (controllers), "forward"/"backward" (channels), "tissue", "operator"
        self.timestep = scenario.simulation.timestep
        self.side = side_context(scenario, role) if role in ("master", "slave") else None


class ComponentError(RuntimeError):
    """A user's component failed: the message names its key, its class and the method."""


#: Set by :func:`signals_watched`'s handlers when SIGINT or SIGTERM came during a python-engine run: a
#: KeyboardInterrupt caught in a component's frame is then the signal handler's, not the component's own.
_SIGNALLED = [False]


@contextlib.contextmanager
def signals_watched():
    """Note in ``_SIGNALLED`` each SIGINT and SIGTERM, then hand it to the handler that was installed.

    A signal's handler raises its KeyboardInterrupt in whatever frame runs, a user's component's
    included; a KeyboardInterrupt the component raises itself is the component's failure. Only the
    main thread gets signals (elsewhere nothing is watched: every KeyboardInterrupt is the component's).
    A handler the process installs meanwhile (a first signal ignoring the next ones) is left in place.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _SIGNALLED[0] = False
    installed = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        handler = signal.getsignal(signum)
        if callable(handler):
            def watch(number, frame, handler=handler):
                _SIGNALLED[0] = True
                return handler(number, frame)

            installed[signum] = (handler, watch)
            signal.signal(signum, watch)
    try:
        yield
    finally:
        for signum, (handler, watch) in installed.items():
            if signal.getsignal(signum) is watch:
                signal.signal(signum, handler)


def _component_raised(exc: BaseException) -> bool:
    """Whether ``exc``, caught around a user's code, is the component's failure (not a signal's stop)."""
    return not (isinstance(exc, KeyboardInterrupt) and (_SIGNALLED[0] or hasattr(exc, "signal_name")))


def _detail(exc: BaseException) -> str:
    """``Type: message`` of an exception, on one line."""
    try:
        text = str(exc)
    except Exception:
        text = ""
    if not text:
        return type(exc).__name__
    return f"{type(exc).__name__}: {text if text.isprintable() and len(text) <= 200 else shown(text)}"


def _shown(value) -> str:
    try:
        return shown(value)
    except Exception:  # a repr raising SystemExit, say
        return f"<{type(value).__name__}>"


#: What a float returned by a component may not be (str("12") would give two floats).
_NOT_NUMBERS = (str, bytes, bytearray, bool, np.bool_)


def _floats(values) -> tuple[float, ...] | None:
    """``values`` as floats, or None when one is not a real number."""
    out = []
    for v in values:
        if isinstance(v, _NOT_NUMBERS):
            return None
        try:
            out.append(float(v))
        except (TypeError, ValueError, OverflowError):
            return None
    return tuple(out)


def _wanted(size: tuple[int, int]) -> str:
    return ("two floats" if size[0] == size[1] == 2 else f"{size[0]} floats" if size[0] == size[1]
            else f"at most {size[1]} floats")


class NamedComponent:
    """A user's component with its errors named (which key, which class, which method), since a bare
    "TypeError: 'float' object is not iterable" from inside the loop names none of them. Attributes
    (``theta_hat``, ``surface_height``, ...) pass through; each call of a method the loop uses looks
    the method up afresh (a component may replace its own) and checks the result: its size and that
    each entry is a real number (``sizes``: method -> (fewest, most) floats, "float" for one number,
    or ("held", width) for a network's ``(sample, send_step)`` or None). Whatever the component raises,
    a BaseException included, becomes a :class:`ComponentError`; only a signal's KeyboardInterrupt
    passes (:func:`signals_watched`)."""

    def __init__(self, key: str, path: str, component, sizes: dict | None = None) -> None:
        self._key, self._path, self._component = key, path, component
        self._sizes = sizes or {}

    def _where(self, name: str) -> str:
        return f"{self._key} = {shown(self._path)}: {type(self._component).__name__}.{name}"

    def __getattr__(self, name: str):
        if name in ("_key", "_path", "_component", "_sizes"):  # not set yet (copy, pickle): no recursion
            raise AttributeError(name)
        try:
            value = getattr(self._component, name)
        except AttributeError:
            raise
        except BaseException as exc:  # a property that raises
            if not _component_raised(exc):
                raise
            raise ComponentError(f"{self._where(name)} raised {_detail(exc)}") from exc
        if name not in COMPONENT_METHODS[self._key] and name != "surface_height" or not callable(value):
            return value
        return functools.partial(self._call, name)

    def _call(self, name: str, *args):
        where = self._where(name)
        size = self._sizes.get(name)
        try:
            result = getattr(self._component, name)(*args)
            if size is None:
                return result
            if size == "float" or isinstance(size, tuple) and size[0] == "held":
                checked = self._checked(name, size, result, args)
            else:  # any iterable of numbers, as before: tuples, lists, arrays, generators
                values = None if isinstance(result, (str, bytes, bytearray, dict)) else _iterated(result)
                values = None if values is None else _floats(values)
                checked = values if values is not None and size[0] <= len(values) <= size[1] else None
                if checked is None:
                    raise ComponentError(f"{where} returned {_shown(result)}; expected {_wanted(size)}")
        except ComponentError:
            raise
        except BaseException as exc:
            if not _component_raised(exc):
                raise
            raise ComponentError(f"{where} raised {_detail(exc)}") from exc
        return checked

    def _checked(self, name: str, size, result, args):
        where = self._where(name)
        if size == "float":
            value = _floats((result,))
            if value is None:
                raise ComponentError(f"{where} returned {_shown(result)}; expected a float")
            return value[0]
        width, k = size[1], args[0]
        if result is None:
            return None
        wanted = (f"(sample, send_step) or None, sample {width} floats and send_step an integer step "
                  f"0 <= send_step <= {k} (the current step)")
        pair = _iterated(result) if isinstance(result, (tuple, list)) else None
        if pair is None or len(pair) != 2:
            raise ComponentError(f"{where} returned {_shown(result)}; expected {wanted}")
        sample, send_step = pair
        values = None if isinstance(sample, (str, bytes, bytearray, dict)) else _iterated(sample)
        values = None if values is None else _floats(values)
        if values is None or len(values) != width:
            raise ComponentError(f"{where} returned the sample {_shown(sample)}; expected {wanted}")
        step = _floats((send_step,))
        if step is None or not step[0].is_integer() or not 0 <= step[0] <= k:
            raise ComponentError(f"{where} returned send_step {_shown(send_step)} at step {k}; expected {wanted}")
        return values, step[0]


def _iterated(result) -> tuple | None:
    """tuple(result), or None when it is not iterable (what it raises while iterating escapes)."""
    try:
        iter(result)
    except TypeError:
        return None
    return tuple(result)


class _Unbuilt:
    """In place of a user's component whose constructor failed (the run fails at its first step)."""


def _construct(scenario, key: str, path: str, params, role: str, sizes=None):
    cls = import_component(key, path)
    try:
        with signals_watched():
            component = cls(dict(params), ComponentContext(scenario, role))
    except BaseException as exc:
        if not _component_raised(exc):
            raise
        raise ComponentError(f"{key} = {shown(path)}: {cls.__name__}(params, context) raised "
                             f"{_detail(exc)} (docs/tutorials/own-law.md)") from exc
    return NamedComponent(key, path, component, sizes)


def _theta_hat(law, count: int | None = None) -> tuple[float, ...]:
    """A user's law's theta_hat as floats; () when it has none (a user's may be any sequence).

    ``count``: the number of floats it had when the run started, which it must keep (the composer logs
    that many); ComponentError when it is not a sequence of real numbers, or changed its length.
    """
    theta = getattr(law, "theta_hat", None)  # a property raising: ComponentError (NamedComponent)
    if theta is None:
        values = ()
    else:
        try:
            values = None if isinstance(theta, (str, bytes, bytearray, dict)) else _iterated(theta)
        except BaseException as exc:
            if not _component_raised(exc):
                raise
            raise ComponentError(f"{law._where('theta_hat')} raised {_detail(exc)}") from exc
        values = None if values is None else _floats(values)
    if values is None or count is not None and len(values) != count:
        wanted = "a sequence of floats, or None" if count is None else (
            f"{count} floats, as when the run started" if count else "None, as when the run started")
        raise ComponentError(f"{law._where('theta_hat')} is {_shown(theta)}; expected {wanted}")
    return values


class BuiltinLaw:
    """A built-in law on one side, seen from Python: its current theta_hat (the adaptive law's)."""

    def __init__(self, loop: ClosedLoop, side: int) -> None:
        self._loop, self._side = loop, side

    @property
    def theta_hat(self) -> tuple[float, ...] | None:
        """The side's theta_hat as the composer keeps it, or None for a law that logs none."""
        U, port = self._loop.U, self._loop.ports[self._side]
        count = int(U[port + L.SIDE_NTHETA])
        if not count:
            return None
        state = int(U[port + L.SIDE_LAW_S])
        return tuple(U[state:state + count])


class ClosedLoop:
    """The bilateral tele-surgery loop as a Python mjcb_control (see the module docstring)."""

    def __init__(self, plant: Plant, scenario, *, row_capacity: int = 4096, event_capacity: int = 4096,
                 operator=None) -> None:
        self.plant = plant
        self.scenario = scenario
        c, t, o, ch = scenario.controller, scenario.tissue, scenario.operator, scenario.channel
        probe = pack(scenario, theta_counts=None if c.law in LAWS else (0, 0))
        arms = probe.arms
        n, dims = arms[0].n, (arms[0].dim, arms[1].dim)
        width = probe.payload
        self.components: dict[tuple[int, int], object] = {}
        self.master = self.slave = None
        # A constructor that fails fails the run at its first step, so that the run's log and
        # summary.json say so (the run's other components are then not constructed).
        unbuilt: list[ComponentError] = []

        def _custom(scenario, key, path, params, role, sizes=None):
            if not unbuilt:
                try:
                    return _construct(scenario, key, path, params, role, sizes)
                except ComponentError as exc:
                    unbuilt.append(exc)
            return NamedComponent(key, path, _Unbuilt(), sizes)

        if c.law not in LAWS:
            sizes = {"torque": (n, n), "message": (0, 2 * n)}
            self.master = _custom(scenario, "controller.law", c.law, c.custom, "master", sizes)
            self.slave = _custom(scenario, "controller.law", c.law, c.custom, "slave", sizes)
            try:
                theta = (len(_theta_hat(self.master)), len(_theta_hat(self.slave)))
            except ComponentError as exc:
                unbuilt.append(exc)
                theta = (0, 0)
            self._theta_counts = theta
        else:
            theta = None
        if probe.forward is None:
            held = {"receive": ("held", width), "send": ("held", width)}
            self.forward = _custom(scenario, "channel.model", ch.model, ch.custom, "forward", held)
            self.backward = _custom(scenario, "channel.model", ch.model, ch.custom, "backward", held)
        self.tissue = (None if probe.tissue is not None else
                       _custom(scenario, "tissue.model", t.model, t.custom, "tissue",
                               {"force": (dims[1], dims[1]), "surface_height": "float"}))
        self.operator = (None if probe.operator is not None else
                         _custom(scenario, "operator.model", o.model, o.custom, "operator",
                                 {"force": (dims[0], dims[0])}))
        packs = pack(scenario, theta_counts=theta) if theta is not None else probe
        if operator is not None:  # a person's commands (telesurg.teleop) in place of the scenario's operator
            self.operator = operator
            packs = dataclasses.replace(packs, operator=None)
        buffer = lay_out(scenario, packs, row_capacity, event_capacity)
        fill(buffer, plant)
        self.packs = without_draws(packs)
        self.buffer = Buffer(np.zeros(0), buffer.at, buffer.row)
        self.U: list[float] = buffer.image.tolist()
        self.ports = (buffer.at["side_master"], buffer.at["side_slave"])
        if self.master is None:
            self.master, self.slave = BuiltinLaw(self, 0), BuiltinLaw(self, 1)
        else:  # a user's law's theta_hat(0), where the composer logs theta_hat(k) from
            for side, law in enumerate((self.master, self.slave)):
                self._mirror_theta(side, law)
        self.width = width
        self.unilateral = packs.unilateral and packs.tissue is not None
        self.calls = 0  # mjcb_control invocations (RK4: several per step)
        self.error: BaseException | None = unbuilt[0] if unbuilt else None
        self._armed = False
        self._initial: dict[int, list[float]] = {}
        self._bound_to: mujoco.MjData | None = None
        hooks.OWNERS[id(self.U)] = self

    # -- stepping -------------------------------------------------------------------------------
    @property
    def step_index(self) -> int:
        """Steps sampled so far."""
        return int(self.U[L.H_STEP])

    def step(self, model: mujoco.MjModel, data: mujoco.MjData, _mj_step=mujoco.mj_step) -> None:
        """One physics step with this loop sampling once at its start."""
        self._raise()  # a component that could not be constructed
        self._armed = True
        _mj_step(model, data)
        if self._armed:
            self._armed = False
            raise RuntimeError("mj_step ran without calling mjcb_control: is the loop installed?")
        self._raise()

    def sample_final(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Sample step n, the state at t = duration, without integrating it (mj_forward)."""
        self._raise()
        self.U[L.H_FINAL] = 1.0
        self.U[L.H_CALLS] = 0.0
        self._armed = True
        mujoco.mj_forward(model, data)
        if self._armed:
            self._armed = False
            raise RuntimeError("mj_forward ran without calling mjcb_control: is the loop installed?")
        self._raise()

    def _raise(self) -> None:
        if self.error is not None:
            error, self.error = self.error, None
            raise error

    def close(self) -> None:
        """Forget the loop in telesurg.engine.hooks (the composer's calls no longer reach it)."""
        hooks.OWNERS.pop(id(self.U), None)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.calls += 1
        self._armed = False
        if self.error is not None:
            return
        if data is not self._bound_to:
            self._bind(data)
        try:
            control_call(self.U, data.time, self._qpos, self._qvel, self._ctrl, self._xfrc, self._xpos,
                         self._xquat, self._xmat, self._xaxis, self._xanchor, self._site_xpos, self._site_xmat,
                         self._qM, 1 if self._warnings.any() else 0)
        except BaseException as exc:  # re-raised by step(): exceptions must not cross C
            self.error = exc
            self.U[L.H_STATUS] = L.FAILED

    def _bind(self, data: mujoco.MjData) -> None:
        self._bound_to = data
        flat = lambda a: memoryview(a.reshape(-1))  # noqa: E731
        self._qpos, self._qvel, self._ctrl = flat(data.qpos), flat(data.qvel), flat(data.ctrl)
        self._xfrc, self._xpos, self._xquat = flat(data.xfrc_applied), flat(data.xpos), flat(data.xquat)
        self._xmat, self._xaxis, self._xanchor = flat(data.xmat), flat(data.xaxis), flat(data.xanchor)
        self._site_xpos, self._site_xmat = flat(data.site_xpos), flat(data.site_xmat)
        self._qM = flat(data.M)
        self._warnings = data.warning.number

    # -- a user's components ---------------------------------------------------------------------
    def _port(self, side: int, field: int) -> int:
        return int(self.U[self.ports[side] + field])

    def _vector(self, at: int, n: int) -> tuple[float, ...]:
        return tuple(self.U[at:at + n])

    def _write(self, at: int, values, n: int) -> None:
        values = [float(v) for v in values]
        values += [0.0] * (n - len(values))
        self.U[at:at + n] = values[:n]

    def _mirror_theta(self, side: int, law) -> None:
        theta = _theta_hat(law, self._theta_counts[side])
        if theta:
            self._write(self._port(side, L.SIDE_LAW_S), theta, len(theta))

    def user_stage(self, stage: int, role: int, k: int) -> None:
        """The composer's call for a user's component (telesurg.engine.hooks): inputs from U, outputs to U."""
        U = self.U
        t = k * U[L.H_DT]
        if stage == hooks.STAGE_OPERATOR:
            n = self._port(0, L.SIDE_DIM)
            force = self.operator.force(t, self._vector(self._port(0, L.SIDE_TIP), n),
                                        self._vector(self._port(0, L.SIDE_TIPV), n))
            self._write(int(U[L.H_R_FH]), force, n)
            clutch = getattr(self.operator, "clutch", None)
            if clutch is not None and U[L.H_TASK] != 0.0:  # a person's pedal (telesurg.teleop), MODELS.md 8
                U[self._port(0, L.SIDE_LAW_S) + task.S_LIVE_CLUTCH] = 1.0 if clutch else 0.0
        elif stage == hooks.STAGE_TISSUE:
            self._tissue(t, k)
        elif stage == hooks.STAGE_MESSAGE:
            law = self.master if role == 0 else self.slave
            n = self._port(role, L.SIDE_N)
            message = law.message(self._vector(self._port(role, L.SIDE_Q), n),
                                  self._vector(self._port(role, L.SIDE_DQ), n),
                                  self._vector(self._port(role, L.SIDE_HELD), self.width))
            self._write(self._port(role, L.SIDE_OUT), message, 2 * n)
        elif stage == hooks.STAGE_TORQUE:
            law = self.master if role == 0 else self.slave
            n = self._port(role, L.SIDE_N)
            torque = law.torque(self._vector(self._port(role, L.SIDE_Q), n),
                                self._vector(self._port(role, L.SIDE_DQ), n),
                                self._vector(self._port(role, L.SIDE_HELD), self.width))
            self._write(self._port(role, L.SIDE_TAU), torque, n)
            self._mirror_theta(role, law)
        else:
            self._channel(stage, role, k)

    def _tissue(self, t: float, k: int) -> None:
        U = self.U
        dim = self._port(1, L.SIDE_DIM)
        tip = self._vector(self._port(1, L.SIDE_TIP), dim)
        force = self.tissue.force(t, tip, self._vector(self._port(1, L.SIDE_TIPV), dim))
        self._write(int(U[L.H_R_FE]), force, dim)
        # what the drawn tissue follows: the component's surface height, else the tip's height
        height = self.tissue.surface_height(t) if hasattr(self.tissue, "surface_height") else tip[-1]
        st = int(U[L.H_S_TISSUE])
        if k == 0:
            U[st + contact.REST] = height  # a user's tissue is drawn about its first height
        U[st + contact.HEIGHT] = height
        active = getattr(self.tissue, "active", 0.0)
        if isinstance(self.tissue, NamedComponent):
            checked = _floats((active,))
            if checked is None:
                raise ComponentError(f"{self.tissue._where('active')} is {_shown(active)}; expected a float (N)")
            active = checked[0]
        U[int(U[L.H_R_ACTIVE])] = float(active)

    def _channel(self, stage: int, role: int, k: int) -> None:
        U = self.U
        direction = self.forward if role == 0 else self.backward
        state = int(U[L.H_S_FORWARD if role == 0 else L.H_S_BACKWARD])
        held = state + channel.HELD
        if stage == hooks.STAGE_RECEIVE:
            got = direction.receive(k)
        else:
            if k == 0:  # the t = 0 payload, what a receiver holds while nothing is
                self._initial[role] = U[held:held + self.width]
            sender = self._port(0 if role == 0 else 1, L.SIDE_OUT)
            got = direction.send(k, self._vector(sender, self.width))
        if got is None:  # nothing held: the t = 0 payload (zeros before it exists)
            self._write(held, self._initial.get(role, [0.0] * self.width), self.width)
            U[state + channel.HELD_STEP] = -1.0
            return
        sample, send_step = got
        self._write(held, sample, self.width)
        U[state + channel.HELD_STEP] = float(send_step)


class PythonRun(BufferRun):
    """One scenario on the python engine, with the native engine's interface (telesurg.engine.native)."""

    engine = "python"

    def __init__(self, scenario, *, plant: Plant | None = None, row_capacity: int = 4096, operator=None,
                 **_: object) -> None:
        plant = plant or plant_for(scenario)
        self.loop = ClosedLoop(plant, scenario, row_capacity=row_capacity, operator=operator)
        data = initial_data(plant)
        loop = self.loop
        super().__init__(scenario, loop.packs, plant, data, loop.U, _Image(loop.U, loop.buffer))

    def advance(self, steps: int) -> None:
        """Step up to ``steps`` physics steps, stopping early when the run stops or reaches its end."""
        step, model, data = self.loop.step, self.model, self.data
        with signals_watched():
            for _ in range(steps):
                if not self.running or self.steps_done >= self.scenario.steps:
                    return
                step(model, data)

    def final_sample(self) -> None:
        """Sample the state at t = duration (step n) without integrating it, if still running."""
        if self.running:
            with signals_watched():
                self.loop.sample_final(self.model, self.data)

    def close(self) -> None:
        """Release the loop (:meth:`ClosedLoop.close`)."""
        self.loop.close()


class _Image:
    """The python engine's list seen as a Buffer (BufferRun reads the header and the layout)."""

    def __init__(self, U: list[float], buffer: Buffer) -> None:
        self.image = U
        self.at = buffer.at
        self.row = buffer.row
