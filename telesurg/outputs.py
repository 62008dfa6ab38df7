"""What every command does with its outputs, in one place.

- Validate an output path before any work starts (:func:`check_output_dir`,
  :func:`check_output_file`), raising :class:`OutputError` with one line; the
  CLI exits 2 on it. Checking creates nothing; :func:`make_output_dir` then
  creates the directory.
- Never leave a half-written file under its final name: :func:`atomic_path`
  hands out ``NAME.partial`` in the same directory, renames it onto NAME
  (``os.replace``) when the block succeeds and removes it when the block
  raises, a KeyboardInterrupt included.
- Remove stale artefacts an earlier command left in an output directory
  (:func:`remove_stale`): only names telesurg itself writes, never other files.
- Stop on SIGINT or SIGTERM by raising once (:func:`signals_raise`), so that
  ``finally`` blocks clean up; later signals are ignored while they do.
- Keep messages to one short line (:func:`short`, :func:`one_line`).
- Give every output folder one owner (:func:`output_lock`, :func:`hold_output_lock`): an exclusive
  ``flock`` on ``FOLDER/.telesurg.lock`` while a command writes there; a second process gets
  :class:`LockError` (exit 2).

This module imports neither mujoco nor OpenGL: ``render`` uses it before the
GL backend is chosen.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

PARTIAL_SUFFIX = ".partial"  # NAME.partial: a file being written, renamed onto NAME when complete
#: Artefacts derived from a run's log that a new run into the same directory makes stale.
RUN_DERIVED = ("video.mp4", "report", "run.recovered.mcap", "foxglove_layout.json", "foxglove_network_layout.json",
               "foxglove_tissue_layout.json", "foxglove_sweep_run_layout.json", "foxglove_operator_layout.json")
LOCK_NAME = ".telesurg.lock"  # FOLDER/.telesurg.lock: flock'ed by the process writing FOLDER, holds its pid
MESSAGE_LIMIT = 1000  # characters: the longest one-line message printed
VALUE_LIMIT = 80  # characters of a value quoted in a message


class OutputError(ValueError):
    """An output path that cannot be used; the message names the option and why (one line)."""


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _nearest_existing(path: Path) -> Path:
    """path itself, or its closest ancestor that exists (as seen by lstat: a dangling link counts)."""
    p = path.absolute()
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def _probe_writable(directory: Path, option: str, shown: Path) -> None:
    """Create and remove a temporary file in directory: the only check that holds for root and /proc."""
    try:
        fd, name = tempfile.mkstemp(prefix=".telesurg-probe-", dir=directory)
    except OSError as exc:
        raise OutputError(f"{option} {shown}: cannot write in {directory} ({_reason(exc)})") from None
    os.close(fd)
    os.unlink(name)


def check_output_dir(path: str | Path, option: str = "--out") -> Path:
    """The directory ``path``, if it is one or can be created and written; else OutputError.

    Creates nothing (a probe file is made and removed in the nearest existing
    directory on the way).
    """
    p = Path(path)
    try:
        existing = _nearest_existing(p)
        if existing == p.absolute():
            if not p.is_dir():
                raise OutputError(f"{option} {p}: exists and is not a directory")
            _probe_writable(p, option, p)
            return p
        if not existing.is_dir():
            raise OutputError(f"{option} {p}: cannot create it, {existing} is not a directory")
        _probe_writable(existing, option, p)
    except OSError as exc:  # ELOOP, ENAMETOOLONG, EACCES while looking
        raise OutputError(f"{option} {p}: cannot use it ({_reason(exc)})") from None
    return p


def make_output_dir(path: str | Path, option: str = "--out") -> Path:
    """Create the directory ``path`` (and its parents) after :func:`check_output_dir`."""
    p = check_output_dir(path, option)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{option} {p}: cannot create it ({_reason(exc)})") from None
    return p


def check_output_file(path: str | Path, option: str = "--out", suffixes: Iterable[str] = ()) -> Path:
    """A file path that can be written: not a directory, a suffix in ``suffixes`` (any if empty),
    its directory existing or creatable and writable. Creates nothing."""
    p = Path(path)
    allowed = tuple(s.lower() for s in suffixes)
    if p.name in ("", ".", "..") or p.is_dir():
        example = p / (f"video{allowed[0]}" if allowed else "file")
        raise OutputError(f"{option} {p}: is a directory; give a file name, e.g. {example}")
    if allowed and p.suffix.lower() not in allowed:
        raise OutputError(f"{option} {short_text(str(p))}: must end in {' or '.join(allowed)}"
                          + (f", not {short_text(p.suffix)}" if p.suffix else ""))
    try:
        if os.path.lexists(p) and not p.is_file():
            raise OutputError(f"{option} {p}: exists and is not a regular file")
    except OSError as exc:
        raise OutputError(f"{option} {p}: cannot use it ({_reason(exc)})") from None
    parent = p.parent
    try:
        check_output_dir(parent, option)
    except OutputError:
        raise OutputError(f"{option} {p}: cannot write there (its directory {parent} cannot be "
                          "created or written)") from None
    return p


def partial_path(path: str | Path) -> Path:
    """Where ``path`` is written before it is complete: the same folder, its name plus ``.partial``."""
    p = Path(path)
    return p.with_name(p.name + PARTIAL_SUFFIX)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield ``path.partial`` to write; on success rename it onto ``path``, on any exception remove it.

    The rename is atomic (same directory), so ``path`` is either the previous
    file, absent, or complete.
    """
    final = Path(path)
    partial = partial_path(final)
    try:
        yield partial
        os.replace(partial, final)
    finally:
        with contextlib.suppress(FileNotFoundError):
            partial.unlink()


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_path`); return the path."""
    with atomic_path(path) as partial:
        partial.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (:func:`atomic_path`); return the path."""
    with atomic_path(path) as partial:
        partial.write_bytes(data)
    return Path(path)


def remove_partials(directory: str | Path) -> list[Path]:
    """Remove ``*.partial`` files in directory (not recursive): what an interrupted writer left."""
    removed = []
    d = Path(directory)
    if d.is_dir():
        for p in d.glob("*" + PARTIAL_SUFFIX):
            if p.is_file() or p.is_symlink():
                p.unlink()
                removed.append(p)
    return removed


def remove_stale(directory: str | Path, names: Iterable[str], inside: Iterable[str] = ()) -> list[str]:
    """Remove the artefacts ``names`` from directory, and stray ``*.partial`` files; return what went.

    Only the given names are touched, never other files. A directory among
    ``names`` loses the files named in ``inside`` (and its ``*.partial``
    files), then goes too if that left it empty: a user's own files in it stay.
    """
    d = Path(directory)
    removed: list[str] = []
    if not d.is_dir():
        return removed
    inside = list(inside)
    for name in names:
        p = d / name
        if p.is_symlink() or p.is_file():
            p.unlink()
            removed.append(name)
        elif p.is_dir():
            removed += [f"{name}/{stale}" for stale in remove_stale(p, inside)]
            with contextlib.suppress(OSError):
                p.rmdir()  # only if empty
                removed.append(f"{name}/")
    removed += [p.name for p in remove_partials(d)]
    return removed


def file_state(path: str | Path) -> tuple[int, int, int] | None:
    """(inode, size, mtime_ns) of a file, None if absent: tells whether a command rewrote it."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_ino, st.st_size, st.st_mtime_ns


# --- one owner per output folder -----------------------------------------------------------------------


class LockError(OutputError):
    """An output folder another telesurg process is writing: "OUT is in use by another telesurg process
    (pid N)" (an OutputError, so exit 2 in the CLI)."""


class _Held:
    def __init__(self, fd: int, lock_file: Path) -> None:
        self.fd, self.lock_file, self.count, self.pid = fd, lock_file, 1, os.getpid()


_held: dict[str, _Held] = {}  # realpath of a folder -> the lock this process holds on it
_held_guard = threading.Lock()
_scopes: list[contextlib.ExitStack] = []  # command_scope()s open in this process, innermost last


def _holder_pid(fd: int) -> str:
    """The pid the lock file's owner wrote, waiting briefly for a lock just taken ("?" if none)."""
    for _ in range(20):
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
        if text.isdigit():
            return text
        time.sleep(0.01)
    return "?"


def _acquire(folder: Path, shown: str) -> _Held:
    lock_file = folder / LOCK_NAME
    for _ in range(100):  # only retried when the previous owner removed the file between open and flock
        try:
            fd = os.open(lock_file, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | getattr(os, "O_NOFOLLOW", 0), 0o644)
        except OSError as exc:
            raise OutputError(f"{shown}: cannot lock it ({_reason(exc)})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _holder_pid(fd)
            os.close(fd)
            raise LockError(f"{shown} is in use by another telesurg process (pid {pid})") from None
        except OSError as exc:
            os.close(fd)
            raise OutputError(f"{shown}: cannot lock it ({_reason(exc)})") from None
        try:
            mine, there = os.fstat(fd), os.stat(lock_file, follow_symlinks=False)
            same = (mine.st_dev, mine.st_ino) == (there.st_dev, there.st_ino)
        except FileNotFoundError:
            same = False
        if same:  # a stale file (its owner was killed: the kernel released its flock) is simply taken over
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            return _Held(fd, lock_file)
        os.close(fd)
    raise LockError(f"{shown} is in use by another telesurg process (pid ?)")


def _release(held: _Held) -> None:
    try:  # remove the file only while it is still this lock's (then another process may take a new one)
        mine, there = os.fstat(held.fd), os.stat(held.lock_file, follow_symlinks=False)
        if (mine.st_dev, mine.st_ino) == (there.st_dev, there.st_ino):
            held.lock_file.unlink()
    except OSError:
        pass
    os.close(held.fd)


@contextlib.contextmanager
def output_lock(directory: str | Path, option: str = "--out") -> Iterator[Path]:
    """Own the output folder ``directory`` (created if need be) for the block; yield it.

    An exclusive, non-blocking ``flock`` on ``directory/.telesurg.lock``, which holds this process's
    pid and is removed when the block ends. Another process holding it: :class:`LockError`, "DIR is in
    use by another telesurg process (pid N)", with DIR as given and nothing written. A lock file left by
    a killed process is taken over (the kernel released its flock). The lock is re-entrant within a
    process (``run --video`` renders into the folder its run holds; a sweep's report is drawn in the
    folder its sweep holds); worker processes and threads never take it. An unusable path:
    :class:`OutputError` (:func:`make_output_dir`).
    """
    folder = make_output_dir(directory, option)
    key = os.path.realpath(folder)
    with _held_guard:
        held = _held.get(key)
        if held is not None and held.pid == os.getpid():
            held.count += 1
        else:
            held = _held[key] = _acquire(folder, str(directory))
    try:
        yield folder
    finally:
        with _held_guard:
            held.count -= 1
            if held.count == 0:
                del _held[key]
                _release(held)


@contextlib.contextmanager
def command_scope() -> Iterator[None]:
    """Release, when the block ends, every lock :func:`hold_output_lock` took inside it (a CLI command)."""
    with contextlib.ExitStack() as stack:
        _scopes.append(stack)
        try:
            yield
        finally:
            _scopes.remove(stack)


def hold_output_lock(directory: str | Path, option: str = "--out") -> Path:
    """Take :func:`output_lock` on ``directory`` until the innermost :func:`command_scope` ends (outside
    one: until the process does); the folder. Raises LockError or OutputError as output_lock does."""
    lock = output_lock(directory, option)
    if not _scopes:
        return lock.__enter__()
    return _scopes[-1].enter_context(lock)


def is_lock_file(path: str | Path) -> bool:
    """Whether ``path`` is an output folder's lock file (for listings that must not count it)."""
    return Path(path).name == LOCK_NAME


# --- signals -------------------------------------------------------------------------------------------


class Stopped(KeyboardInterrupt):
    """SIGINT or SIGTERM, raised by :func:`signals_raise` (a KeyboardInterrupt, so ``except Exception``
    blocks let it through)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.signal_name = signal.Signals(signum).name


def exit_status(exc: BaseException) -> int:
    """128 + the signal that stopped a command (130 for a plain KeyboardInterrupt, i.e. Ctrl-C)."""
    name = getattr(exc, "signal_name", "SIGINT")
    return 128 + int(getattr(signal, name, signal.SIGINT))


def signal_name(exc: BaseException) -> str:
    """The name of the signal that stopped a command ("SIGINT" for a plain KeyboardInterrupt)."""
    return getattr(exc, "signal_name", "SIGINT")


@contextlib.contextmanager
def signals_raise(make_exception: Callable[[int], BaseException] = Stopped) -> Iterator[None]:
    """SIGINT and SIGTERM raise make_exception(signum) once; later ones are ignored while it cleans up.

    The previous handlers come back when the block ends.
    """

    def stop(signum: int, frame: object) -> None:
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        raise make_exception(signum)

    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


# --- messages ------------------------------------------------------------------------------------------


def short_text(text: str, limit: int = VALUE_LIMIT) -> str:
    """text, or its start, an ellipsis, its end and its length when longer than limit (a path's end, its
    file's name, says most)."""
    if len(text) <= limit:
        return text
    head, tail = (limit - 20) * 2 // 3, (limit - 20) // 3
    return f"{text[:head]}...{text[-tail:]} ({len(text):,} characters)"


def short(value: object, limit: int = VALUE_LIMIT) -> str:
    """repr(value), cut to about ``limit`` characters with an ellipsis and the value's size."""
    try:
        text = repr(value)
    except Exception:  # a repr that fails (deep recursion): say what it is
        text = f"<{type(value).__name__}>"
    if len(text) <= limit:
        return text
    if isinstance(value, str):  # a path's or a name's end says most: keep both ends
        head, tail = (limit - 20) * 2 // 3, (limit - 20) // 3
        return f"{text[:head]}...{text[-tail:]} ({len(value):,} characters)"
    if isinstance(value, (list, tuple, dict, set)):
        size = f"{len(value):,} items"
    else:
        size = f"{len(text):,} characters"
    return f"{text[:limit - 20]}... ({size})"


def one_line(message: str, limit: int = MESSAGE_LIMIT) -> str:
    """message on one line (line breaks and other control characters as spaces), cut to about limit."""
    text = "".join(c if c.isprintable() else " " for c in message)
    if len(text) > limit:
        text = f"{text[:limit * 3 // 4]} ... {text[-limit // 5:]} ({len(text):,} characters)"
    return text


def fail(message: str, status: int) -> int:
    """Say what went wrong in one line on stderr (long values cut) and return the exit status: what every
    command does with bad input or a failure (docs/guide/running.md)."""
    import sys

    print(f"telesurg: {one_line(message)}", file=sys.stderr)
    return status
