"""A sweep's figures and tables, from its folder alone (``telesurg sweep-report DIR``).

- two numeric grid axes: a stability map, the metric's mean over everything else as a heatmap,
  cells where any run diverged marked with a cross;
- one numeric axis: the metric against it, the mean as a line and the min-max over repeats (and
  other axes) as a band, one line per value of a categorical axis if there is one;
- a categorical axis (``controller.law``, ``channel.preset``...): box plots of the metric per value,
  grouped by a second categorical axis if there is one;
- with ``controller.law`` as an axis: a league table ranking the laws on each network.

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
from telesurg.sweep.table import read_table

DERIVED = {"sync_rms": "RMS sync error over both joints (rad)"}
LABELS = {"sync_rms": "RMS sync error (rad)", "tissue.peak_force": "peak |F_e| (N)",
          "energy.lowest_net_input": "lowest net input energy (J)", "tissue.time_above_limit":
          "time above the force limit (s)", "tissue.peak_penetration": "peak penetration (m)"}
NETWORK_AXES = ("channel.preset", "network")


@dataclass
class SweepReport:
    figures: list[Path]
    markdown: Path
    league: str | None


def load_results(directory: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(sweep.json, columns as arrays) of a sweep folder; sync_rms added."""
    description = json.loads((directory / SWEEP_JSON).read_text())
    table = read_table(directory)
    columns = {name: np.asarray(table.column(name).to_pylist(), dtype=object) for name in table.column_names}
    joints = [f"sync_error.rms.{j}" for j in range(len(columns)) if f"sync_error.rms.{j}" in columns]
    if joints:
        squares = [np.asarray([np.nan if v is None else v for v in columns[name]], dtype=float) ** 2
                   for name in joints]
        columns["sync_rms"] = np.sqrt(sum(squares) / len(joints))
    return description, columns


def derived_definition(metric: str, columns: dict) -> str | None:
    """What a derived metric is, for the report: sync_rms over both of planar2's joints, or over n."""
    if metric != "sync_rms":
        return DERIVED.get(metric)
    joints = sum(1 for name in columns if name.startswith("sync_error.rms."))
    return DERIVED[metric] if joints == 2 else f"RMS sync error over the {joints} joints (rad; m for a slide joint)"


def numeric(values: np.ndarray) -> np.ndarray:
    return np.asarray([np.nan if v is None else float(v) for v in values], dtype=float)


def _is_numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values if v is not None)


def _axis_values(columns, name):
    return columns[name] if name in columns else None


