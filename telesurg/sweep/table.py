"""The results of a sweep: one row per run, one column per variable (tidy), and its journal.

Each finished run appends one JSON line to ``DIR/results.jsonl`` (flushed at
once), so a killed sweep loses at most the runs in flight; the Parquet and CSV
tables are rewritten from the journal, atomically, at the end and on
interrupt. A run's key is the sha256 of its resolved scenario, so re-running
the same spec into the same DIR skips every run already in the journal.
"""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path
from typing import Any

JOURNAL = "results.jsonl"
PARQUET = "results.parquet"
CSV = "results.csv"

#: Columns every row starts with; then the axes, then the summary's metrics, flattened.
LEADING = ("run", "seed", "status", "diverged_time", "message")


def flatten_summary(summary: dict, prefix: str = "") -> dict[str, Any]:
    """summary.json as flat columns: ``sync_error.rms.0``, ``tissue.peak_force``, ``network.forward.lost``..."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        if key in ("files", "message", "status", "diverged_time") and not prefix:
            continue
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_summary(value, name + "."))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                out[f"{name}.{i}"] = v
        elif not (prefix.startswith("sync_error.") and key.endswith("definition")):
            out[name] = value
    return out


def make_row(key: str, values: dict[str, Any], seed: int | None, summary: dict) -> dict[str, Any]:
    row = {"run": key, "seed": seed, "status": summary["status"], "diverged_time": summary.get("diverged_time"),
           "message": summary["message"]}
    row.update({f"axis:{k}": v for k, v in values.items()})
    row.update(flatten_summary(summary))
    return row


class Journal:
    """Append-only results of finished runs, safe to write from several threads."""

    def __init__(self, directory: Path) -> None:
        self.path = directory / JOURNAL
        self._lock = threading.Lock()
        self._file = None

    def read(self) -> dict[str, dict]:
        """Rows by run key; a torn last line (a kill mid-write) is ignored, a repeated key keeps the last."""
        rows: dict[str, dict] = {}
        if not self.path.is_file():
            return rows
        with open(self.path, encoding="utf-8") as f:
            for line in f:
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if isinstance(row, dict) and "run" in row:
                    rows[row["run"]] = row
        return rows

    def append(self, row: dict) -> None:
        line = json.dumps(row, allow_nan=False, default=_plain) + "\n"
        with self._lock:
            if self._file is None:
                self._file = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - kept open
            self._file.write(line)
            self._file.flush()

    def close(self) -> None:
        with self._lock:
            if self._file is not None:
                self._file.close()
                self._file = None


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    raise TypeError(f"not JSON: {value!r}")


def write_tables(directory: Path, rows: list[dict]) -> tuple[Path, Path]:
    """results.parquet and results.csv from the rows (axis columns first), written atomically."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from telesurg.outputs import atomic_path

    columns: list[str] = list(LEADING)
    for row in rows:
        for key in row:
            if key not in columns:
                columns.append(key)
    axes = [c for c in columns if c.startswith("axis:")]
    ordered = ["run", *[a for a in axes], *[c for c in columns if c not in axes and c != "run"]]
    data = {c.removeprefix("axis:"): [row.get(c) for row in rows] for c in ordered}
    table = pa.table({k: _array(v) for k, v in data.items()})
    parquet, csv = directory / PARQUET, directory / CSV
    with atomic_path(parquet) as tmp:
        pq.write_table(table, tmp)
    with atomic_path(csv) as tmp:
        pacsv.write_csv(table, tmp)
    return parquet, csv


def _array(values: list[Any]):
    import pyarrow as pa

    kinds = {type(v) for v in values if v is not None}
    if kinds <= {int, float} and float in kinds:
        values = [None if v is None else float(v) for v in values]
    elif len(kinds) > 1:
        values = [None if v is None else json.dumps(v) if not isinstance(v, str) else v for v in values]
    return pa.array(values)


def read_table(directory: Path):
    """The results table as a pyarrow Table (from results.parquet)."""
    import pyarrow.parquet as pq

    return pq.read_table(directory / PARQUET)
