"""The paper's Figs. 4-9 and four of our own, drawn from a run's log with matplotlib.

Ours: the tip paths, the tissue's force against its deformation (attached) or
penetration (unilateral), the tissue force ``|F_e|`` against metrics.force_limit
(with the penetration in unilateral contact), and the network's sample ages
with the lost packets marked. Fig. 9 (parameter estimates) is drawn only for
a law that logs theta_hat (the adaptive one).

A task-space run (MODELS.md 8: task_pf, task_pp, task_wave) couples two
different arms at their tips: its joint figures draw each side with its own
joints and units, the joint errors (Figs. 5 and 7, which compare joints) give
way to TASK_FIGURES (the tip against its target p*, the tracking and
orientation errors; the rendered force F_m against -k_f R^T F_e), and the
clutch's pressed intervals are shaded on every plot against time.

A law with an energy book (MODELS.md 9.1: pd, passive_pd, wave, tdpa,
energy_tank, four_channel, mmt) logs it, and gets PASSIVITY_FIGURES' energy
book at each side's port (with energy_tank's two tanks); an mmt run also gets
the slave's tissue estimate against the tissue's true values (MODELS.md 9.5).

Everything here reads a :class:`telesurg.mcaplog.StateLog` (and the scenario
it holds); nothing touches the simulator, so a log sent by a colleague gives
the same figures.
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
    "tissue_hysteresis": "Tissue force against deformation or penetration",
    "tissue_force": "Tissue force |F_e| against the force limit",
    "network_ages": "Network: sample ages, lost packets marked",
}
#: A task-space run's own figures (MODELS.md 8), drawn instead of Figs. 5 and 7.
TASK_FIGURES = {
    "task_tracking": "Task space: the slave tip against its target p*",
    "task_feedback": "Force feedback: F_m against -k_f R^T F_e",
}
#: A law's own figures, each drawn when the log holds what it plots (MODELS.md 9), after the rest.
PASSIVITY_FIGURES = {
    "energy": "Energy book at each side's port",
    "mmt_estimate": "MMT: the slave's estimate of the tissue",
}
BOOK_SIDES = ("master", "slave")
BOOK_FIELDS = tuple(f"energy.{side}_{name}" for side in BOOK_SIDES for name in ("in", "out", "dissipated"))
TANK_FIELDS = ("tank.master", "tank.slave")
MMT_FIELDS = ("mmt.stiffness", "mmt.damping", "mmt.samples")
LIMIT, LOST = "#b8860b", "#7a1fa2"
CLUTCH = "0.55"  # the clutch's pressed intervals, shaded
#: Figures whose x axis is not time: no clutch shading.
NOT_AGAINST_TIME = ("tip_paths", "tissue_hysteresis")


def joint_units(log: StateLog, unit: str, side: str = "slave") -> list[str]:
    """Each joint's unit on one side: ``unit`` (rad, rad/s), or its metric twin for a slide joint of an
    MJCF arm."""
    from telesurg.arms.binding import bind

    return list(bind(log.scenario(), side).file.units(unit))


def task_space(log: StateLog) -> bool:
    """Whether the log's run used a task-space law (MODELS.md 8): its arms are coupled at their tips."""
    return log.scenario().task_space and "task.target" in log.fields


def clutch_intervals(log: StateLog) -> list[tuple[float, float]]:
    """The logged intervals with the clutch pressed (task.clutch = 1), each from its first pressed
    sample to the next sample released (or the log's end)."""
    if "task.clutch" not in log.fields:
        return []
    pressed = np.asarray(log["task.clutch"]).reshape(-1) != 0
    edges = np.flatnonzero(np.diff(np.concatenate(([0], pressed.astype(np.int8), [0]))))
    t = log.t
    return [(float(t[a]), float(t[min(b, len(t) - 1)])) for a, b in zip(edges[::2], edges[1::2])]


def shade_clutch(ax, intervals: list[tuple[float, float]], label: bool = False) -> None:
    """Shade the clutch's pressed intervals on an axis against time."""
    for i, (t0, t1) in enumerate(intervals):
        ax.axvspan(t0, t1, color=CLUTCH, alpha=0.18, linewidth=0,
                   label="clutch pressed" if label and i == 0 else None)


def force_scale(log: StateLog) -> float:
    """k_f,eff of a task-space run: teleop.scale for task_wave, else force_scale (default 1/scale),
    as summary.json's task.force_scale."""
    s = log.scenario()
    return s.teleop.scale if s.controller.law == "task_wave" else s.teleop.resolved_force_scale


