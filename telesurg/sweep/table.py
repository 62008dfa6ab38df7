"""The results of a sweep: one row per run, one column per variable (tidy), streamed to Parquet.

Finished runs' rows are kept in memory a row group at a time (at most
``ResultStore.group_rows`` rows, or ``flush_seconds`` of work) and written as one
Parquet file per group, ``DIR/parts/part-NNNNNN.parquet``, each written whole
and renamed into place. A sweep killed at any moment (kill -9 included) leaves
every part it had written complete, and the rows of at most one group unwritten:
re-running the same spec into the same DIR reads the parts' ``run`` column and
runs only what is not there, so no row is lost and none is repeated. At the end
(and on an interrupt) ``results.parquet`` and ``results.csv`` are written from the
parts, in the sweep's order, with the axis columns from the sweep's own table of
run parameters (telesurg.sweep.spec.Sweep.columns).

A run's key identifies it within its sweep: sha256 of the base scenario's hash and
the run's assignments (spec.KEY_DEFINITION).
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

PARTS = "parts"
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


def summary_row(index: int, key: str, summary: dict) -> dict[str, Any]:
    """One run's row as the store keeps it: its place and key, its status, its summary's metrics."""
    row = {"index": index, "run": key, "status": summary["status"], "diverged_time": summary.get("diverged_time"),
           "message": summary["message"]}
    row.update(flatten_summary(summary))
    return row


class ResultStore:
    """Finished runs' rows, written a row group at a time as Parquet parts; safe from several threads."""

    def __init__(self, directory: Path, group_rows: int = 4096, flush_seconds: float = 0.5) -> None:
        self.directory = directory
        self.parts = directory / PARTS
        self.group_rows = group_rows
        self.flush_seconds = flush_seconds
        self._rows: list[dict] = []
        self._lock = threading.Lock()
        self._since = time.monotonic()
        self._next = 0

    def part_files(self) -> list[Path]:
        return sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []

    def finished(self) -> set[str]:
        """The keys of every run whose row a part holds."""
        import pyarrow.parquet as pq

        keys: set[str] = set()
        for part in self.part_files():
            keys.update(pq.read_table(part, columns=["run"]).column("run").to_pylist())
        return keys

    def add(self, row: dict) -> None:
        with self._lock:
            self._rows.append(row)
            due = len(self._rows) >= self.group_rows or time.monotonic() - self._since >= self.flush_seconds
            if due:
                self._flush_locked()

    def flush(self) -> None:
        with self._lock:
            self._flush_locked()

    def _flush_locked(self) -> None:
        self._since = time.monotonic()
        if not self._rows:
            return
        import pyarrow.parquet as pq

        from telesurg.outputs import atomic_path

        rows, self._rows = self._rows, []
        self.parts.mkdir(exist_ok=True)
        existing = self.part_files()
        self._next = max(self._next, int(existing[-1].stem.split("-")[1]) + 1 if existing else 0)
        path = self.parts / f"part-{self._next:06d}.parquet"
        self._next += 1
        with atomic_path(path) as tmp:
            pq.write_table(rows_table(rows), tmp)

    def read(self):
        """Every part's rows as one pyarrow Table, a run's first row only, in the sweep's order."""
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        tables = [pq.read_table(p) for p in self.part_files()]
        if not tables:
            return None
        table = tables[0] if len(tables) == 1 else pa.concat_tables(_unified(tables), promote_options="permissive")
        order = pc.sort_indices(table, sort_keys=[("index", "ascending")])
        table = table.take(order)
        keys = table.column("run").to_pylist()
        first = [i for i, k in enumerate(keys) if i == 0 or k != keys[i - 1]]
        return table.take(pa.array(first)) if len(first) != len(keys) else table


def _unified(tables):
    """The parts with one type per column: a column numbers in one part and text in another is text."""
    import pyarrow as pa

    kinds: dict[str, set] = {}
    for t in tables:
        for f in t.schema:
            kinds.setdefault(f.name, set()).add(f.type)
    text = {name for name, types in kinds.items() if pa.string() in types and len(types - {pa.null()}) > 1}
    if not text:
        return tables
    out = []
    for t in tables:
        for name in text & set(t.column_names):
            if t.schema.field(name).type != pa.string():
                column = pa.array([None if v is None else json.dumps(v) for v in t.column(name).to_pylist()],
                                  type=pa.string())
                t = t.set_column(t.column_names.index(name), name, column)
        out.append(t)
    return out


def rows_table(rows: list[dict]):
    """Row dicts as a pyarrow Table, one column per key seen (first-seen order)."""
    import pyarrow as pa

    columns: dict[str, None] = {}
    for row in rows:
        for key in row:
            columns.setdefault(key)
    return pa.table({c: _array([row.get(c) for row in rows]) for c in columns})


def write_tables(directory: Path, store: ResultStore, axis_columns: dict[str, list]) -> tuple[Path, Path] | tuple[()]:
    """results.parquet and results.csv: the store's rows with their axis values, written atomically.

    ``axis_columns``: the sweep's run parameters (Sweep.columns), by run index.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from telesurg.outputs import atomic_path

    results = store.read()
    if results is None:
        return ()
    index = results.column("index").to_numpy()
    leading = {"run": results.column("run"), "seed": _array([axis_columns["seed"][i] for i in index])}
    axes = {name: _array([values[i] for i in index]) for name, values in axis_columns.items()
            if name not in ("run", "seed")}
    rest = {name: results.column(name) for name in results.column_names if name not in ("run", "index")}
    table = pa.table({**leading, **{n: v for n, v in axes.items() if n not in rest}, **rest})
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
