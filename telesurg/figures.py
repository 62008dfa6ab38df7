"""The paper's Figs. 4-9 and two of our own, drawn from a run's log with matplotlib.

Everything here reads a :class:`telesurg.mcaplog.StateLog`; nothing touches
the simulator, so a log sent by a colleague gives the same figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")  # headless: no display on servers and CI

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from telesurg.dynamics import theta_from_masses  # noqa: E402
from telesurg.mcaplog import StateLog  # noqa: E402
from telesurg.metrics import delayed  # noqa: E402
from telesurg.outputs import atomic_path  # noqa: E402

Format = Literal["png", "svg", "pdf"]
FIGURE_SIZE = (7.0, 4.2)  # in
DPI = 120  # PNG: 840 x 504 px
MASTER, SLAVE = "#1f5fa8", "#c8412d"
STYLE = {
    "axes.grid": True, "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False,
    "font.size": 9, "axes.titlesize": 10, "legend.fontsize": 8, "legend.frameon": False,
    "lines.linewidth": 1.4,
}

FIGURES = {
    "fig4_positions": "Fig. 4: master and slave joint positions",
    "fig5_position_error": "Fig. 5: position error",
    "fig6_velocities": "Fig. 6: joint velocities",
    "fig7_velocity_error": "Fig. 7: velocity error",
    "fig8_forces": "Fig. 8: operator and environment forces",
    "fig9_parameters": "Fig. 9: parameter estimates",
    "tip_paths": "Tip paths in the arm's plane",
    "tissue_hysteresis": "Tissue force against penetration",
}


def _joint_pair(log: StateLog, title: str, master: np.ndarray, slave: np.ndarray, unit: str):
    fig, axes = plt.subplots(2, 1, figsize=FIGURE_SIZE, sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(log.t, master[:, j], color=MASTER, label=f"master $q_{j + 1}$")
        ax.plot(log.t, slave[:, j], color=SLAVE, linestyle="--", label=f"slave $q_{j + 1}$")
        ax.set_ylabel(f"joint {j + 1} ({unit})")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _errors(log: StateLog, title: str, error: np.ndarray, unit: str, symbol: str):
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    for j, color in enumerate((MASTER, SLAVE)):
        ax.plot(log.t, error[:, j], color=color, label=f"{symbol}$_{j + 1}$")
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"error ({unit})")
    ax.legend(loc="upper right")
    ax.set_title(title)
    return fig


def velocity_error(log: StateLog) -> np.ndarray:
    """q_master'(t - T_f) - q_slave'(t), the velocity analogue of sync_error (rad/s)."""
    forward = log.scenario().channel.forward_delay
    return delayed(log.t, log["master.dq"], forward) - log["slave.dq"]


def _forces(log: StateLog, title: str):
    fig, axes = plt.subplots(2, 1, figsize=FIGURE_SIZE, sharex=True)
    for j, (ax, axis) in enumerate(zip(axes, ("horizontal", "vertical"))):
        ax.plot(log.t, log["operator_force"][:, j], color=MASTER, label=f"$f_{{h{j + 1}}}$ operator")
        ax.plot(log.t, log["tissue_force"][:, j], color=SLAVE, linestyle="--",
                label=f"$f_{{c{j + 1}}}$ environment")
        ax.set_ylabel(f"{axis} (N)")
        ax.legend(loc="best")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _parameters(log: StateLog, title: str):
    scenario = log.scenario()
    fig, axes = plt.subplots(1, 2, figsize=FIGURE_SIZE, sharey=True)
    colors = ("#1f5fa8", "#c8412d", "#3a8f3a")
    for ax, side in zip(axes, ("master", "slave")):
        arm = getattr(scenario, side)
        true = theta_from_masses(arm.m1, arm.m2, arm.l1, arm.l2)
        estimate = log[f"{side}.theta_hat"]
        for i, color in enumerate(colors):
            ax.plot(log.t, estimate[:, i], color=color, label=rf"$\hat\theta_{i + 1}$")
            ax.axhline(true[i], color=color, linestyle="--", linewidth=1.0, label=rf"$\theta_{i + 1}$ true")
        ax.set_title(side)
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel(r"estimate (kg m$^2$)")
    axes[1].legend(loc="upper right", ncol=2)
    fig.suptitle(title)
    return fig


def _tip_paths(log: StateLog, title: str):
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    for side, color in (("master", MASTER), ("slave", SLAVE)):
        tip = log[f"{side}.tip"]
        ax.plot(tip[:, 0], tip[:, 1], color=color, label=f"{side} tip")
        ax.plot(*tip[0], "o", color=color, markersize=5, label=f"{side} start")
        ax.plot(*tip[-1], "s", color=color, markersize=5, label=f"{side} end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("horizontal, from the shoulder (m)")
    ax.set_ylabel("vertical (m)")
    ax.legend(loc="best", ncol=3)
    ax.set_title(title)
    return fig


def penetration(log: StateLog) -> tuple[np.ndarray, str]:
    """What the tissue's vertical deformation is, and its axis label (m, > 0 pressing in).

    Unilateral contact: the logged penetration, the beating surface's height
    minus the tip's. Attached contact: the deformation, the tip's downward
    displacement from its start (the tissue follows the tip both ways, so it
    can be negative: the tissue is then pulled up).
    """
    if "penetration" in log.fields:
        return log["penetration"], "penetration, surface minus tip height (mm)"
    y = log["slave.tip"][:, 1]
    return y[0] - y, "deformation, the attached tip's downward displacement (mm)"


def _hysteresis(log: StateLog, title: str):
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    depth, label = penetration(log)
    depth = depth * 1e3
    force = -log["tissue_force"][:, 1]  # the tissue's push back on the tip, up positive
    points = ax.scatter(depth, force, c=log.t, s=3, cmap="viridis", label="samples, coloured by time")
    ax.plot(depth, force, color="0.5", linewidth=0.5, alpha=0.6, label="trajectory")
    fig.colorbar(points, ax=ax, label="time (s)")
    ax.legend(loc="upper left")
    ax.set_xlabel(label)
    ax.set_ylabel("tissue normal force on the tip (N)")
    ax.set_title(title)
    return fig


def draw_figures(log: StateLog, out_dir: str | Path, fmt: Format = "png") -> list[Path]:
    """Write every figure of FIGURES into out_dir; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    makers = {
        "fig4_positions": lambda t: _joint_pair(log, t, log["master.q"], log["slave.q"], "rad"),
        "fig5_position_error": lambda t: _errors(log, t, log["sync_error"], "rad", "$e$"),
        "fig6_velocities": lambda t: _joint_pair(log, t, log["master.dq"], log["slave.dq"], "rad/s"),
        "fig7_velocity_error": lambda t: _errors(log, t, velocity_error(log), "rad/s", r"$\dot e$"),
        "fig8_forces": lambda t: _forces(log, t),
        "fig9_parameters": lambda t: _parameters(log, t),
        "tip_paths": lambda t: _tip_paths(log, t),
        "tissue_hysteresis": lambda t: _hysteresis(log, t),
    }
    paths = []
    with plt.rc_context(STYLE):
        for name, title in FIGURES.items():
            fig = makers[name](title)
            try:
                fig.tight_layout()
                path = out / f"{name}.{fmt}"
                _save(fig, path, fmt)
            finally:
                plt.close(fig)
            paths.append(path)
    return paths


