"""The layouts in docs/ use only panel types and settings keys that Foxglove's code reads.

Foxglove and Lichtblick ignore a key they do not know, silently: the shipped
layout once had a Log panel of type "Log" ("Unknown panel type"), plot titles
under "title" and frame axes under "axisSize", none of which any viewer reads.
The allow-lists below are the names the open-source code uses, each with where
it comes from; a key outside them fails here, without a network or a browser.

Sources (paths inside the repositories):
  LB = Lichtblick, github.com/lichtblick-suite/lichtblick, packages/suite-base/src/
  FG = Foxglove Studio (open source, last MPL release), github.com/foxglove/studio,
       packages/studio-base/src/
  APP = the built Lichtblick that ../shared/tools/foxglove-view opens layouts in
        (webpack chunks in its app/; grep for the key)
"""

import functools
import json
import os
import re
from pathlib import Path

import pytest

from telesurg.foxglove_layouts import FILE_NAMES, KINDS, PAPER, RunShape, layout

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: Every shipped layout: the run's (foxglove_layout.json), the network's, the tissue's, a sweep run's, ...
LAYOUTS = sorted(DOCS.glob("foxglove*_layout.json"))

ANY = object()  # a value whose inside is not checked (free-form, or a leaf)


def enum(*values):
    return frozenset(values)


# Panel ids are "<type>!<anything>" (LB util/layout.ts getPanelTypeFromId splits on "!").
# Types: LB panels/index.ts and FG panels/index.ts, `type:` of each panel ("3D", "Plot", "Teleop",
# "Publish", and the Log panel's legacy "RosOut": LB panels/Log/index.tsx `panelType: "RosOut"`).
PANEL_TYPES = {"3D", "Plot", "RosOut", "Teleop", "Publish"}

# The user-set panel title (PANEL_TITLE_CONFIG_KEY): FG util/layout.ts "foxglovePanelTitle",
# LB util/layout.ts "lichtblickPanelTitle". Each viewer reads its own; the layout sets both.
TITLE_KEYS = {"foxglovePanelTitle": ANY, "lichtblickPanelTitle": ANY}

# LB panels/ThreeDeeRender/camera.ts CameraState (FG: the same type, same file).
CAMERA_STATE = {key: ANY for key in ("distance", "perspective", "phi", "target", "targetOffset",
                                     "targetOrientation", "thetaOffset", "fovy", "near", "far")}

# LB panels/ThreeDeeRender/IRenderer.ts RendererConfig["scene"]["transforms"]; axisScale multiplies
# the 0.2 m axis (renderables/Axis.ts AXIS_LENGTH; FrameAxes.ts DEFAULT_AXIS_SCALE = 1).
SCENE_TRANSFORMS = {key: ANY for key in ("editable", "showLabel", "labelSize", "axisScale", "lineWidth",
                                         "lineColor", "enablePreloading", "maxPreloadMessages")}

# LB panels/ThreeDeeRender/IRenderer.ts RendererConfig["scene"].
SCENE = {"transforms": SCENE_TRANSFORMS,
         **{key: ANY for key in ("enableStats", "backgroundColor", "labelScaleFactor", "ignoreColladaUpAxis",
                                 "meshUpAxis", "mainLightMode", "directionalLightIntensity",
                                 "hemisphereLightIntensity", "syncCamera", "topicsVisible")}}

# LB panels/ThreeDeeRender/settings.ts BaseSettings (visible, frameLocked) and LayerSettingsEntity
# (a SceneUpdate topic's settings); renderables/FrameAxes.ts LayerSettingsTransform (per frame,
# keyed "frame:<frame id>"); settings.ts CustomLayerSettings and renderables/Grids.ts (a grid layer).
BASE_SETTINGS = {"visible": ANY, "frameLocked": ANY}
TOPIC_SETTINGS = {**BASE_SETTINGS, "showOutlines": ANY, "color": ANY, "selectedIdVariable": ANY}
FRAME_SETTINGS = {**BASE_SETTINGS, "xyzOffset": ANY, "rpyCoefficient": ANY}
LAYER_SETTINGS = {**BASE_SETTINGS, "instanceId": ANY, "layerId": ANY, "label": ANY, "order": ANY,
                  **{key: ANY for key in ("frameId", "size", "divisions", "lineWidth", "color", "position",
                                          "rotation")}}

