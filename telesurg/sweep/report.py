"""A sweep's figures and tables, from its folder alone (``telesurg sweep-report DIR``).

Which figure, by the sweep's axes (in the spec's order; numeric axes are those whose values are all
numbers, the others categorical):

- two numeric grid axes: a stability map, a heat map of the metric's mean over everything else
  (repeats, other axes), the first axis along x and the second along y; cells where any run
  diverged are shaded red; where the law has an analytic condition (Nuno et al.'s for pd,
  Lee and Spong's for passive_pd: telesurg.theory.STABILITY) its boundary, margin = 1 from the
  configured gains and delays, is drawn over it. A third numeric grid axis gives small multiples,
  one map per value (at most 12, evenly spaced through its values), with one colour scale;
- two numeric axes of which one is random: a scatter of every run, coloured by the metric;
- one numeric axis: the metric against it, the mean as a line and the min-max over repeats (and
  other axes) as a band, one line per value of a categorical axis if there is one;
- a categorical axis (``controller.law``, ``channel.preset``...): box plots of the metric per value,
  grouped by a second categorical axis if there is one;
- with ``controller.law`` as an axis: a league table ranking the laws on each network.

Everything is drawn from whole columns (numpy), one artist per layer (a mesh, a scatter), rasterized,
so a figure of 100,000 runs draws as fast as one of 100.

The default metric, ``sync_rms``, is the RMS sync error over the joints, sqrt(mean_j rms_j^2) of
summary.json's per-joint values: over both of planar2's (rad), over all n of an MJCF arm (rad, and
m for a slide joint: the metric then mixes them, as a norm over the joints does).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from telesurg.sweep.run import SWEEP_JSON

DERIVED = {"sync_rms": "RMS sync error over both joints (rad)"}
LABELS = {"sync_rms": "RMS sync error (rad)", "tissue.peak_force": "peak |F_e| (N)",
          "energy.lowest_net_input": "lowest net input energy (J)", "tissue.time_above_limit":
          "time above the force limit (s)", "tissue.peak_penetration": "peak penetration (m)"}
NETWORK_AXES = ("channel.preset", "network")
#: Small multiples: at most this many panels (evenly spaced through the third axis's values).
MAX_PANELS = 12
#: Heat maps with at most this many cells print each cell's value.
ANNOTATED_CELLS = 144
#: Box plots overlay at most this many runs per box as dots (a seeded sample beyond).
DOTS_PER_BOX = 200
#: The analytic boundary is traced on this many points per axis.
BOUNDARY_POINTS = 240


@dataclass
class SweepReport:
    """What :func:`draw` wrote: the figures, sweep_report.md, and the league table's markdown (or None)."""

    figures: list[Path]
    markdown: Path
    league: str | None


def _column(column) -> np.ndarray:
    """A pyarrow column as numpy: numbers as float64 (null: NaN), anything else as objects."""
    import pyarrow as pa

    kind = column.type
    if pa.types.is_integer(kind) or pa.types.is_floating(kind) or pa.types.is_null(kind):
        return column.cast(pa.float64()).to_numpy(zero_copy_only=False)
    if pa.types.is_boolean(kind):
        return np.asarray(column.to_pylist(), dtype=object)
    return np.asarray(column.to_pylist(), dtype=object)


