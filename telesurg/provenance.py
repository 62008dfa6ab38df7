"""What a log needs to be reproduced: scenario hash, git commit, package versions, platform.

Everything fails soft: without git, or outside a checkout, the commit is just
left out. Computed once per process, so the runs of one sweep carry the same
record (and the same scenario gives bit-identical files).
"""

from __future__ import annotations

import functools
import hashlib
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from telesurg import __version__
from telesurg.scenario import Scenario

PACKAGES = ("mujoco", "numpy", "scipy", "foxglove-sdk", "mcap", "orjson")
GIT_TIMEOUT = 5.0  # s, per git call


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
    out.update(git_state(Path(__file__).resolve().parent.parent))
    return out


def git_state(checkout: Path) -> dict[str, str]:
    """{"git_commit", "git_dirty"} when checkout is the top of a git work tree, else {}."""
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(checkout), *args], capture_output=True, text=True,
                              timeout=GIT_TIMEOUT, check=True).stdout.strip()

    try:
        if Path(git("rev-parse", "--show-toplevel")).resolve() != checkout:
            return {}  # installed into some other repository's tree
        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"git_commit": commit, "git_dirty": str(dirty).lower()}
