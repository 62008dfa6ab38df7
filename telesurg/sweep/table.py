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

import numpy as np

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
        """The Parquet parts written so far (parts/part-NNNNNN.parquet), in order."""
        return sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []

    def finished(self) -> set[str]:
        """The keys of every run whose row a part holds."""
        import pyarrow.parquet as pq

        keys: set[str] = set()
        for part in self.part_files():
            keys.update(pq.read_table(part, columns=["run"], use_threads=False).column("run").to_pylist())
        return keys

    def finished_indices(self) -> np.ndarray:
        """The places in the sweep of every run whose row a part holds (sorted, each once)."""
        import pyarrow.parquet as pq

        found = [pq.read_table(p, columns=["index"], use_threads=False).column("index").to_numpy()
                 for p in self.part_files()]
        return np.unique(np.concatenate(found)) if found else np.zeros(0, dtype=np.int64)

    def statuses(self) -> list[tuple[int, str]]:
        """(place in the sweep, status) of every row the parts hold."""
        import pyarrow.parquet as pq

        out = []
        for part in self.part_files():
            table = pq.read_table(part, columns=["index", "status"], use_threads=False)
            out += zip(table.column("index").to_pylist(), table.column("status").to_pylist())
        return out

    def add(self, row: dict) -> None:
        """Keep a finished run's row; write the kept rows as a part once enough are kept or time passed."""
        with self._lock:
            self._rows.append(row)
            due = len(self._rows) >= self.group_rows or time.monotonic() - self._since >= self.flush_seconds
            if due:
                self._flush_locked()

    def flush(self) -> None:
        """Write the rows kept so far as a new part (nothing when none are)."""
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
        """Every part's rows as one pyarrow Table, a run's first row only, in the sweep's order.

        Memory: the parts' rows once, and once more while they are put in order (a 100,000-run
        sweep's table is about 85 MB).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        files = self.part_files()
        if not files:
            return None
        tables = [pq.read_table(p, memory_map=True) for p in files]
        table = tables[0] if len(tables) == 1 else pa.concat_tables(_unified(tables), promote_options="permissive")
        del tables
        index = table.column("index").to_numpy()
        order = np.argsort(index, kind="stable")
        ordered = index[order]
        first = np.ones(ordered.size, dtype=bool)
        first[1:] = ordered[1:] != ordered[:-1]  # a run written twice keeps its first row
        order = order[first]
        if order.size == index.size and np.all(order == np.arange(order.size)):
            return table.combine_chunks()
        return table.take(pa.array(order))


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


def _final_types(files) -> dict:
    """One Arrow type per column over every part: text where any part has text and another something
    else, double where one has integers and another doubles, else the one type (null: no part had a value)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    kinds: dict[str, set] = {}
    for f in files:
        for field in pq.read_schema(f):
            kinds.setdefault(field.name, set()).add(field.type)
    out = {}
    for name, types in kinds.items():
        real = types - {pa.null()}
        if not real:
            out[name] = pa.null()
        elif len(real) == 1:
            out[name] = next(iter(real))
        elif all(pa.types.is_integer(t) or pa.types.is_floating(t) for t in real):
            out[name] = pa.float64()
        else:
            out[name] = pa.string()
    return out


def _conform(table, types: dict):
    """A part's rows with every column, each of its final type (a text column's other values as JSON)."""
    import pyarrow as pa

    columns = []
    for name, kind in types.items():
        if name not in table.column_names:
            columns.append(pa.nulls(table.num_rows, type=kind))
            continue
        column = table.column(name)
        if column.type == kind:
            columns.append(column)
        elif kind == pa.string():
            columns.append(pa.array([None if v is None else v if isinstance(v, str) else json.dumps(v)
                                     for v in column.to_pylist()], type=pa.string()))
        else:
            columns.append(column.cast(kind))
    return pa.table(columns, names=list(types))


def write_tables(directory: Path, store: ResultStore, axis_columns: dict[str, list], group_rows: int = 16384):
    """results.parquet and results.csv: the store's rows in the sweep's order with their axis values,
    written atomically and a row group at a time (memory: a few parts, never the whole table).

    ``axis_columns``: the sweep's run parameters (Sweep.columns), by run index. Returns (rows, rows
    whose status is not "ok"), or None when no run has finished.
    """
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from telesurg.outputs import atomic_path

    files = store.part_files()
    if not files:
        return None
    spans, indices = [], []
    for f in files:
        index = pq.read_table(f, columns=["index"]).column("index").to_numpy()
        spans.append((f, int(index.min()), int(index.max())))
        indices.append(index)
    done = np.unique(np.concatenate(indices))  # sorted; a run written twice counts once
    del indices
    types = _final_types(files)
    axes = {name: _array(values) for name, values in axis_columns.items() if name not in ("run", "seed")}
    seed = _array(axis_columns["seed"])
    rest = [name for name in types if name not in ("run", "index")]
    schema = pa.schema([("run", pa.string()), ("seed", seed.type),
                        *[(n, a.type) for n, a in axes.items() if n not in rest],
                        *[(n, types[n]) for n in rest]])
    rows = failed = 0
    parquet, csv = directory / PARQUET, directory / CSV
    with atomic_path(parquet) as tmp_parquet, atomic_path(csv) as tmp_csv:
        with pq.ParquetWriter(tmp_parquet, schema) as pw, pacsv.CSVWriter(tmp_csv, schema) as cw:
            for start in range(0, done.size, group_rows):
                group = done[start:start + group_rows]
                lo, hi = int(group[0]), int(group[-1])
                pieces = []
                for f, first, last in spans:
                    if last < lo or first > hi:
                        continue
                    part = pq.read_table(f)
                    at = part.column("index")
                    part = part.filter(pc.and_(pc.greater_equal(at, lo), pc.less_equal(at, hi)))
                    if part.num_rows:
                        pieces.append(_conform(part, types))
                table = pa.concat_tables(pieces)
                index = table.column("index").to_numpy()
                order = np.argsort(index, kind="stable")  # parts in write order: a repeated run keeps its first row
                keep = np.ones(order.size, dtype=bool)
                keep[1:] = index[order][1:] != index[order][:-1]
                table = table.take(pa.array(order[keep]))
                index = table.column("index").to_numpy()
                taken = pa.array(index)
                out = pa.table([table.column("run"), seed.take(taken),
                                *[a.take(taken) for n, a in axes.items() if n not in rest],
                                *[table.column(n) for n in rest]], schema=schema)
                pw.write_table(out)
                cw.write_table(out)
                rows += out.num_rows
                failed += int(pc.sum(pc.not_equal(table.column("status"), "ok")).as_py() or 0)
    return rows, failed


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
