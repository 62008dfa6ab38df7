"""Foxglove and Lichtblick layouts sized by a run: its arms' joints, its task space, its law's estimates.

A layout's plots name fields of ``/telesurg/state`` by index (``master.q[3]``;
a plot of ``q[:]`` would join every joint into one line), so a layout is made
for a run's shape: n joints per arm, a planar (x, y) or spatial (x, y, z) tip,
and which estimates the law logs. :func:`layout` builds one of the five kinds;
``telesurg layout RUN`` writes it for a logged run. A task-space run (MODELS.md 8:
the arms coupled at their tips, not their joints) gets the task layout in place of
the run's: the target p* and the slave's tip per axis, the tip and orientation
errors, the rendered force against its error, and the clutch (:func:`_task`). The layouts shipped in
``docs/`` are this module's output for the paper's planar2 run
(``python -m telesurg.foxglove_layouts docs`` writes them;
tests/test_foxglove_layout.py checks they are). Panel types and settings keys
are the ones Foxglove's and Lichtblick's code reads (the same test).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

KINDS = ("run", "network", "tissue", "sweep_run", "operator")
#: The run layout of a task-space run (RunShape.task): ``layout("run", shape)`` gives it for such a shape.
#: Not one of KINDS: it is not shipped in docs/ (the paper run is joint-space).
TASK_KIND = "task"
#: The file each kind is shipped as in docs/ (and written as by default).
FILE_NAMES = {"run": "foxglove_layout.json", **{k: f"foxglove_{k}_layout.json" for k in KINDS[1:]}}

MASTER, SLAVE = "#4a8cff", "#ff8c1a"
#: Joint j's colour where each joint is one line (the sync error): planar2's two, then more.
JOINT_COLOURS = ("#7e57c2", "#26a69a", "#ef6c00", "#c2185b", "#6d4c41", "#546e7a", "#9e9d24", "#00838f")
MASTER_SHADES = ("#4a8cff", "#1f4fb3", "#9cc0ff", "#0d2f73", "#6fa3ff", "#2f66d9", "#bcd4ff", "#173e99")
SLAVE_SHADES = ("#ff8c1a", "#b35900", "#ffc080", "#7a3d00", "#ffa64d", "#d97000", "#ffd9b3", "#994d00")
F_H_SHADES = ("#2eb845", "#17692a", "#7ddc8f")
F_E_SHADES = ("#2878eb", "#8db9f7", "#0d47a1")
TOPIC = "/telesurg/state"


@dataclass(frozen=True)
class RunShape:
    """What a layout is sized by.

    Attributes
    ----------
    joints : tuple of int
        n of the master and of the slave.
    dim : int
        The task dimension of the tips (2: planar2's (x, y) in its plane; 3: an MJCF arm's x, y, z).
    estimates : tuple of int
        How many theta_hat entries each side logs (0: the law logs none).
    bodies : tuple of int
        Moving bodies per side when the estimates are 10 per body (an MJCF arm's Slotine-Li theta):
        the plot of estimates then shows each body's mass; 0 for planar2's 3 parameters.
    camera : tuple
        The 3D panel's (distance, target offset) in metres, framing both arms and the tissue.
    units : tuple of str
        Each joint's unit ("rad" for a hinge, "m" for a slide), the slave's order; () is all rad.
    task : bool
        A task-space law (MODELS.md 8): ``sync_error`` is the tip's error p* - p_s (x, y, z in m),
        and the state has a ``task`` object (target, errors, rendered force, clutch).
    """

    joints: tuple[int, int] = (2, 2)
    dim: int = 2
    estimates: tuple[int, int] = (3, 3)
    bodies: tuple[int, int] = (0, 0)
    camera: tuple[float, tuple[float, float, float]] = (3.25, (-0.03, 0.0, -0.2))
    units: tuple[str, ...] = ()
    task: bool = False

    def unit(self, joint: int) -> str:
        """The unit of joint ``joint`` (0-based): its entry of ``units``, "rad" beyond them."""
        return self.units[joint] if joint < len(self.units) else "rad"

    def units_label(self) -> str:
        """The unit of a plot of every joint: "rad", or "rad; joint 3 in m"."""
        others = [j for j in range(len(self.units)) if self.units[j] != "rad"]
        if not others:
            return "rad"
        listed = ", ".join(str(j + 1) for j in others)
        return f"rad; joint{'s' if len(others) > 1 else ''} {listed} in {self.units[others[0]]}"

    @property
    def planar(self) -> bool:
        """Whether the tips move in planar2's plane (dim 2)."""
        return self.dim == 2


PAPER = RunShape()
#: The paper run's camera in the layouts other than the run's (its scene with the tissue framed higher).
OTHER_CAMERA = (3.0, (-0.03, 0.0, 0.12))


# -- panels ---------------------------------------------------------------------------------------
def series(value: str, label: str, colour: str) -> dict:
    """One line of a plot panel: the message path ``value``, its legend ``label`` and its ``colour`` (hex)."""
    return {"value": value, "enabled": True, "timestampMethod": "receiveTime", "label": label, "color": colour}


def titled(title: str) -> dict:
    """The panel title keys, Foxglove's and Lichtblick's, both ``title``."""
    return {"foxglovePanelTitle": title, "lichtblickPanelTitle": title}


def plot(title: str, paths: list[dict], unit: str, legend: bool = True, **extra) -> dict:
    """A plot panel's config: its title, lines (:func:`series`), y-axis ``unit`` and legend, synced in time."""
    return {**titled(title), "paths": paths, "showXAxisLabels": True, "showYAxisLabels": True,
            "showLegend": legend, "legendDisplay": "left", "showPlotValuesInLegend": False, "isSynced": True,
            "xAxisVal": "timestamp", "yAxisLabel": unit, "sidebarDimension": 125, **extra}


def scene(camera: tuple[float, tuple[float, float, float]]) -> dict:
    """The 3D panel's config: the camera ``camera`` (distance, target offset; m) and the force arrows' key."""
    distance, offset = camera
    return {**titled("3D: arrows = force on each tip, F_h (green) on the master, -F_e (blue) on the slave, "
                     "1 cm/N"),
            "scene": {"transforms": {"showLabel": False, "axisScale": 0.4, "enablePreloading": True}},
            "cameraState": {"perspective": True, "distance": distance, "phi": 82, "thetaOffset": 0,
                            "targetOffset": list(offset), "target": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                            "fovy": 40, "near": 0.01, "far": 100},
            "topics": {"/telesurg/model": {"visible": True}, "/telesurg/scene": {"visible": True}},
            "layers": {}, "transforms": {"frame:tissue": {"visible": False}}}


EVENTS = {**titled("Events (/telesurg/events)"), "topicToRender": "/telesurg/events", "minLogLevel": 1,
          "searchTerms": []}


def split(direction: str, first, second, percentage: float) -> dict:
    """A layout tree node: ``first`` and ``second`` in a "row" or a "column", ``percentage`` to the first."""
    return {"direction": direction, "splitPercentage": percentage, "first": first, "second": second}


def tiled(ids: list[str], columns: int = 2):
    """Panels in rows of ``columns``, each row and each panel an equal share."""
    if len(ids) == 1:
        return ids[0]
    rows = [ids[i:i + columns] for i in range(0, len(ids), columns)]

    def line(items, direction):
        if len(items) == 1:
            return items[0]
        return split(direction, items[0], line(items[1:], direction), round(100 / len(items), 1))

    return line([line(row, "row") for row in rows], "column")


def axis_names(dim: int) -> tuple[str, ...]:
    """The tip's axis names: ("x", "y") in planar2's plane, ("x", "y", "z") in space."""
    return ("x", "y") if dim == 2 else ("x", "y", "z")


def sync_error(shape: RunShape, title: str) -> dict:
    """Fig. 5's panel: the sync error per joint (in each joint's unit), or a task-space run's tip error."""
    if shape.task:  # the tip's error p* - p_s, per world axis
        return tip_error()
    n = shape.joints[1]
    unit = shape.units_label()
    return plot(title.replace("(rad)", f"({unit})"),
                [series(f"{TOPIC}.sync_error[{j}]", f"joint {j + 1}", JOINT_COLOURS[j % len(JOINT_COLOURS)])
                 for j in range(n)], unit)


def forces(shape: RunShape) -> dict:
    """Fig. 8's panel: F_h and F_e per axis of the tips (N)."""
    names = axis_names(shape.dim)
    return plot("Fig. 8: forces F_h (green) and F_e (blue) (N)",
                [series(f"{TOPIC}.operator_force[{i}]", f"F_h {a}", F_H_SHADES[i]) for i, a in enumerate(names)]
                + [series(f"{TOPIC}.tissue_force[{i}]", f"F_e {a}", F_E_SHADES[i]) for i, a in enumerate(names)],
                "N")


def estimates(shape: RunShape) -> dict | None:
    """Fig. 9: theta_hat per side; of an MJCF arm's 10 per body, each body's mass (theta_hat[10 b])."""
    paths = []
    for side, shades, count, bodies in (("master", MASTER_SHADES, shape.estimates[0], shape.bodies[0]),
                                        ("slave", SLAVE_SHADES, shape.estimates[1], shape.bodies[1])):
        entries = [(10 * b, f"{side} m{b + 1}") for b in range(bodies)] if bodies else \
            [(i, f"{side} \u03b8{i + 1}") for i in range(count)]
        paths += [series(f"{TOPIC}.{side}.theta_hat[{i}]", label, shades[k % len(shades)])
                  for k, (i, label) in enumerate(entries)]
    if not paths:
        return None
    if any(shape.bodies):
        return plot("Fig. 9: estimated link masses (theta_hat's m of each body), master (blue) and slave "
                    "(orange) (kg)", paths, "kg")
    return plot("Fig. 9: parameter estimates theta_hat, master (blue) and slave (orange) (kg m^2)", paths,
                "kg m^2")


def tips(shape: RunShape) -> dict:
    """Where Fig. 9 goes when the law logs no estimates: both tips, per axis (m from each arm's mount)."""
    paths = []
    for i, a in enumerate(axis_names(shape.dim)):
        paths += [series(f"{TOPIC}.master.tip[{i}]", f"master {a}", MASTER_SHADES[i]),
                  series(f"{TOPIC}.slave.tip[{i}]", f"slave {a}", SLAVE_SHADES[i])]
    return plot("Tips: master (blue) and slave (orange), per axis (m from each arm's mount)", paths, "m")


TARGET = "#2eb845"
AXIS_COLOURS = ("#e53935", "#43a047", "#1e88e5")  # x, y, z where each axis is one line


def tip_error() -> dict:
    """The task layout's tip tracking error p* - p_s per world axis (m)."""
    return plot("Tip tracking error p* - p_s, per axis (m)",
                [series(f"{TOPIC}.sync_error[{i}]", f"e {a}", AXIS_COLOURS[i]) for i, a in enumerate("xyz")], "m")


def tissue_force() -> dict:
    """The tissue force's magnitude against metrics.force_limit (N), from /telesurg/tissue."""
    return plot("Tissue force |F_e| against metrics.force_limit (red) (N)",
                [series("/telesurg/tissue.force", "|F_e|", "#2878eb"),
                 series("/telesurg/tissue.force_limit", "limit", "#e53935")], "N")


def ages(title: str) -> dict:
    """The network's sample ages, forward and backward (s), titled ``title``."""
    return plot(title, [series(f"{TOPIC}.forward_age", "forward", MASTER),
                        series(f"{TOPIC}.backward_age", "backward", SLAVE)], "s")


# -- layouts --------------------------------------------------------------------------------------
def layout(kind: str, shape: RunShape = PAPER) -> dict:
    """The layout of ``kind`` (one of KINDS, or TASK_KIND) for a run of ``shape``, as Foxglove imports it.

    The run layout of a task-space run (``shape.task``) is the task layout."""
    if kind not in KINDS and kind != TASK_KIND:
        raise ValueError(f"layout kind {kind!r}: one of {', '.join(KINDS)}")
    if kind == "run" and shape.task:
        kind = TASK_KIND
    camera = shape.camera if shape != PAPER or kind == "run" else OTHER_CAMERA
    panels, tree = globals()[f"_{kind}"](shape, camera)
    return {"configById": panels, "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1.0},
            "layout": tree}


def _run(shape: RunShape, camera) -> tuple[dict, dict]:
    n = shape.joints[0] if shape.joints[0] == shape.joints[1] else min(shape.joints)
    panels = {"3D!scene": scene(camera)}
    joints = []
    for j in range(n):
        joints.append(f"Plot!fig4_joint{j + 1}")
        unit = shape.unit(j)
        what = "angle" if unit == "rad" else "position"
        panels[joints[-1]] = plot(f"Fig. 4: joint {j + 1} {what}, master vs slave ({unit})",
                                  [series(f"{TOPIC}.master.q[{j}]", "master", MASTER),
                                   series(f"{TOPIC}.slave.q[{j}]", "slave", SLAVE)], unit)
    panels["Plot!fig5_error"] = sync_error(shape, "Fig. 5: position error q_m(t - T_f) - q_s(t) (rad)")
    panels["Plot!fig8_forces"] = forces(shape)
    last = estimates(shape)
    if last is None:
        panels["Plot!tips"] = tips(shape)
        last_id = "Plot!tips"
    else:
        panels["Plot!fig9_estimates"] = last
        last_id = "Plot!fig9_estimates"
    panels["RosOut!events"] = EVENTS
    rest = split("column", split("row", "Plot!fig5_error", "Plot!fig8_forces", 50), last_id, 50)
    share = 33.3 if n <= 2 else 50
    tree = split("row", split("column", "3D!scene", "RosOut!events", 74),
                 split("column", tiled(joints), rest, share), 55)
    return panels, tree


def _task(shape: RunShape, camera) -> tuple[dict, dict]:
    """A task-space run (MODELS.md 8): the slave's tip against its target p* per axis, the tip and
    orientation errors, the force the master renders F_m against its error F_m + k_f R^T F_e (message
    paths cannot subtract one field from another, so the error is plotted, not -k_f R^T F_e), the clutch."""
    panels = {"3D!scene": scene(camera), "RosOut!events": EVENTS}
    targets = []
    for i, a in enumerate("xyz"):
        targets.append(f"Plot!target_{a}")
        panels[targets[-1]] = plot(f"{a}: target p* (green), tip (orange) (m)",
                                   [series(f"{TOPIC}.task.target[{i}]", f"p* {a}", TARGET),
                                    series(f"{TOPIC}.slave.tip[{i}]", f"tip {a}", SLAVE)], "m")
    panels["Plot!tip_error"] = tip_error()
    panels["Plot!orientation_error"] = plot("Orientation error |e_o| of the tip against R* (rad)",
                                            [series(f"{TOPIC}.task.orientation_error", "|e_o|", "#8e24aa")],
                                            "rad", legend=False)
    panels["Plot!force_feedback"] = plot(
        "Force feedback F_m (green) and its error F_m + k_f R^T F_e (blue; the scaled -k_f R^T F_e is F_m - error) (N)",
        [series(f"{TOPIC}.task.feedback_force[{i}]", f"F_m {a}", F_H_SHADES[i]) for i, a in enumerate("xyz")]
        + [series(f"{TOPIC}.task.feedback_error[{i}]", f"error {a}", F_E_SHADES[i]) for i, a in enumerate("xyz")],
        "N")
    held = {**series(f"{TOPIC}.task.held_clutch", "held", SLAVE), "lineSize": 4}  # under the master's line
    panels["Plot!clutch"] = plot("Clutch (1: pressed), the master's and the slave's held",
                                 [held, series(f"{TOPIC}.task.clutch", "pressed", MASTER)], "",
                                 minYValue=-0.1, maxYValue=1.1)
    errors = split("row", "Plot!tip_error", "Plot!orientation_error", 60)
    right = split("column", tiled(targets, 3), split("column", errors, "Plot!force_feedback", 50), 36)
    left = split("column", "3D!scene", split("row", "Plot!clutch", "RosOut!events", 50), 66)
    return panels, split("row", left, right, 46)


def _network(shape: RunShape, camera) -> tuple[dict, dict]:
    panels = {"3D!scene": scene(camera), "RosOut!events": EVENTS,
              "Plot!ages": ages("Sample ages (s): forward (master to slave), backward; a spike above the band "
                                "is a lost packet"),
              "Plot!lost": plot("Packets lost so far (/telesurg/network): forward, backward",
                                [series("/telesurg/network.forward.lost", "forward", MASTER),
                                 series("/telesurg/network.backward.lost", "backward", SLAVE)], "packets"),
              "Plot!sync_error": sync_error(shape, "Sync error q_m(s) - q_s(t) per joint (rad)")}
    tree = split("row", split("column", "3D!scene", "Plot!sync_error", 50),
                 split("column", "Plot!ages", split("column", "Plot!lost", "RosOut!events", 62), 50), 42)
    return panels, tree


def _tissue(shape: RunShape, camera) -> tuple[dict, dict]:
    depth = "y_surface - y_tip" if shape.planar else "along the surface's normal"
    panels = {"3D!scene": scene(camera), "RosOut!events": EVENTS, "Plot!tissue_force": tissue_force(),
              "Plot!penetration": plot(f"Penetration {depth} (m; > 0: in the tissue)",
                                       [series(f"{TOPIC}.penetration", "penetration", "#8e24aa")], "m"),
              "Plot!cardiac": plot("Active force a(t), the cardiac waveform (N)",
                                   [series(f"{TOPIC}.active_force", "a(t)", "#d81b60")], "N"),
              "Plot!in_contact": plot("In contact: 1, or not: 0",
                                      [series(f"{TOPIC}.in_contact", "in contact", "#43a047")], "",
                                      legend=False, minYValue=-0.1, maxYValue=1.1)}
    tree = split("row", split("column", "3D!scene", split("column", "Plot!in_contact", "RosOut!events", 45), 50),
                 split("column", "Plot!tissue_force", split("column", "Plot!penetration", "Plot!cardiac", 50), 40),
                 42)
    return panels, tree


def _sweep_run(shape: RunShape, camera) -> tuple[dict, dict]:
    panels = {"3D!scene": scene(camera),
              "Plot!sync_error": sync_error(shape, "Sync error q_m(s) - q_s(t) per joint (rad)"),
              "Plot!tissue_force": tissue_force(),
              "Plot!ages": ages("Sample ages: forward (master to slave), backward (s)")}
    tree = split("column", split("row", "3D!scene", "Plot!sync_error", 45),
                 split("row", "Plot!tissue_force", "Plot!ages", 45), 50)
    return panels, tree


def _operator(shape: RunShape, camera) -> tuple[dict, dict]:
    vertical = 1 if shape.planar else 2  # the hand's commands are (horizontal, vertical): an MJCF arm's x, z
    target = [0.0] * shape.dim
    target[vertical] = 0.05
    zero = [0.0] * shape.dim
    force_zero = [0.0] * shape.dim

    def command(t, f):
        return json.dumps({"target": t, "force": f})

    def tip_plot(axis, name):
        return plot(f"Master tip against the hand's target, {name} (m)",
                    [series(f"{TOPIC}.master.tip[{axis}]", "tip", MASTER),
                     series(f"/telesurg/operator.target[{axis}]", "target", "#2eb845")], "m")

    names = axis_names(shape.dim)
    panels = {
        "3D!scene": scene(camera),
        "Teleop!hand": {**titled("Teleop: move the hand's target, 5 cm/s"), "topic": "/telesurg/operator_cmd",
                        "publishRate": 10, "upButton": {"field": "linear-z", "value": 0.05},
                        "downButton": {"field": "linear-z", "value": -0.05},
                        "leftButton": {"field": "linear-x", "value": -0.05},
                        "rightButton": {"field": "linear-x", "value": 0.05}},
        "Publish!target": {**titled("Publish: a target (m from the start) and a force (N)"),
                           "topicName": "/telesurg/operator_cmd", "datatype": "telesurg.OperatorCommand",
                           "advancedView": True, "buttonText": "Send",
                           "buttonTooltip": "target and force replace the ones before",
                           "value": command(target, force_zero)},
        "Publish!release": {**titled("Publish: let go (target back to the start, no force)"),
                            "topicName": "/telesurg/operator_cmd", "datatype": "telesurg.OperatorCommand",
                            "advancedView": False, "buttonText": "Let go",
                            "buttonTooltip": json.dumps({"target": [0] * shape.dim, "force": [0] * shape.dim}),
                            "value": command(zero, force_zero)},
        "Plot!tip_vertical": tip_plot(vertical, "vertical"),
        "Plot!tip_horizontal": tip_plot(0, "horizontal"),
        "Plot!forces": plot("F_h on the master and |F_e| on the tissue (N)",
                            [series(f"{TOPIC}.operator_force[{i}]", f"F_h {a}", F_H_SHADES[i])
                             for i, a in enumerate(names)]
                            + [series("/telesurg/tissue.force", "|F_e|", "#2878eb")], "N"),
        "RosOut!events": EVENTS,
    }
    buttons = split("column", "Publish!target", "Publish!release", 62)
    if shape.task:  # the console's pedal (MODELS.md 8): press, release
        for name, pressed in (("press", True), ("release", False)):
            panels[f"Publish!clutch_{name}"] = {
                **titled(f"Clutch: {name} the pedal"), "topicName": "/telesurg/operator_cmd",
                "datatype": "telesurg.OperatorCommand", "advancedView": False,
                "buttonText": f"Clutch {name}", "buttonTooltip": json.dumps({"clutch": pressed}),
                "value": json.dumps({"clutch": pressed})}
        buttons = split("column", buttons, split("row", "Publish!clutch_press", "Publish!clutch_release", 50), 66)
    tree = split("row", split("column", "3D!scene", split("row", "Teleop!hand", buttons, 45), 55),
                 split("column", split("column", "Plot!tip_vertical", "Plot!tip_horizontal", 50),
                       split("column", "Plot!forces", "RosOut!events", 55), 66), 48)
    return panels, tree


# -- a run's shape ------------------------------------------------------------------------------
def camera_for(model) -> tuple[float, tuple[float, float, float]]:
    """The 3D panel's camera for a compiled scene whose statistic frames the arms and the tissue
    (telesurg.model fits ``stat.center`` and ``stat.extent`` to them for MJCF arms): at the 40 degree
    field of view, the extent fills about 80% of the panel's height."""
    extent = float(model.stat.extent)
    distance = round(0.62 * extent / math.tan(math.radians(20.0)), 3)
    return distance, tuple(round(float(v), 3) for v in model.stat.center)


def shape_of(state: dict, model=None, units: tuple[str, ...] = (), task: bool = False) -> RunShape:
    """A run's shape from its first /telesurg/state message, (for an MJCF arm's camera) its model,
    its slave's joint units and whether its law is a task-space one (Scenario.task_space)."""
    sides = (state["master"], state["slave"])
    joints = tuple(len(s["q"]) for s in sides)
    estimates = tuple(len(s.get("theta_hat", ())) for s in sides)
    dim = len(sides[0]["tip"])
    if dim == 2:
        return RunShape(joints, 2, estimates, (0, 0), PAPER.camera)
    bodies = tuple((e - n) // 10 if e > n and (e - n) % 10 == 0 else 0 for e, n in zip(estimates, joints))
    camera = camera_for(model) if model is not None else PAPER.camera
    return RunShape(joints, 3, estimates, bodies, camera, tuple(units), task)


def for_log(path: str | Path, kind: str = "run") -> dict:
    """The layout of ``kind`` for a logged run (a run directory or its run.mcap); LogError if unreadable.

    The run layout of a run whose scenario is task-space (Scenario.task_space) is the task layout."""
    from telesurg.arms.binding import bind
    from telesurg.mcaplog import logged_model, read_state_log, resolve_log_path, scenario_of

    log = read_state_log(path)
    state = {side: {"q": log[f"{side}.q"][0], "tip": log[f"{side}.tip"][0],
                    "theta_hat": log.fields.get(f"{side}.theta_hat", [()])[0]} for side in ("master", "slave")}
    spatial = len(state["master"]["tip"]) == 3
    model = logged_model(log.attachments, log.metadata) if spatial else None
    scenario = scenario_of(log, resolve_log_path(path)) if spatial else None
    units = bind(scenario, "slave").file.units() if spatial else ()
    task = scenario is not None and scenario.task_space
    return layout(kind, shape_of(state, model, units, task))


def write(target: Path, value: dict) -> None:
    """The layout as JSON at ``target``, whole or not at all (written beside it, then renamed)."""
    from telesurg.outputs import atomic_path

    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as partial:
        partial.write_text(json.dumps(value, indent=2, ensure_ascii=True) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> None:
    """``python -m telesurg.foxglove_layouts DIR``: write the paper run's five layouts into DIR (docs/)."""
    import sys

    folder = Path((argv if argv is not None else sys.argv[1:] or ["docs"])[0])
    for kind in KINDS:
        write(folder / FILE_NAMES[kind], layout(kind))


if __name__ == "__main__":
    main()