def draw_delay_sweep(curves: dict[float, tuple[np.ndarray, np.ndarray]], ultimate: dict[float, float],
                     path: str | Path) -> Path:
    """Theorem 1: |X(t)| for each delay, log scale, with its measured ultimate bound dashed."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=FIGURE_SIZE)
        try:
            cmap = plt.get_cmap("viridis")
            for i, (delay, (t, norm)) in enumerate(sorted(curves.items())):
                color = cmap(i / max(len(curves) - 1, 1))
                ax.semilogy(t, norm, color=color, label=f"T = {delay:g} s")
                ax.axhline(ultimate[delay], color=color, linestyle="--", linewidth=0.9)
            ax.set_xlabel("time (s)")
            ax.set_ylabel(r"$\|\bar X(t)\|$ (rad, rad/s)")
            ax.set_title("Theorem 1: state norm per delay; dashed, sup over the last 5 s")
            ax.legend(loc="upper right", ncol=2)
            fig.tight_layout()
            _save(fig, Path(path), Path(path).suffix.lstrip(".") or "png")
        finally:
            plt.close(fig)
    return Path(path)


def _save(fig, path: Path, fmt: str) -> None:
    """Write a figure under a temporary name and rename it: path is never a half-written file."""
    with atomic_path(path) as partial:
        fig.savefig(partial, dpi=DPI, format=fmt)
