"""What a log needs to be reproduced: scenario hash, git commit, package versions, platform.

Everything fails soft: without git, or outside a checkout, the commit is just
left out. Computed once per process, so the runs of one sweep carry the same
record (and the same scenario gives bit-identical files).
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
from importlib import metadata
from pathlib import Path

from telesurg._git import BUILD_GIT_FILE, git_state
from telesurg._version import __version__
from telesurg.scenario import Scenario

PACKAGES = ("mujoco", "numpy", "scipy", "foxglove-sdk", "mcap", "orjson")


def scenario_hash(scenario: Scenario) -> str:
    """sha256 of the resolved scenario's canonical JSON (sorted keys, no spaces)."""
    return hashlib.sha256(scenario.to_json().encode()).hexdigest()


@functools.cache
def provenance() -> dict[str, str]:
    """Package versions, platform and (in a git checkout of telesurg) the commit, as strings."""
    out = {"telesurg": __version__}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["python"] = platform.python_version()
    out["platform"] = platform.platform()
    out["machine"] = platform.machine()
    out.update(git_state(Path(__file__).resolve().parent.parent) or built_git_state())
    return out


def machine_line() -> str:
    """One line naming where a benchmark ran: cores, platform, the versions that set its speed, the commit.

    Printed at the top of every benchmark in scripts/, so a measured table carries its machine.
    """
    import datetime
    import os

    p = provenance()
    try:
        numba = metadata.version("numba")
    except metadata.PackageNotFoundError:
        numba = "not installed"
    commit = p.get("git_commit", "unknown")[:10] + (" (dirty)" if p.get("git_dirty") == "true" else "")
    return (f"machine: {os.cpu_count()} cores, {p['platform']}; python {p['python']}, mujoco {p['mujoco']}, "
            f"numba {numba}, numpy {p['numpy']}; telesurg {p['telesurg']} at {commit}; "
            f"{datetime.date.today().isoformat()}")


def built_git_state() -> dict[str, str]:
    """The commit `pip install .` recorded from its checkout (setup.py), for an installed package."""
    try:
        state = json.loads((Path(__file__).resolve().parent / BUILD_GIT_FILE).read_text())
    except (OSError, ValueError):
        return {}
    return {k: str(state[k]) for k in ("git_commit", "git_dirty") if k in state}