def load_results(directory: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(sweep.json, columns as arrays) of a sweep folder; sync_rms added."""
    import pyarrow.parquet as pq

    from telesurg.sweep.table import PARQUET

    description = json.loads((directory / SWEEP_JSON).read_text())
    names = [n for n in pq.read_schema(directory / PARQUET).names if n != "message" and not n.endswith(".definition")]
    table = pq.read_table(directory / PARQUET, columns=names)  # not the messages: text a figure never draws
    columns = {name: _column(table.column(name)) for name in table.column_names}
    joints = [f"sync_error.rms.{j}" for j in range(len(columns)) if f"sync_error.rms.{j}" in columns]
    if joints:
        squares = [numeric(columns[name]) ** 2 for name in joints]
        columns["sync_rms"] = np.sqrt(sum(squares) / len(joints))
    return description, columns


def derived_definition(metric: str, columns: dict) -> str | None:
    """What a derived metric is, for the report: sync_rms over both of planar2's joints, or over n."""
    if metric != "sync_rms":
        return DERIVED.get(metric)
    joints = sum(1 for name in columns if name.startswith("sync_error.rms."))
    return DERIVED[metric] if joints == 2 else f"RMS sync error over the {joints} joints (rad; m for a slide joint)"


def numeric(values: np.ndarray) -> np.ndarray:
    """A column's values as float64, None as NaN (a float column as it is)."""
    if values.dtype.kind == "f":
        return values
    return np.asarray([np.nan if v is None else float(v) for v in values], dtype=float)


def _is_numeric(values: np.ndarray) -> bool:
    if values.dtype.kind == "f":
        return True
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values if v is not None)


def codes(values: np.ndarray) -> tuple[list, np.ndarray]:
    """(distinct values in first-seen order, each entry's index into them): a factorisation."""
    seen: dict = {}
    index = np.fromiter((seen.setdefault(v, len(seen)) for v in values.tolist()), dtype=np.int64, count=len(values))
    return list(seen), index


def _log_axis(values: np.ndarray) -> bool:
    v = values[np.isfinite(values)]
    return v.size > 2 and v.min() > 0 and v.max() >= 100 * v.min()