# LB panels/ThreeDeeRender/IRenderer.ts RendererConfig; FollowMode from the same file.
THREE_D = {
    **TITLE_KEYS,
    "cameraState": CAMERA_STATE,
    "followTf": ANY,
    "followMode": enum("follow-pose", "follow-position", "follow-none"),
    "scene": SCENE,
    "publish": ANY,
    "transforms": {"frame:*": FRAME_SETTINGS},
    "topics": {"*": TOPIC_SETTINGS},
    "layers": {"*": LAYER_SETTINGS},
    "imageMode": ANY,
}

# LB panels/Plot/utils/config.ts PlotPath.
PLOT_PATH = {"value": ANY, "enabled": ANY, "color": ANY, "label": ANY,
             "timestampMethod": enum("receiveTime", "headerStamp"),  # LB util/time.ts TimestampMethod
             "showLine": ANY, "lineSize": ANY}

# LB panels/Plot/utils/config.ts PlotConfig; xAxisLabel and yAxisLabel from APP's default Plot config
# ({..., sidebarDimension: 240, xAxisLabel: void 0, yAxisLabel: void 0}) and LB panels/Plot/types.ts
# UpdateAction, which draws them. legendDisplay: PlotLegendDisplay; xAxisVal: PlotXAxisVal.
PLOT = {
    **TITLE_KEYS,
    "paths": [PLOT_PATH],
    "legendDisplay": enum("floating", "top", "left", "none"),
    "xAxisVal": enum("timestamp", "index", "custom", "currentCustom"),
    **{key: ANY for key in ("minXValue", "maxXValue", "minYValue", "maxYValue", "showLegend",
                            "showPlotValuesInLegend", "showXAxisLabels", "showYAxisLabels", "isSynced",
                            "xAxisPath", "followingViewWidth", "sidebarDimension", "xAxisLabel",
                            "yAxisLabel")},
}

# LB panels/Log/types.ts Config (the Log panel, type "RosOut"); minLogLevel is LogLevel 1-5.
LOG = {**TITLE_KEYS, "searchTerms": ANY, "minLogLevel": enum(1, 2, 3, 4, 5), "topicToRender": ANY,
       "nameFilter": ANY}

# LB panels/Teleop/TeleopPanel.tsx Config (FG the same): a button's field is one of geometryMsgOptions.
TELEOP_BUTTON = {"field": enum("linear-x", "linear-y", "linear-z", "angular-x", "angular-y", "angular-z"),
                 "value": ANY}
TELEOP = {**TITLE_KEYS, "topic": ANY, "publishRate": ANY, "upButton": TELEOP_BUTTON, "downButton": TELEOP_BUTTON,
          "leftButton": TELEOP_BUTTON, "rightButton": TELEOP_BUTTON}

# LB panels/Publish/types.ts PublishConfig (FG panels/Publish/index.tsx Config, the same keys).
PUBLISH = {**TITLE_KEYS, **{key: ANY for key in ("topicName", "datatype", "buttonText", "buttonTooltip",
                                                 "buttonColor", "advancedView", "value")}}

PANELS = {"3D": THREE_D, "Plot": PLOT, "RosOut": LOG, "Teleop": TELEOP, "Publish": PUBLISH}

# LB context/CurrentLayoutContext/actions.ts LayoutData; playbackConfig: LB types/panels.ts
# PlaybackConfig. The mosaic tree: react-mosaic-component's MosaicParent.
LAYOUT_DATA = {"configById": ANY, "layout": ANY, "globalVariables": ANY, "userNodes": ANY,
               "playbackConfig": {"speed": ANY}, "version": ANY}
MOSAIC_PARENT = {"direction": enum("row", "column"), "first": ANY, "second": ANY, "splitPercentage": ANY}

# Keys only Foxglove (not Lichtblick) reads: not looked for in APP.
FOXGLOVE_ONLY = {"foxglovePanelTitle"}


