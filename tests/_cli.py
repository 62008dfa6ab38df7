"""Running telesurg's command line in tests: in-process (fast) or as a real child process."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys

from telesurg.cli import main


def cli(*args: str) -> tuple[int, str, str]:
    """telesurg.cli.main(args) in this process: (exit status, stdout, stderr). An exception escapes."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main([str(a) for a in args])
        except SystemExit as exc:  # argparse
            status = exc.code
    return status, out.getvalue(), err.getvalue()


def telesurg(*args: str, timeout: float = 120, env: dict | None = None, **kw) -> subprocess.CompletedProcess:
    """``python -m telesurg ARGS`` in a child process."""
    return subprocess.run([sys.executable, "-m", "telesurg", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})}, **kw)


def one_line(stderr: str, *words: str, limit: int = 1100) -> str:
    """Assert stderr is exactly one short line, no traceback, holding every word; return it."""
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr[:3000]
    assert "Traceback" not in stderr and lines[0].startswith("telesurg: "), stderr[:3000]
    assert len(lines[0]) <= limit, len(lines[0])
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def read_line(proc: subprocess.Popen, prefix: str, timeout: float) -> tuple[str, float]:
    """(the first stdout line of proc starting with prefix, when it came), within timeout seconds."""
    import selectors
    import time

    deadline = time.monotonic() + timeout
    selector = selectors.DefaultSelector()
    selector.register(proc.stdout, selectors.EVENT_READ)
    while (left := deadline - time.monotonic()) > 0:
        if selector.select(left):
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith(prefix):
                return line.strip(), time.monotonic()
    proc.kill()
    raise AssertionError(f"no line starting with {prefix!r} within {timeout} s: {proc.stderr.read()}")