def _edges(centres: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around sorted centres: midpoints (geometric on a log axis), the ends mirrored."""
    c = np.log(centres) if log else centres.astype(float)
    if c.size == 1:
        e = np.array([c[0] - 0.5, c[0] + 0.5]) if not log else np.array([c[0] - 0.1, c[0] + 0.1])
    else:
        mid = (c[1:] + c[:-1]) / 2
        e = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return np.exp(e) if log else e


@dataclass
class _Layout:
    """What a map needs from the sweep: its axes (as described in sweep.json) and its base scenario."""

    description: dict
    columns: dict[str, np.ndarray]

    def base(self):
        from telesurg.scenario import scenario_from_dict

        data = self.description.get("base_scenario")
        return scenario_from_dict(data, import_components=False) if data is not None else None  # data


def boundary(layout: _Layout, x: str, y: str, fixed: dict[str, float] | None = None):
    """(condition, margin function of the x and y grids) for the map's law, or None.

    None when the law is an axis or has no analytic condition, or when a key the condition reads is
    set by an axis that is neither x, y nor fixed (the boundary would differ between the runs averaged).
    """
    from telesurg.theory import STABILITY, scenario_value

    base = layout.base()
    if base is None or any(a["name"] == "controller.law" or "controller.law" in a["keys"]
                           for a in layout.description["axes"]):
        return None
    condition = STABILITY.get(base.controller.law)
    if condition is None:
        return None
    fixed = fixed or {}
    owners: dict[str, str] = {}
    for a in layout.description["axes"]:
        for key in a["keys"]:
            owners[key] = a["name"]
    for key in condition.keys:
        owner = owners.get(key)
        if owner is not None and owner not in (x, y) and owner not in fixed:
            return None

    def margin(gx: np.ndarray, gy: np.ndarray):
        values = {}
        for key in condition.keys:
            owner = owners.get(key)
            values[key] = gx if owner == x else gy if owner == y else fixed[owner] if owner in fixed \
                else scenario_value(base, key)
        return condition.margin(values)

    return condition, margin


def _trace_boundary(ax, layout: _Layout, x: str, y: str, xs: np.ndarray, ys: np.ndarray, modes: tuple[str, str],
                    fixed: dict[str, float] | None = None) -> str | None:
    """Draw the law's analytic boundary (margin = 1) over the values swept, in the map's coordinates."""
    found = boundary(layout, x, y, fixed)
    if found is None:
        return None
    condition, margin = found
    (gx, px), (gy, py) = (_trace_points(v, mode) for v, mode in ((xs, modes[0]), (ys, modes[1])))
    mx, my = np.meshgrid(gx, gy)
    m = margin(mx, my)
    if m is None:
        return None
    m = np.broadcast_to(np.asarray(m, dtype=float), mx.shape)
    finite = np.where(np.isfinite(m), m, 1e12)
    if not (finite.min() < 1.0 < finite.max()):
        return f"{condition.label}: not crossed in this range"
    level = np.log(np.maximum(finite, 1e-300))
    px, py = np.meshgrid(px, py)  # where those points are drawn (an index axis: between its cells)
    ax.contour(px, py, level, levels=[0.0], colors="white", linewidths=2.2)
    ax.contour(px, py, level, levels=[0.0], colors="black", linewidths=1.0, linestyles="--")
    return condition.label


def _trace_points(values: np.ndarray, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """(values at which to evaluate the margin, where they are drawn) along one axis of a map."""
    if mode == "log":
        v = np.geomspace(values[0], values[-1], BOUNDARY_POINTS)
        return v, v
    if mode == "index":  # piecewise linear between the swept values, drawn on the cells' positions
        at = np.linspace(0.0, values.size - 1.0, BOUNDARY_POINTS)
        return np.interp(at, np.arange(values.size), values), at
    v = np.linspace(values[0], values[-1], BOUNDARY_POINTS)
    return v, v


def axis_mode(values: np.ndarray) -> str:
    """How a map lays out a numeric axis's sorted values: "linear" when evenly spaced (within 1.5x),
    "log" when positive and evenly spaced in ratio, else "index" (one equal cell per value, labelled)."""
    if values.size <= 2:
        return "log" if values.size == 2 and values[0] > 0 and values[1] >= 100 * values[0] else "linear"
    steps = np.diff(values)
    if steps.min() > 0 and steps.max() <= 1.5 * steps.min():
        return "linear"
    if values[0] > 0:
        ratios = values[1:] / values[:-1]
        if ratios.max() <= 1.5 * ratios.min() or (ratios.max() - 1) <= 1.5 * (ratios.min() - 1):
            return "log"
    return "index"


def _cells(cx, cy, y, diverged):
    """Each (x, y) cell's mean metric over the runs that finished, and whether any run in it diverged."""
    xs, ix = np.unique(cx, return_inverse=True)
    ys, iy = np.unique(cy, return_inverse=True)
    cell = iy * xs.size + ix
    ok = ~diverged & np.isfinite(y)
    sums = np.bincount(cell[ok], weights=y[ok], minlength=xs.size * ys.size)
    counts = np.bincount(cell[ok], minlength=xs.size * ys.size)
    with np.errstate(invalid="ignore"):
        grid = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan).reshape(ys.size, xs.size)
    bad = (np.bincount(cell[diverged], minlength=xs.size * ys.size) > 0).reshape(ys.size, xs.size)
    return xs, ys, grid, bad


def _norm(matplotlib, values: np.ndarray):
    positive = values[np.isfinite(values) & (values > 0)]
    if positive.size and positive.max() > 10 * positive.min():
        return matplotlib.colors.LogNorm(positive.min(), positive.max())
    finite = values[np.isfinite(values)]
    return matplotlib.colors.Normalize(finite.min(), finite.max()) if finite.size else None