def _joint_pair(log: StateLog, title: str, master: np.ndarray, slave: np.ndarray, unit: str):
    if task_space(log) or master.shape[1] != slave.shape[1]:
        return _joint_sides(log, title, master, slave, unit)
    n = master.shape[1]
    units = joint_units(log, unit)
    if n == 2:
        fig, axes = plt.subplots(2, 1, figsize=FIGURE_SIZE, sharex=True)
        axes = list(axes)
    else:  # an MJCF arm: a grid of its joints, two columns
        rows = -(-n // 2)
        fig, grid = plt.subplots(rows, 2, figsize=(FIGURE_SIZE[0], 1.3 * rows + 0.6), sharex=True,
                                 squeeze=False)
        axes = [grid[j // 2, j % 2] for j in range(n)]
        if n % 2:
            grid[-1, -1].axis("off")
    for j, ax in enumerate(axes):
        ax.plot(log.t, master[:, j], color=MASTER, label=f"master $q_{{{j + 1}}}$")
        ax.plot(log.t, slave[:, j], color=SLAVE, linestyle="--", label=f"slave $q_{{{j + 1}}}$")
        ax.set_ylabel(f"joint {j + 1} ({units[j]})")
        if n == 2 or j == 0:
            ax.legend(loc="upper right")
    for ax in axes[-2:]:
        ax.set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _joint_sides(log: StateLog, title: str, master: np.ndarray, slave: np.ndarray, unit: str):
    """Two different arms (a task-space run): the master's joints in the left column, the slave's in the
    right, each with its own count, names and units, each column filling the height."""
    from telesurg.arms.binding import bind

    scenario = log.scenario()
    rows = max(master.shape[1], slave.shape[1])
    fig = plt.figure(figsize=(FIGURE_SIZE[0], 0.95 * rows + 0.8), layout="constrained")
    columns = fig.subfigures(1, 2, wspace=0.04)
    symbol = r"\dot q" if "/s" in unit else "q"
    for sub, (side, values, color) in zip(columns, (("master", master, MASTER), ("slave", slave, SLAVE))):
        units, names = joint_units(log, unit, side), bind(scenario, side).file.joint_names
        n = values.shape[1]
        axes = sub.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
        for j, ax in enumerate(axes):
            ax.plot(log.t, values[:, j], color=color, linewidth=1.1)
            ax.set_title(f"{j + 1}: {names[j] if j < len(names) else 'joint'}", loc="left", fontsize=7,
                         pad=2, color="0.3")
            ax.set_ylabel(f"${symbol}_{{{j + 1}}}$ ({units[j]})", fontsize=8)
            ax.tick_params(labelsize=7)
        axes[-1].set_xlabel("time (s)")
        sub.suptitle(f"{side}: {describe_arm(scenario, side)}, {n} joints", fontsize=9)
    fig.suptitle(title)
    return fig


def describe_arm(scenario, side: str) -> str:
    """A side's arm for a figure's title: its name, or an arm file's file name."""
    name = getattr(scenario, side).arm
    return Path(name).name if name.lower().endswith(".xml") else name


def _errors(log: StateLog, title: str, error: np.ndarray, unit: str, symbol: str):
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    n = error.shape[1]
    colors = (MASTER, SLAVE) if n == 2 else [plt.get_cmap("tab10")(j % 10) for j in range(n)]
    for j, color in enumerate(colors):
        ax.plot(log.t, error[:, j], color=color, label=f"{symbol}$_{{{j + 1}}}$")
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
    dims = log["operator_force"].shape[1]
    names = ("horizontal", "vertical") if dims == 2 else ("x", "y", "z (up)")
    fig, axes = plt.subplots(dims, 1, figsize=(FIGURE_SIZE[0], FIGURE_SIZE[1] * dims / 2), sharex=True)
    for j, (ax, axis) in enumerate(zip(axes, names)):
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
    if scenario.master.arm != "planar2":
        return _link_masses(log, title)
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


def _link_masses(log: StateLog, title: str):
    """An MJCF arm's theta holds 10 parameters per link: the masses are the ones a reader follows."""
    from telesurg.arms.binding import bind

    scenario = log.scenario()
    fig, axes = plt.subplots(1, 2, figsize=FIGURE_SIZE, sharey=True)
    for ax, side in zip(axes, ("master", "slave")):
        true = np.asarray(bind(scenario, side).true_theta)
        estimate = log[f"{side}.theta_hat"]
        links = (estimate.shape[1] - log[f"{side}.q"].shape[1]) // 10
        for b in range(links):
            color = plt.get_cmap("tab10")(b % 10)
            ax.plot(log.t, estimate[:, 10 * b], color=color, label=rf"$\hat m_{{{b + 1}}}$")
            ax.axhline(true[10 * b], color=color, linestyle="--", linewidth=0.8)
        ax.set_title(f"{side}: link masses (dashed: the arm file's)")
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel("estimate (kg)")
    axes[1].legend(loc="upper right", ncol=2, fontsize=7)
    fig.suptitle(title + ": the masses among theta's 10 per link")
    return fig


def _tip_paths(log: StateLog, title: str):
    if task_space(log):
        return _task_tip_paths(log, title)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    spatial = log["master.tip"].shape[1] == 3
    vertical = 2 if spatial else 1  # an MJCF arm's tip is (x, y, z): drawn in the world's x-z plane
    for side, color in (("master", MASTER), ("slave", SLAVE)):
        tip = log[f"{side}.tip"][:, [0, vertical]]
        ax.plot(tip[:, 0], tip[:, 1], color=color, label=f"{side} tip")
        ax.plot(*tip[0], "o", color=color, markersize=5, label=f"{side} start")
        ax.plot(*tip[-1], "s", color=color, markersize=5, label=f"{side} end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, from the mount (m)" if spatial else "horizontal, from the shoulder (m)")
    ax.set_ylabel("z, vertical (m)" if spatial else "vertical (m)")
    ax.legend(loc="best", ncol=3)
    ax.set_title(title)
    return fig


def _task_tip_paths(log: StateLog, title: str):
    """Two arms apart, at different scales: each tip's path from its start in the world's x-z plane (mm),
    the master's mapped as the slave's target is, s R (p_m - p_m(0)), with the target p* beside them."""
    s = log.scenario()
    registration = np.asarray(s.teleop.registration, dtype=float)
    master = s.teleop.scale * (log["master.tip"] - log["master.tip"][0]) @ registration.T
    slave = log["slave.tip"] - log["slave.tip"][0]
    target = log["task.target"] - log["slave.tip"][0]
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    for path, color, style, label in ((master, MASTER, "-", f"master tip, {s.teleop.scale:g} R (p_m - p_m(0))"),
                                      (target, "0.45", ":", "target p* - p_s(0)"),
                                      (slave, SLAVE, "--", "slave tip, p_s - p_s(0)")):
        xz = path[:, [0, 2]] * 1e3
        ax.plot(xz[:, 0], xz[:, 1], color=color, linestyle=style, label=label)
        ax.plot(*xz[-1], "s", color=color, markersize=5)
    ax.plot(0.0, 0.0, "o", color="0.2", markersize=5, label="start (squares: ends)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x, from the start (mm)")
    ax.set_ylabel("z, vertical, from the start (mm)")
    ax.legend(loc="best", fontsize=7)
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
    tip = log["slave.tip"]
    y = tip[:, tip.shape[1] - 1]  # the vertical: planar2's y, an MJCF arm's z
    return y[0] - y, "deformation, the attached tip's downward displacement (mm)"


def unilateral(log: StateLog) -> bool:
    """Whether the log's run had unilateral contact (its penetration is logged)."""
    return "penetration" in log.fields


def hysteresis_title(log: StateLog) -> str:
    """The hysteresis figure's title: force against penetration (unilateral) or deformation (attached)."""
    return ("Tissue force against penetration (unilateral contact)" if unilateral(log) else
            "Tissue force against deformation (attached tissue)")


def _hysteresis(log: StateLog, title: str):
    title = hysteresis_title(log)
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    depth, label = penetration(log)
    depth = depth * 1e3
    force = log["tissue_force"]
    if force.shape[1] == 3 and unilateral(log):  # along the surface's normal
        normal = np.asarray(log.scenario().tissue.normal, dtype=float)
        force = -(force @ (normal / np.linalg.norm(normal)))
    else:
        force = -force[:, force.shape[1] - 1]  # the tissue's push back on the tip, up positive
    points = ax.scatter(depth, force, c=log.t, s=3, cmap="viridis", label="samples, coloured by time")
    ax.plot(depth, force, color="0.5", linewidth=0.5, alpha=0.6, label="trajectory")
    fig.colorbar(points, ax=ax, label="time (s)")
    ax.legend(loc="upper left")
    ax.set_xlabel(label)
    ax.set_ylabel("tissue normal force on the tip (N)")
    ax.set_title(title)
    return fig


def force_magnitude(log: StateLog) -> np.ndarray:
    """``|F_e|`` per logged sample (N), the Euclidean norm of the 2-vector (MODELS.md 6)."""
    return np.linalg.norm(log["tissue_force"], axis=1)


def _tissue_force(log: StateLog, title: str):
    s = log.scenario()
    limit = s.metrics.force_limit
    force = force_magnitude(log)
    contact = unilateral(log)
    fig, axes = plt.subplots(2 if contact else 1, 1, figsize=FIGURE_SIZE, sharex=True, squeeze=False)
    ax = axes[0, 0]
    ax.plot(log.t, force, color=SLAVE, label=r"$|F_e|$")
    ax.axhline(limit, color=LIMIT, linestyle="--", linewidth=1.1, label=f"force limit {limit:g} N")
    ax.fill_between(log.t, limit, force, where=force > limit, color=SLAVE, alpha=0.15, linewidth=0,
                    label="above the limit")
    above = float(np.sum(force[:-1] > limit)) / s.simulation.log_rate  # the samples' share of the run
    ax.set_ylabel("tissue force (N)")
    ax.set_title(f"{title}: peak {force.max():.3g} N, about {above:.3g} s above the limit", fontsize=9)
    ax.legend(loc="best")
    if contact:
        depth = log["penetration"] * 1e3
        bx = axes[1, 0]
        bx.plot(log.t, depth, color=MASTER, label="penetration, surface minus tip")
        bx.fill_between(log.t, 0.0, depth, where=depth > 0, color=MASTER, alpha=0.15, linewidth=0,
                        label="in contact")
        bx.axhline(0.0, color="0.4", linewidth=0.8)
        bx.set_ylabel("penetration (mm)")
        bx.legend(loc="best")
    axes[-1, 0].set_xlabel("time (s)")
    return fig


def lost_packet_times(log: StateLog, direction: str) -> np.ndarray | None:
    """Send times (s) of the packets lost in one direction, from the scenario's draws (MODELS.md 2,
    telesurg.network.draws); None when they cannot be known (a channel of the user's own)."""
    from telesurg.network.draws import packet_draws
    from telesurg.scenario import is_import_path

    s = log.scenario()
    c = s.channel
    if is_import_path(c.model):
        return None
    if not c.random:
        return np.zeros(0)
    dt = s.simulation.timestep
    period = round(c.send_period / dt) if c.send_period is not None else 1
    packets = s.steps // period + 1
    draws = packet_draws(c, direction, packets)
    if c.trace_ms(direction):  # a trace is cycled over the packets
        draws = np.resize(draws, packets)
    return np.flatnonzero(np.isnan(draws)) * period * dt


def _network(log: StateLog, title: str):
    s = log.scenario()
    fig, axes = plt.subplots(2, 1, figsize=FIGURE_SIZE, sharex=True)
    for ax, direction, color in zip(axes, ("forward", "backward"), (MASTER, SLAVE)):
        key = f"{direction}_age"
        arrow = "master to slave" if direction == "forward" else "slave to master"
        if key in log.fields:
            ax.plot(log.t, log[key] * 1e3, color=color, linewidth=0.9, label=f"{direction} ({arrow}) sample age")
        else:
            ax.text(0.5, 0.5, "this log holds no sample ages", transform=ax.transAxes, ha="center")
        base = getattr(s.channel, f"{direction}_delay")
        if not s.channel.trace_ms(direction):
            ax.axhline(base * 1e3, color="0.4", linestyle="--", linewidth=0.8, label=f"base delay {base * 1e3:g} ms")
        lost = lost_packet_times(log, direction)
        if lost is not None and lost.size:
            lost = lost[lost <= log.t[-1]]
            ax.plot(lost, np.zeros_like(lost), "|", color=LOST, markersize=9, markeredgewidth=0.8,
                    label=f"lost packets ({lost.size})")
        elif lost is None:
            ax.text(0.99, 0.04, "losses of a custom channel are not known", transform=ax.transAxes,
                    ha="right", fontsize=7, color="0.4")
        elif not s.channel.random:
            ax.text(0.99, 0.04, "no loss model: every packet arrives", transform=ax.transAxes,
                    ha="right", fontsize=7, color="0.4")
        else:
            ax.text(0.99, 0.04, "no packet lost", transform=ax.transAxes, ha="right", fontsize=7, color="0.4")
        ax.set_ylabel("age (ms)")
        top = max(ax.get_ylim()[1], 1e-3)
        ax.set_ylim(-0.06 * top, 1.4 * top)  # headroom for the legend
        ax.legend(loc="upper right", ncol=3, fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _span_at_least(ax, span: float) -> None:
    """Widen an axis's y range to at least ``span`` about its middle: a still coordinate reads as still,
    not as magnified noise."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def _task_tracking(log: StateLog, title: str):
    """Left: the slave tip p_s against its target p* per world axis (mm). Right: |e_p| (mm), the
    orientation error (deg) and the RCM's drift (mm)."""
    intervals = clutch_intervals(log)
    tip, target = log["slave.tip"] * 1e3, log["task.target"] * 1e3
    error = np.linalg.norm(log["sync_error"], axis=1) * 1e3
    orientation = np.degrees(np.asarray(log["task.orientation_error"]).reshape(-1))
    drift = np.asarray(log["task.rcm_drift"]).reshape(-1) * 1e3
    fig, grid = plt.subplots(3, 2, figsize=(FIGURE_SIZE[0] * 1.15, 6.2), sharex=True)
    for j, axis in enumerate(("x", "y", "z (up)")):
        ax = grid[j, 0]
        shade_clutch(ax, intervals, label=j == 0)
        ax.plot(log.t, target[:, j], color=MASTER, label="target $p^*$")
        ax.plot(log.t, tip[:, j], color=SLAVE, linestyle="--", label="slave tip $p_s$")
        ax.set_ylabel(f"{axis} (mm)")
        _span_at_least(ax, 2.0)
        ax.ticklabel_format(axis="y", useOffset=False)
        if j == 0:
            ax.legend(loc="best", fontsize=7)
    panels = ((error, r"$|e_p| = |p^* - p_s|$ (mm)", SLAVE, "tracking error"),
              (orientation, "orientation error (deg)", MASTER,
               rf"angle of $R_s^T R^*$, peak {orientation.max():.3g} deg" if orientation.size else ""),
              (drift, "RCM drift (mm)", "0.3",
               f"the RCM's distance from the shaft axis, peak {drift.max():.2g} mm" if drift.size else ""))
    for ax, (values, label, color, legend) in zip(grid[:, 1], panels):
        shade_clutch(ax, intervals)
        ax.plot(log.t, values, color=color, label=legend)
        ax.set_ylabel(label)
        ax.set_ylim(bottom=0.0, top=max(ax.get_ylim()[1], 1e-3) * 1.15)
        ax.legend(loc="upper right", fontsize=7)
    for ax in grid[-1]:
        ax.set_xlabel("time (s)")
    grid[0, 0].set_title("tip against target, world axes from the slave's mount", fontsize=9)
    rms = float(np.sqrt(np.mean(error * error))) if error.size else float("nan")
    grid[0, 1].set_title(f"errors: rms $|e_p|$ {rms:.3g} mm, peak {error.max():.3g} mm", fontsize=9)
    scale = log.scenario().teleop.scale
    fig.suptitle(f"{title} (motion scale {scale:g})")
    return fig


def _task_feedback(log: StateLog, title: str):
    """Per world axis of the master: the force it renders F_m against -k_f R^T F_e (= F_m less the
    logged feedback error), then the error's magnitude."""
    s = log.scenario()
    intervals = clutch_intervals(log)
    rendered = log["task.feedback_force"]
    error = log["task.feedback_error"]
    wanted = rendered - error  # -k_f R^T F_e,h: feedback_error = F_m + k_f R^T F_e,h
    k_f = force_scale(log)
    wave = s.controller.law == "task_wave"  # its two-port's own scaling: k_f,eff = s (MODELS.md 8)
    k_name = "k_{f,eff}" if wave else "k_f"
    fig, axes = plt.subplots(4, 1, figsize=(FIGURE_SIZE[0], 6.2), sharex=True)
    for j, axis in enumerate(("x", "y", "z (up)")):
        ax = axes[j]
        shade_clutch(ax, intervals, label=j == 0)
        ax.plot(log.t, wanted[:, j], color=SLAVE, label=rf"$-{k_name} R^T F_e$, the scaled tissue force")
        ax.plot(log.t, rendered[:, j], color=MASTER, linestyle="--", label="$F_m$, rendered at the handle")
        ax.set_ylabel(f"{axis} (N)")
        _span_at_least(ax, 0.2)
        if j == 0:  # above the plot: the forces fill it
            ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, fontsize=7, borderaxespad=0.2)
    magnitude = np.linalg.norm(error, axis=1)
    ax = axes[-1]
    shade_clutch(ax, intervals)
    rms = float(np.sqrt(np.mean(magnitude * magnitude))) if magnitude.size else float("nan")
    ax.plot(log.t, magnitude, color="0.25",
            label=rf"$|F_m + {k_name} R^T F_e|$: rms {rms:.3g} N, peak {magnitude.max():.3g} N")
    ax.set_ylabel("error (N)")
    ax.set_ylim(bottom=0.0, top=max(ax.get_ylim()[1], 1e-3) * 1.15)
    ax.legend(loc="upper right", fontsize=7)
    ax.set_xlabel("time (s)")
    off = "; force feedback off: $F_m$ = 0" if not s.teleop.force_feedback else ""
    fig.suptitle(f"{title}, ${k_name}$ = {'s = ' if wave else ''}{k_f:.3g}{off}")
    return fig


def has_energy_book(log: StateLog) -> bool:
    """Whether the log holds an energy book (MODELS.md 9.1): what energy.png plots."""
    return all(name in log.fields for name in BOOK_FIELDS)


def has_tanks(log: StateLog) -> bool:
    """Whether the log holds energy_tank's two tanks (MODELS.md 9.3)."""
    return all(name in log.fields for name in TANK_FIELDS)


def has_mmt_estimate(log: StateLog) -> bool:
    """Whether the log holds mmt's tissue estimate (MODELS.md 9.5): what mmt_estimate.png plots."""
    return all(name in log.fields for name in MMT_FIELDS)


def mmt_truth(scenario) -> tuple[float | None, float | None]:
    """The tissue's true (k, b) that mmt's Kelvin-Voigt estimate can be held against, as summary.json's
    "mmt" gives them: elastic has k, kelvin_voigt k and b; another model neither (None)."""
    t = scenario.tissue
    config = t.model_config()
    k = float(config.stiffness) if t.model in ("elastic", "kelvin_voigt") else None
    b = float(config.damping) if t.model == "kelvin_voigt" else None
    return k, b


def _outside_legend(ax, **kwargs) -> None:
    """A legend right of the axes, clear of the data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)


BOOK_LINES = (("in", "E_{in}", "energy in", "#2a7f3f", "-"),
              ("out", "E_{out}", "energy out", "#c8412d", "--"),
              ("dissipated", "D", "dissipated", "0.35", ":"))


def _energy(log: StateLog, title: str):
    """One panel per side: the cumulative E_in, E_out and dissipated energy at its port (J); then, for
    energy_tank, both tanks H_m, H_s against H_min (dashed) and H_max (dotted)."""
    s = log.scenario()
    tanks = has_tanks(log)
    fig, axes = plt.subplots(3 if tanks else 2, 1, figsize=(FIGURE_SIZE[0], 6.2 if tanks else FIGURE_SIZE[1]),
                             sharex=True, layout="constrained")
    for ax, side in zip(axes, BOOK_SIDES):
        finals = []
        for name, symbol, words, color, style in BOOK_LINES:
            values = np.asarray(log[f"energy.{side}_{name}"], dtype=float).reshape(-1)
            ax.plot(log.t, values, color=color, linestyle=style, label=f"${symbol}$, {words}")
            finals.append(f"${symbol}$ {values[-1]:.3g} J" if values.size else f"${symbol}$ n/a")
        top = max(ax.get_ylim()[1], 1e-6)
        ax.set_ylim(-0.03 * top, top)  # a book starts at 0: its lines clear of the axis
        ax.set_ylabel("energy (J)")
        ax.set_title(f"{side} port, cumulative; at t = {log.t[-1]:.3g} s: " + ", ".join(finals),
                     loc="left", fontsize=9)
        _outside_legend(ax)
    if tanks:
        ax = axes[2]
        config = getattr(s.controller, s.controller.law)  # energy_tank or task_tank
        for side, color, style in (("master", MASTER, "-"), ("slave", SLAVE, "--")):
            symbol = "H_m" if side == "master" else "H_s"
            ax.plot(log.t, np.asarray(log[f"tank.{side}"]).reshape(-1), color=color, linestyle=style,
                    label=f"${symbol}$, {side} tank")
        ax.axhline(config.tank_min, color=LIMIT, linestyle="--", linewidth=1.1,
                   label=f"$H_{{min}}$ = {config.tank_min:g} J")
        ax.axhline(config.tank_max, color="0.45", linestyle=":", linewidth=1.0,
                   label=f"$H_{{max}}$ = {config.tank_max:g} J")
        lowest = {side: float(np.min(log[f"tank.{side}"])) for side in BOOK_SIDES}
        lo, hi = min(0.0, *lowest.values()), max(ax.get_ylim()[1], config.tank_max)
        ax.set_ylim(lo - 0.05 * (hi - lo), hi)  # H_min near 0 drawn clear of the axis
        ax.set_ylabel("tank energy (J)")
        ax.set_title(f"energy tanks: lowest master {lowest['master']:.3g} J, slave {lowest['slave']:.3g} J",
                     loc="left", fontsize=9)
        _outside_legend(ax)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{title} ({s.controller.law}; MODELS.md 9.1)")
    return fig


def _mmt_estimate(log: StateLog, title: str):
    """The slave's estimate of the tissue (MODELS.md 9.5): k and b against the true values (dashed, where the
    tissue's model has them), then the contact samples taken against min_samples. Shaded: before the
    model is valid (fewer samples than min_samples, or k <= 0), when the master renders nothing."""
    s = log.scenario()
    true_k, true_b = mmt_truth(s)
    k = np.asarray(log["mmt.stiffness"], dtype=float).reshape(-1)
    b = np.asarray(log["mmt.damping"], dtype=float).reshape(-1)
    samples = np.asarray(log["mmt.samples"], dtype=float).reshape(-1)
    config = getattr(s.controller, s.controller.law)  # mmt or task_mmt
    least = config.min_samples
    valid = (samples >= least) & (k > 0.0)
    start = float(log.t[int(np.argmax(valid))]) if valid.any() else None
    fig, axes = plt.subplots(3, 1, figsize=(FIGURE_SIZE[0], 6.2), sharex=True, layout="constrained")
    panels = ((axes[0], k, true_k, "k", "stiffness", "N/m", MASTER),
              (axes[1], b, true_b, "b", "damping", "N s/m", SLAVE))
    for ax, values, true, symbol, name, unit, color in panels:
        if start is None or start > log.t[0]:
            ax.axvspan(log.t[0], log.t[-1] if start is None else start, color="0.55", alpha=0.15, linewidth=0,
                       label="model not valid yet")
        ax.plot(log.t, values, color=color, label=rf"$\hat {symbol}$, estimate")
        if true is not None:
            ax.axhline(true, color="0.2", linestyle="--", linewidth=1.0, label=f"${symbol}$ true: {true:.4g} {unit}")
        _robust_limits(ax, values[valid] if valid.any() else values, true)
        ax.set_ylabel(f"{name} ({unit})")
        final = f"{values[-1]:.4g} {unit}" if values.size else "n/a"
        if true is None:
            error = f" (the {s.tissue.model} tissue has no true {name})"
        else:
            error = f", relative error {(values[-1] - true) / true:+.2%}" if true and values.size else ""
        ax.set_title(f"{name} ${symbol}$: final {final}{error}", loc="left", fontsize=9)
        _outside_legend(ax)
    ax = axes[2]
    ax.plot(log.t, samples, color="0.25", label="contact samples")
    ax.axhline(least, color=LIMIT, linestyle="--", linewidth=1.0, label=f"min_samples = {least:g}")
    ax.set_ylim(bottom=0.0, top=max(ax.get_ylim()[1], 1.0))
    ax.set_ylabel("samples (physics steps)")
    valid_text = f"valid from t = {start:.3g} s" if start is not None else "never valid"
    ax.set_title(f"estimator: {int(samples[-1]) if samples.size else 0:,} samples in contact "
                 f"(|F_e| > {config.contact_force:g} N), {valid_text}", loc="left", fontsize=9)
    _outside_legend(ax)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{title}, {s.tissue.model} tissue (MODELS.md 9.5)")
    return fig


def _robust_limits(ax, values: np.ndarray, true: float | None) -> None:
    """y limits about the valid estimate and the true value: the first samples' transient may be far off,
    and it is clipped rather than allowed to flatten the rest."""
    values = values[np.isfinite(values)]
    points = np.concatenate([values, [true] if true is not None else []])
    if not points.size:
        return
    lo, hi = float(np.percentile(points, 1)), float(np.percentile(points, 99))
    if true is not None:
        lo, hi = min(lo, true), max(hi, true)
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    span = max(hi - lo, 1e-6, 0.05 * max(abs(lo), abs(hi)))
    ax.set_ylim(lo - 0.08 * span, hi + 0.08 * span)


def has_parameters(log: StateLog) -> bool:
    """Whether the log holds theta_hat (the adaptive law's estimates): what Fig. 9 plots."""
    return "master.theta_hat" in log.fields and "slave.theta_hat" in log.fields


TASK_TITLES = {  # a task-space run's joint figures: two arms, each its own joints
    "fig4_positions": "Joint positions of each arm",
    "fig6_velocities": "Joint velocities of each arm",
    "tip_paths": "Tip paths in the world's x-z plane, from their starts, the master's scaled",
}


def figure_title(log: StateLog, name: str) -> str:
    """A figure's title for this log: an MJCF arm's tip paths are in the world's x-z plane."""
    if name in TASK_FIGURES:
        return TASK_FIGURES[name]
    if name in PASSIVITY_FIGURES:
        return PASSIVITY_FIGURES[name]
    if name in TASK_TITLES and task_space(log):
        return TASK_TITLES[name]
    if name == "tip_paths" and log["master.tip"].shape[1] == 3:
        return "Tip paths in the world's x-z plane"
    return FIGURES[name]


def figure_names(log: StateLog) -> list[str]:
    """The FIGURES this log gives: all, less Fig. 9 when no estimates were logged. A task-space run
    gives TASK_FIGURES after its joint figures instead of Figs. 5 and 7 (joint errors). Last, the
    PASSIVITY_FIGURES the log holds the fields of: the energy book, mmt's estimate."""
    names = [name for name in FIGURES if name != "fig9_parameters" or has_parameters(log)]
    if task_space(log):
        joint_errors = ("fig5_position_error", "fig7_velocity_error")
        names = [name for name in names if name not in joint_errors]
        at = names.index("fig6_velocities") + 1
        names[at:at] = list(TASK_FIGURES)
    if has_energy_book(log):
        names.append("energy")
    if has_mmt_estimate(log):
        names.append("mmt_estimate")
    return names


def draw_figures(log: StateLog, out_dir: str | Path, fmt: Format = "png") -> list[Path]:
    """Write every figure of :func:`figure_names` into out_dir; return their paths."""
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
        "tissue_force": lambda t: _tissue_force(log, t),
        "network_ages": lambda t: _network(log, t),
        "task_tracking": lambda t: _task_tracking(log, t),
        "task_feedback": lambda t: _task_feedback(log, t),
        "energy": lambda t: _energy(log, t),
        "mmt_estimate": lambda t: _mmt_estimate(log, t),
    }
    intervals = clutch_intervals(log) if task_space(log) else []
    paths = []
    with plt.rc_context(STYLE):
        for name in figure_names(log):
            fig = makers[name](figure_title(log, name))
            try:
                if intervals and name not in NOT_AGAINST_TIME and name not in TASK_FIGURES:
                    _shade_figure(fig, intervals)
                if fig.get_layout_engine() is None:  # a figure of two arms' columns lays itself out
                    fig.tight_layout()
                path = out / f"{name}.{fmt}"
                _save(fig, path, fmt)
            finally:
                plt.close(fig)
            paths.append(path)
    return paths


def draw_delay_sweep(curves: dict[float, tuple[np.ndarray, np.ndarray]], ultimate: dict[float, float],
                     path: str | Path) -> Path:
    """Theorem 1: ``|X(t)|`` for each delay, log scale, with its measured ultimate bound dashed."""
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


def _shade_figure(fig, intervals: list[tuple[float, float]]) -> None:
    """Shade the clutch's pressed intervals on every drawn axis of a figure against time, and say so."""
    for ax in fig.axes:
        if ax.axison and ax.get_label() != "<colorbar>":
            lo, hi = ax.get_xlim()
            shade_clutch(ax, intervals)
            ax.set_xlim(lo, hi)
    title = fig.get_suptitle()
    if title:
        fig.suptitle(f"{title} (shaded: clutch pressed)")
    else:
        fig.text(0.995, 0.005, "shaded: clutch pressed", ha="right", va="bottom", fontsize=7, color="0.35")


def _save(fig, path: Path, fmt: str) -> None:
    """Write a figure under a temporary name and rename it: path is never a half-written file."""
    with atomic_path(path) as partial:
        fig.savefig(partial, dpi=DPI, format=fmt)