def draw(directory: str | Path, metric: str = "sync_rms", fmt: str = "png") -> SweepReport:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from telesurg.outputs import atomic_path, write_text_atomic

    directory = Path(directory)
    description, columns = load_results(directory)
    if metric not in columns:
        raise ValueError(f"--metric {metric}: not a column of the results; e.g. sync_rms, tissue.peak_force, "
                         "energy.lowest_net_input")
    y = numeric(columns[metric])
    status = columns["status"]
    diverged = np.asarray([s != "ok" for s in status])
    axes = [a for a in description["axes"] if a["name"] in columns]
    num = [a for a in axes if _is_numeric(columns[a["name"]])]
    cat = [a for a in axes if not _is_numeric(columns[a["name"]])]
    label = LABELS.get(metric, metric)
    figures: list[Path] = []

    def save(fig, name: str) -> None:
        path = directory / f"{name}.{fmt}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight", format=fmt)
        plt.close(fig)
        figures.append(path)

    if len(num) >= 2:
        ax_x, ax_y = num[0]["name"], num[1]["name"]
        xs, ys = sorted(set(numeric(columns[ax_x]))), sorted(set(numeric(columns[ax_y])))
        grid = np.full((len(ys), len(xs)), np.nan)
        bad = np.zeros((len(ys), len(xs)), dtype=bool)
        cx, cy = numeric(columns[ax_x]), numeric(columns[ax_y])
        for i, vy in enumerate(ys):
            for j, vx in enumerate(xs):
                mask = (cx == vx) & (cy == vy)
                ok = mask & ~diverged
                if ok.any():
                    grid[i, j] = np.nanmean(y[ok])
                bad[i, j] = bool((mask & diverged).any())
        fig, ax = plt.subplots(figsize=(7.5, 5.2))
        positive = grid[np.isfinite(grid) & (grid > 0)]
        norm = matplotlib.colors.LogNorm(positive.min(), positive.max()) if positive.size and \
            positive.max() > 10 * positive.min() else None
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", norm=norm)
        fig.colorbar(image, ax=ax, label=label + " (mean of the runs that finished)")
        for i, j in zip(*np.nonzero(bad)):
            ax.plot(j, i, marker="x", color="red", markersize=12, markeredgewidth=2.5)
        ax.plot([], [], "x", color="red", markersize=10, markeredgewidth=2.5, label="a run diverged")
        ax.legend(loc="upper left", bbox_to_anchor=(1.25, 1.0))
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], rotation=45)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel(ax_x)
        ax.set_ylabel(ax_y)
        ax.set_title(f"stability map: {label}")
        save(fig, "stability_map")
    elif len(num) == 1:
        name = num[0]["name"]
        x = numeric(columns[name])
        groups = [(None, np.ones(len(x), dtype=bool))]
        if cat:
            groups = [(g, np.asarray([v == g for v in columns[cat[0]["name"]]])) for g in
                      sorted(set(columns[cat[0]["name"]]), key=str)]
        fig, ax = plt.subplots(figsize=(7.5, 4.5))
        for group, mask in groups:
            values = sorted(set(x[mask]))
            mean = [np.nanmean(y[mask & (x == v) & ~diverged]) if (mask & (x == v) & ~diverged).any() else np.nan
                    for v in values]
            low = [np.nanmin(y[mask & (x == v)]) for v in values]
            high = [np.nanmax(y[mask & (x == v)]) for v in values]
            line, = ax.plot(values, mean, marker="o", label=f"{cat[0]['name']} = {group}" if group else "mean")
            ax.fill_between(values, low, high, alpha=0.2, color=line.get_color(),
                            label="min-max over repeats" if group is None else None)
            for v in values:
                if (mask & (x == v) & diverged).any():
                    ax.plot(v, np.nanmax(y[mask & (x == v)]) if np.isfinite(y[mask & (x == v)]).any() else 0,
                            "x", color="red")
        ax.plot([], [], "x", color="red", label="a run diverged")
        ax.set_xlabel(name)
        ax.set_ylabel(label)
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
        ax.set_title(f"{label} against {name}")
        save(fig, "line")
    if cat:
        first = cat[0]["name"]
        second = cat[1]["name"] if len(cat) > 1 else None
        keys = sorted(set(columns[first]), key=str)
        groups = sorted(set(columns[second]), key=str) if second else [None]
        fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(keys) * max(1, len(groups)) ** 0.5), 4.8))
        width = 0.8 / len(groups)
        for gi, group in enumerate(groups):
            data, positions = [], []
            for ki, key in enumerate(keys):
                mask = np.asarray([v == key for v in columns[first]])
                if second:
                    mask &= np.asarray([v == group for v in columns[second]])
                values = y[mask & ~diverged & np.isfinite(y)]
                data.append(values if values.size else [np.nan])
                positions.append(ki + (gi - (len(groups) - 1) / 2) * width)
            colour = plt.cm.tab10(gi % 10)
            parts = ax.boxplot(data, positions=positions, widths=width * 0.8, patch_artist=True,
                               manage_ticks=False, medianprops={"color": "black"},
                               flierprops={"marker": ""})
            for box in parts["boxes"]:
                box.set_facecolor((*colour[:3], 0.25))
                box.set_edgecolor(colour)
            for x, values in zip(positions, data):  # every run, so a tight box is still seen
                offsets = np.linspace(-0.25, 0.25, len(values)) * width if len(values) > 1 else [0.0]
                ax.plot(np.asarray(offsets) + x, values, "o", color=colour, markersize=4, alpha=0.8)
            ax.plot([], [], "o", color=colour, label=f"{second} = {group}" if second else "runs that finished")
        ax.set_xticks(range(len(keys)), [str(k) for k in keys])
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
          ""]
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
    laws = columns["controller.law"]
    networks = columns[net_axis] if net_axis else np.asarray(["(as configured)"] * len(laws), dtype=object)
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
    for net in dict.fromkeys(networks):
        at = np.asarray([v == net for v in networks])
        entries = []
        for law in dict.fromkeys(laws[at]):
            mask = at & np.asarray([v == law for v in laws])
            ok = mask & ~diverged
            means = [float(np.nanmean(v[ok])) if ok.any() and np.isfinite(v[ok]).any() else math.nan
                     for v in (sync, peak)]
            worst = third[ok]
            means.append(float(reduce(worst)) if ok.any() and np.isfinite(worst).any() else math.nan)
            entries.append([law, int(mask.sum()), int((mask & diverged).sum()), *means])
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