def _heat_map(ax, matplotlib, xs, ys, grid, bad, norm, annotate: bool):
    """The metric's cells over two numeric axes, each laid out by :func:`axis_mode`; returns (mesh, modes)."""
    from matplotlib.colors import ListedColormap

    modes = axis_mode(xs), axis_mode(ys)
    ex, ey = (_edges(v, m == "log") if m != "index" else np.arange(v.size + 1) - 0.5
              for v, m in ((xs, modes[0]), (ys, modes[1])))
    mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(grid), cmap="viridis", norm=norm, rasterized=True,
                         shading="flat")
    if bad.any():
        ax.pcolormesh(ex, ey, np.ma.masked_where(~bad, np.ones_like(grid)), cmap=ListedColormap(["#d62728"]),
                      alpha=0.55, rasterized=True, shading="flat")
    for values, mode, scale, ticks in ((xs, modes[0], ax.set_xscale, ax.set_xticks),
                                       (ys, modes[1], ax.set_yscale, ax.set_yticks)):
        if mode == "log":
            scale("log")
        elif mode == "index":
            every = max(1, int(np.ceil(values.size / 12)))
            at = np.arange(0, values.size, every)
            ticks(at, [f"{values[k]:g}" for k in at])
    cx = np.arange(xs.size) if modes[0] == "index" else xs
    cy = np.arange(ys.size) if modes[1] == "index" else ys
    if annotate and grid.size <= ANNOTATED_CELLS:
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(cx[j], cy[i], f"{v:.3g}", ha="center", va="center", fontsize=7,
                        color="white" if norm is None or norm(v) < 0.6 else "black")
    ax.set_xlim(ex[0], ex[-1])
    ax.set_ylim(ey[0], ey[-1])
    return mesh, modes


def _panels(values: np.ndarray) -> list[float]:
    distinct = np.unique(values[np.isfinite(values)])
    if distinct.size <= MAX_PANELS:
        return distinct.tolist()
    return distinct[np.round(np.linspace(0, distinct.size - 1, MAX_PANELS)).astype(int)].tolist()


