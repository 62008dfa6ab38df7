"""Named scenarios: the ``scenarios/*.toml`` files shipped in the package (``telesurg.scenarios``).

``telesurg scenarios`` lists them, ``telesurg run NAME`` and ``telesurg
scenario NAME`` take one by name. A file opens with comment lines: the first
says what the scenario is, a ``# Source:`` line where its numbers come from;
comments beside the keys say it key by key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from telesurg.config import ConfigError

NAME = re.compile(r"^[a-z0-9][a-z0-9-]*$")


def scenarios_dir() -> Path:
    """The named scenarios' folder: telesurg/scenarios once installed, scenarios/ in a checkout."""
    here = Path(__file__).resolve().parent
    installed = here / "scenarios"
    return installed if installed.is_dir() and any(installed.glob("*.toml")) else here.parent / "scenarios"


@dataclass(frozen=True)
class Named:
    """A shipped scenario: its name, its file, and what its header comments say.

    Parameters
    ----------
    name : str
        Its name (the file's stem).
    path : pathlib.Path
        Its TOML file.
    what : str
        The file's first comment line: what the scenario is.
    source : str
        Its "# Source:" line: where its numbers come from.
    """

    name: str
    path: Path
    what: str  # the file's first comment line
    source: str  # its "# Source:" line

    def line(self, width: int = 0) -> str:
        """The scenario as ``telesurg scenarios`` lists it: name (padded to ``width``), what, source."""
        return f"{self.name:<{width}}  {self.what} (source: {self.source})"


def _header(path: Path) -> tuple[str, str]:
    what, source = "", ""
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            if line.strip():
                break
            continue
        text = line.lstrip("#").strip()
        if text.lower().startswith("source:"):
            source = source or text.partition(":")[2].strip()
        elif not what and text:
            what = text
    return what, source


def named_scenarios() -> list[Named]:
    """Every shipped scenario, sorted by name."""
    paths = sorted(scenarios_dir().glob("*.toml"), key=lambda p: p.stem)
    return [Named(p.stem, p, *_header(p)) for p in paths if NAME.match(p.stem)]


def names() -> list[str]:
    """The shipped scenarios' names, sorted."""
    return [n.name for n in named_scenarios()]


def looks_like_a_name(text: str) -> bool:
    """A bare word (no folder, no .toml): meant as a named scenario unless such a file exists."""
    return bool(NAME.match(text)) and not text.endswith(".toml")


def resolve(name_or_path: str) -> Path:
    """The scenario file a command line argument means: an existing file as given, else the named
    scenario; ConfigError (exit 2) listing the names for an unknown name. Other paths are returned
    as they are, for the loader to refuse in its own words.

    Parameters
    ----------
    name_or_path : str
        A scenario file, or the name of a shipped scenario (``telesurg scenarios`` lists them).

    Returns
    -------
    pathlib.Path
        The file: the path itself when it exists or is not a bare name, else the named scenario's.

    Raises
    ------
    telesurg.config.ConfigError
        A bare name that is neither a file nor a named scenario; the message lists the names.
    """
    p = Path(name_or_path)
    if p.exists() or not looks_like_a_name(name_or_path):
        return p
    for named in named_scenarios():
        if named.name == name_or_path:
            return named.path
    listed = ", ".join(names()) or "none are installed"
    raise ConfigError(f"{name_or_path!r}: no such scenario file or named scenario; the named scenarios are "
                      f"{listed} (telesurg scenarios lists them)")