def unknown_keys(value, spec, where: str) -> list[str]:
    """Every place where value uses a key (or an enumerated value) that spec does not allow."""
    if spec is ANY:
        return []
    if isinstance(spec, frozenset):
        return [] if value in spec else [f"{where} = {value!r}: not one of {sorted(spec, key=str)}"]
    if isinstance(spec, list):
        if not isinstance(value, list):
            return [f"{where}: expected a list"]
        return [problem for i, item in enumerate(value)
                for problem in unknown_keys(item, spec[0], f"{where}[{i}]")]
    if not isinstance(value, dict):
        return [f"{where}: expected an object"]
    problems = []
    for key, inner in value.items():
        pattern = next((p for p in spec if "*" in p and re.fullmatch(re.escape(p).replace(r"\*", ".+"), key)),
                       None)
        if key in spec:
            problems += unknown_keys(inner, spec[key], f"{where}.{key}")
        elif pattern is not None:
            problems += unknown_keys(inner, spec[pattern], f"{where}.{key}")
        else:
            problems.append(f"{where}.{key}: not a key Foxglove or Lichtblick reads here")
    return problems


def mosaic_leaves(node, where="layout") -> tuple[list[str], list[str]]:
    """(panel ids, problems) of a react-mosaic layout tree."""
    if isinstance(node, str):
        return [node], []
    problems = unknown_keys(node, MOSAIC_PARENT, where)
    first, p1 = mosaic_leaves(node["first"], where + ".first")
    second, p2 = mosaic_leaves(node["second"], where + ".second")
    return first + second, problems + p1 + p2


def test_every_shipped_layout_is_documented_in_the_foxglove_guide():
    names = {p.name for p in LAYOUTS}
    assert {"foxglove_layout.json", "foxglove_network_layout.json", "foxglove_tissue_layout.json",
            "foxglove_sweep_run_layout.json", "foxglove_operator_layout.json"} <= names
    guide = (DOCS / "guide" / "foxglove.md").read_text() + (DOCS / "tutorials" / "foxglove-master.md").read_text()
    assert all(f"../{name}" in guide for name in names)


def problems_of(layout: dict) -> list[str]:
    """Every key or panel of a layout Foxglove and Lichtblick would not read, and every misplaced panel."""
    problems = unknown_keys(layout, LAYOUT_DATA, "layout.json")
    leaves, tree_problems = mosaic_leaves(layout["layout"])
    problems += tree_problems
    if sorted(leaves) != sorted(layout["configById"]):
        problems.append("every panel is placed once, and only those")
    for panel_id, config in layout["configById"].items():
        panel_type = panel_id.split("!")[0]
        if panel_type not in PANEL_TYPES:
            problems.append(f"{panel_id}: unknown panel type {panel_type!r} (known: {sorted(PANEL_TYPES)})")
            continue
        problems += unknown_keys(config, PANELS[panel_type], panel_id)
        titles = {config.get(key) for key in TITLE_KEYS}
        if len(titles) != 1 or None in titles:
            problems.append(f"{panel_id}: set foxglovePanelTitle and lichtblickPanelTitle, the same")
    return problems


@pytest.mark.parametrize("layout_path", LAYOUTS, ids=lambda p: p.name)
def test_layout_panel_types_and_settings_keys_are_ones_foxglove_reads(layout_path):
    problems = problems_of(json.loads(layout_path.read_text()))
    assert not problems, "\n".join(problems)


def test_the_shipped_layouts_are_the_generators_paper_layouts():
    """docs/foxglove_*_layout.json are telesurg.foxglove_layouts' output for the paper run, key for key:
    `python -m telesurg.foxglove_layouts docs` rewrites them after a change to the generator."""
    for kind in KINDS:
        shipped = json.loads((DOCS / FILE_NAMES[kind]).read_text())
        assert shipped == layout(kind, PAPER), f"{FILE_NAMES[kind]} differs from layout({kind!r}, PAPER)"