def draw(directory: str | Path, metric: str = "sync_rms", fmt: str = "png") -> SweepReport:
    """Draw a sweep's figures and sweep_report.md from its folder alone (the module docstring's choice).

    ``metric`` is a column of the results (default ``sync_rms``), ``fmt`` the figures' format
    ("png", "svg" or "pdf"); a ValueError names a metric that is not a column.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    from telesurg.outputs import atomic_path, write_text_atomic

    directory = Path(directory)
    description, columns = load_results(directory)
    if metric not in columns:
        raise ValueError(f"--metric {metric}: not a column of the results; e.g. sync_rms, tissue.peak_force, "
                         "energy.lowest_net_input")
    y = numeric(columns[metric])
    status = columns["status"]
    diverged = status != "ok"
    axes = [a for a in description["axes"] if a["name"] in columns]
    num = [a for a in axes if _is_numeric(columns[a["name"]])]
    cat = [a for a in axes if not _is_numeric(columns[a["name"]])]
    label = LABELS.get(metric, metric)
    layout = _Layout(description, columns)
    figures: list[Path] = []
    notes: list[str] = []

    def save(fig, name: str) -> None:
        path = directory / f"{name}.{fmt}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=150, bbox_inches="tight", format=fmt)
        plt.close(fig)
        figures.append(path)

    grid_num = [a for a in num if a["kind"] == "grid"]
    if len(num) >= 2 and len(grid_num) >= 2 and num[0]["kind"] == num[1]["kind"] == "grid":
        ax_x, ax_y = grid_num[0]["name"], grid_num[1]["name"]
        cx, cy = numeric(columns[ax_x]), numeric(columns[ax_y])
        third = grid_num[2]["name"] if len(grid_num) > 2 else None
        panels = _panels(numeric(columns[third])) if third else [None]
        cz = numeric(columns[third]) if third else None
        norm = _norm(matplotlib, y[~diverged])
        cols = min(4, len(panels))
        rows_n = math.ceil(len(panels) / cols)
        fig, grid_axes = plt.subplots(rows_n, cols, figsize=(7.5 if cols == 1 else 3.4 * cols, 5.2 if rows_n == 1
                                                             and cols == 1 else 3.0 * rows_n),
                                      squeeze=False, sharex=True, sharey=True, constrained_layout=True)
        drawn_boundary = None
        for k, value in enumerate(panels):
            ax = grid_axes.flat[k]
            at = np.ones(len(y), dtype=bool) if value is None else cz == value
            xs, ys, cells, bad = _cells(cx[at], cy[at], y[at], diverged[at])
            mesh, modes = _heat_map(ax, matplotlib, xs, ys, cells, bad, norm, annotate=len(panels) == 1)
            fixed = {third: value} if third else None
            # traced over the values swept (not the cells' outer edges: a delay below zero means nothing)
            traced = _trace_boundary(ax, layout, ax_x, ax_y, xs, ys, modes, fixed)
            drawn_boundary = drawn_boundary or traced
            if value is not None:
                ax.set_title(f"{third} = {value:g}", fontsize=9)
        for ax in list(grid_axes.flat)[len(panels):]:
            ax.set_visible(False)
        for ax in grid_axes[-1]:
            ax.set_xlabel(ax_x)
        for ax in grid_axes[:, 0]:
            ax.set_ylabel(ax_y)
        fig.colorbar(mesh, ax=grid_axes, label=label + " (mean of the runs that finished)")
        handles = [Patch(color="#d62728", alpha=0.55, label="a run diverged")]
        if drawn_boundary and "not crossed" not in drawn_boundary:
            from matplotlib.lines import Line2D

            handles.append(Line2D([], [], color="black", linestyle="--", label=f"{drawn_boundary} (margin 1)"))
        elif drawn_boundary:
            notes.append(drawn_boundary)
        fig.suptitle(f"stability map: {label}" + (f", one map per {third}" if third else ""))
        fig.legend(handles=handles, loc="outside lower center", fontsize=8, frameon=False, ncol=2)
        save(fig, "stability_map")
    elif len(num) >= 2:
        ax_x, ax_y = num[0]["name"], num[1]["name"]
        cx, cy = numeric(columns[ax_x]), numeric(columns[ax_y])
        fig, ax = plt.subplots(figsize=(7.5, 5.2))
        norm = _norm(matplotlib, y[~diverged])
        ok = ~diverged & np.isfinite(y)
        points = ax.scatter(cx[ok], cy[ok], c=y[ok], s=max(2.0, 30.0 / math.sqrt(max(1, ok.sum()) / 100)),
                            cmap="viridis", norm=norm, rasterized=True, linewidths=0)
        if diverged.any():
            ax.scatter(cx[diverged], cy[diverged], marker="x", color="#d62728", s=12, linewidths=1.0,
                       rasterized=True, label="a run diverged")
        logx, logy = _log_axis(cx), _log_axis(cy)
        if logx:
            ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        fig.colorbar(points, ax=ax, label=label)
        sx, sy = (np.sort(v[np.isfinite(v)]) for v in (cx, cy))
        traced = _trace_boundary(ax, layout, ax_x, ax_y, sx[[0, -1]], sy[[0, -1]],
                                 ("log" if logx else "linear", "log" if logy else "linear"))
        if traced and "not crossed" not in traced:
            ax.plot([], [], "k--", label=f"{traced} (margin 1)")
        elif traced:
            notes.append(traced)
        if diverged.any() or traced:
            ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), fontsize=8, frameon=False, ncol=2)
        ax.set_xlabel(ax_x)
        ax.set_ylabel(ax_y)
        ax.set_title(f"{label}: every run", pad=24)
        save(fig, "scatter")
    elif len(num) == 1:
        name = num[0]["name"]
        x = numeric(columns[name])
        groups = [(None, np.ones(len(x), dtype=bool))]
        if cat:
            names, index = codes(columns[cat[0]["name"]])
            groups = [(g, index == k) for k, g in sorted(enumerate(names), key=lambda kv: str(kv[1]))]
        fig, ax = plt.subplots(figsize=(7.5, 4.5))
        for group, mask in groups:
            values, at = np.unique(x[mask], return_inverse=True)
            ym, dm = y[mask], diverged[mask]
            ok = ~dm & np.isfinite(ym)
            counts = np.bincount(at[ok], minlength=values.size)
            mean = np.where(counts > 0, np.bincount(at[ok], weights=ym[ok], minlength=values.size)
                            / np.maximum(counts, 1), np.nan)
            low, high = np.full(values.size, np.nan), np.full(values.size, np.nan)
            finite = np.isfinite(ym)
            np.fmin.at(low, at[finite], ym[finite])
            np.fmax.at(high, at[finite], ym[finite])
            line, = ax.plot(values, mean, marker="o", label=f"{cat[0]['name']} = {group}" if group else "mean")
            ax.fill_between(values, low, high, alpha=0.2, color=line.get_color(),
                            label="min-max over repeats" if group is None else None)
            bad = np.bincount(at[dm], minlength=values.size) > 0
            if bad.any():
                ax.plot(values[bad], np.where(np.isfinite(high[bad]), high[bad], 0.0), "x", color="red")
        ax.plot([], [], "x", color="red", label="a run diverged")
        ax.set_xlabel(name)
        ax.set_ylabel(label)
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
        ax.set_title(f"{label} against {name}")
        save(fig, "line")
    if cat:
        first = cat[0]["name"]
        second = cat[1]["name"] if len(cat) > 1 else None
        keys, key_index = codes(columns[first])
        order = sorted(range(len(keys)), key=lambda k: str(keys[k]))
        groups, group_index = codes(columns[second]) if second else ([None], np.zeros(len(y), dtype=np.int64))
        group_order = sorted(range(len(groups)), key=lambda g: str(groups[g]))
        fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(keys) * max(1, len(groups)) ** 0.5), 4.8))
        width = 0.8 / len(groups)
        usable = ~diverged & np.isfinite(y)
        rng = np.random.default_rng(0)
        for gi, g in enumerate(group_order):
            data, positions = [], []
            for ki, k in enumerate(order):
                values = y[usable & (key_index == k) & (group_index == g)]
                data.append(values if values.size else [np.nan])
                positions.append(ki + (gi - (len(groups) - 1) / 2) * width)
            colour = plt.cm.tab10(gi % 10)
            parts = ax.boxplot(data, positions=positions, widths=width * 0.8, patch_artist=True,
                               manage_ticks=False, medianprops={"color": "black"},
                               flierprops={"marker": ""})
            for box in parts["boxes"]:
                box.set_facecolor((*colour[:3], 0.25))
                box.set_edgecolor(colour)
            xs_dots, ys_dots = [], []
            for x, values in zip(positions, data):  # the runs (a sample of them), so a tight box is still seen
                values = np.asarray(values)
                if values.size > DOTS_PER_BOX:
                    values = rng.choice(values, DOTS_PER_BOX, replace=False)
                offsets = np.linspace(-0.25, 0.25, len(values)) * width if len(values) > 1 else np.zeros(1)
                xs_dots.append(offsets + x)
                ys_dots.append(values)
            ax.plot(np.concatenate(xs_dots), np.concatenate(ys_dots), "o", color=colour, markersize=4, alpha=0.8,
                    rasterized=True)
            ax.plot([], [], "o", color=colour, label=f"{second} = {groups[g]}" if second else "runs that finished")
        ax.set_xticks(range(len(keys)), [str(keys[k]) for k in order])
        ax.set_xlabel(first)
        ax.set_ylabel(label)
        if _spans_decades(y[~diverged]):
            ax.set_yscale("log")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
        ax.set_title(f"{label} by {first}")
        save(fig, "boxes")
    league = league_table(columns, diverged) if any(a["name"] == "controller.law" for a in axes) else None
    md = [f"# Sweep report: {directory}", "",
          f"{len(status)} runs: {int((~diverged).sum())} ok, {int(diverged.sum())} not "
          f"({', '.join(sorted({s for s in status if s != 'ok'})) or 'none'}).",
          f"Metric: {label}" + (f" ({derived_definition(metric, columns)})" if metric in DERIVED else "") + ".",
          *[f"{note}." for note in notes], ""]
    md += [f"![{p.stem}]({p.name})" for p in figures]
    if league:
        md += ["", league]
    markdown = directory / "sweep_report.md"
    write_text_atomic(markdown, "\n".join(md) + "\n")
    return SweepReport(figures, markdown, league)


def _spans_decades(values: np.ndarray) -> bool:
    v = values[np.isfinite(values) & (values > 0)]
    return v.size > 1 and v.max() > 100 * v.min()


def league_table(columns: dict[str, np.ndarray], diverged: np.ndarray) -> str:
    """Laws ranked on each network by RMS sync error, peak tissue force and, where the laws keep energy
    books (MODELS.md 9.1), the passivity violation; else the lowest net input energy.

    Means over the network's runs that finished, except the violation: the largest over the network's
    runs and both sides (the worst a port ever gave out beyond its allowance). Ranks: 1 is the lowest
    error, the lowest peak force, the smallest violation, the lowest net input closest to zero (the
    least energy the teleoperator gave out beyond what it received). A law with a diverged run is ranked
    last; a law without a book has no violation (n/a) and ranks after those with one. Networks are in
    the order the sweep's axis gives them.
    """
    net_axis = next((a for a in NETWORK_AXES if a in columns), None)
    law_names, law_index = codes(columns["controller.law"])
    if net_axis:
        net_names, net_index = codes(columns[net_axis])
    else:
        net_names, net_index = ["(as configured)"], np.zeros(len(law_index), dtype=np.int64)
    sync = columns.get("sync_rms")
    peak = numeric(columns["tissue.peak_force"])
    books = "passivity.violation.master" in columns
    if books:
        third = np.fmax(numeric(columns["passivity.violation.master"]), numeric(columns["passivity.violation.slave"]))
        heading, reduce, better_high = "passivity violation (J)", np.nanmax, False
    else:
        third = numeric(columns["energy.lowest_net_input"])
        heading, reduce, better_high = "lowest net input (J)", np.nanmean, True
    lines = ["| network | law | runs | diverged | RMS sync error (rad) | rank | peak abs(F_e) (N) | rank | "
             f"{heading} | rank |", "|---|---|---|---|---|---|---|---|---|---|"]
    for n, net in enumerate(net_names):
        at = net_index == n
        entries = []
        for k in dict.fromkeys(law_index[at].tolist()):
            mask = at & (law_index == k)
            ok = mask & ~diverged
            means = [float(np.nanmean(v[ok])) if ok.any() and np.isfinite(v[ok]).any() else math.nan
                     for v in (sync, peak)]
            worst = third[ok]
            means.append(float(reduce(worst)) if ok.any() and np.isfinite(worst).any() else math.nan)
            entries.append([law_names[k], int(mask.sum()), int((mask & diverged).sum()), *means])
        for column, high in ((3, False), (4, False), (5, better_high)):
            order = sorted(range(len(entries)), key=lambda i: (entries[i][2] > 0, math.isnan(entries[i][column]),
                                                               -entries[i][column] if high else
                                                               entries[i][column]))
            for rank, i in enumerate(order, start=1):
                entries[i].append((column, rank))
        for e in entries:
            ranks = dict(e[6:])
            third_text = "n/a" if math.isnan(e[5]) else f"{e[5]:.3g}"
            lines.append(f"| {net} | {e[0]} | {e[1]} | {e[2]} | {e[3]:.3g} | {ranks[3]} | {e[4]:.3g} | "
                         f"{ranks[4]} | {third_text} | {ranks[5]} |")
    return "\n".join(lines)