SHAPES = {
    "psm pd": RunShape((7, 7), 3, (0, 0), (0, 0), (1.2, (0.1, 0.0, 0.3)), ("rad", "rad", "m") + ("rad",) * 4),
    "panda adaptive": RunShape((7, 7), 3, (77, 77), (7, 7), (2.0, (0.5, 0.0, 0.4)), ("rad",) * 7),
    "planar2 pd": RunShape((2, 2), 2, (0, 0)),
    "mtm, 8 joints": RunShape((8, 8), 3, (88, 88), (8, 8), (1.5, (0.0, 0.0, 0.2)), ("rad",) * 8),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("shape", SHAPES, ids=str)
def test_a_layout_for_any_arms_uses_only_what_foxglove_reads(kind, shape):
    value = layout(kind, SHAPES[shape])
    problems = problems_of(value)
    assert not problems, "\n".join(problems)


def test_a_layout_has_a_plot_per_joint_and_an_axis_per_task_dimension():
    psm = layout("run", SHAPES["psm pd"])["configById"]
    joints = [key for key in psm if key.startswith("Plot!fig4_joint")]
    assert len(joints) == 7
    assert psm["Plot!fig4_joint3"]["yAxisLabel"] == "m" and psm["Plot!fig4_joint2"]["yAxisLabel"] == "rad"
    assert [p["value"] for p in psm["Plot!fig5_error"]["paths"]] == [f"/telesurg/state.sync_error[{j}]"
                                                                      for j in range(7)]
    assert [p["label"] for p in psm["Plot!fig8_forces"]["paths"]] == ["F_h x", "F_h y", "F_h z",
                                                                      "F_e x", "F_e y", "F_e z"]
    assert "Plot!fig9_estimates" not in psm and "Plot!tips" in psm  # pd logs no estimates
    assert psm["3D!scene"]["cameraState"]["distance"] == 1.2
    panda = layout("run", SHAPES["panda adaptive"])["configById"]
    masses = [p["value"] for p in panda["Plot!fig9_estimates"]["paths"]]
    assert masses == ([f"/telesurg/state.master.theta_hat[{10 * b}]" for b in range(7)]
                      + [f"/telesurg/state.slave.theta_hat[{10 * b}]" for b in range(7)])


@pytest.mark.parametrize("bad", [
    ("Log!events", {"topicToRender": "/x"}),  # the type that showed "Unknown panel type: Log."
    ("Plot!a", {"title": "Fig. 4", "paths": []}),  # Foxglove reads foxglovePanelTitle, not title
    ("3D!a", {"scene": {"transforms": {"axisSize": 0.08}}}),  # the key is axisScale
    ("Plot!a", {"paths": [], "legendDisplay": "bottom"}),
    ("Teleop!a", {"upButton": {"field": "linear_x", "value": 1}}),  # the options are "linear-x", ...
    ("Publish!a", {"topic": "/telesurg/operator_cmd"}),  # Publish reads topicName; topic is Teleop's
])
def test_the_allow_list_rejects_the_keys_that_were_wrong(bad):
    panel_id, config = bad
    panel_type = panel_id.split("!")[0]
    rejected = panel_type not in PANEL_TYPES or unknown_keys(config, PANELS[panel_type], panel_id)
    assert rejected


def used_keys(value, spec, out: set[str]) -> set[str]:
    """The allow-listed key names the layout uses (not free-form ones such as topic names)."""
    if isinstance(spec, list) and isinstance(value, list):
        for item in value:
            used_keys(item, spec[0], out)
    elif isinstance(spec, dict) and isinstance(value, dict):
        for key, inner in value.items():
            if key in spec:
                out.add(key)
                used_keys(inner, spec[key], out)
            else:
                pattern = next((p for p in spec if "*" in p), None)
                if pattern is not None:
                    used_keys(inner, spec[pattern], out)
    return out


APP = Path(os.environ.get("FOXGLOVE_VIEW_APP", Path(__file__).resolve().parents[2] / "shared" / "tools"
                          / "foxglove-view" / "app"))


@functools.cache
def _app_words() -> frozenset[str]:
    words = set()
    for chunk in APP.glob("*.js"):
        words.update(re.findall(r"\w+", chunk.read_text(errors="replace")))
    return frozenset(words)


@pytest.mark.skipif(not APP.is_dir(), reason=f"no built Lichtblick at {APP} (set FOXGLOVE_VIEW_APP)")
@pytest.mark.parametrize("layout_path", LAYOUTS, ids=lambda p: p.name)
def test_every_key_the_layout_uses_is_in_the_built_lichtblick(layout_path):
    """Where the viewer the screenshots came from is at hand: its code has every name the layout uses."""
    layout = json.loads(layout_path.read_text())
    names = used_keys(layout, LAYOUT_DATA, set())
    for panel_id, config in layout["configById"].items():
        names.add(panel_id.split("!")[0])
        used_keys(config, PANELS[panel_id.split("!")[0]], names)
    missing = sorted(names - FOXGLOVE_ONLY - _app_words())
    assert not missing
