"""`telesurg report` on the passivity laws' runs (MODELS.md 9): the energy book at each side's port (energy.png,
with energy_tank's tanks), mmt's tissue estimate (mmt_estimate.png), and their rows in the metrics table; a
law that logs none of these (the adaptive one) gets neither the figures nor the rows."""

import json
import struct

import matplotlib.pyplot as plt
import numpy as np
import pytest
from _cli import cli

from telesurg.figures import (
    DPI,
    FIGURE_SIZE,
    PASSIVITY_FIGURES,
    _energy,
    _mmt_estimate,
    figure_names,
    figure_title,
)
from telesurg.mcaplog import read_state_log
from telesurg.report import log_metrics, metrics_rows, report_files, report_run
from telesurg.runner import simulate
from telesurg.scenario import load_scenario

MMT = ['controller.law="mmt"', 'tissue.model="elastic"', 'tissue.contact="unilateral"',
       'tissue.surface_amplitude=0', 'tissue.active_amplitude=0', 'slave.q0=[0.3, 0.2]',
       'operator.intent_direction=[0, -1]', 'operator.intent_amplitude=3', 'operator.intent_omega=1.0',
       'controller.mmt.gravity="true"', 'simulation.duration=5']
PASSIVITY_ROWS = ("passivity violation, master", "passivity violation, slave", "energy book, master",
                  "energy book, slave")
MMT_ROWS = ("MMT final estimate", "MMT estimate, relative error")


def _reported(tmp_path_factory, name, overrides):
    """A short run, then its report through the command line (in process): (run dir, report dir)."""
    run = tmp_path_factory.mktemp(name)
    result = simulate(load_scenario(None, overrides), run, progress=False, scene=False)
    assert result.status == "ok", result.message
    out = run / "report"
    status, _, err = cli("report", run, "--out", out)
    assert status == 0, err
    return run, out


@pytest.fixture(scope="module")
def tank_run(tmp_path_factory):
    return _reported(tmp_path_factory, "tank", ['controller.law="energy_tank"', "simulation.duration=2"])


@pytest.fixture(scope="module")
def pd_run(tmp_path_factory):
    return _reported(tmp_path_factory, "pd", ['controller.law="pd"', "simulation.duration=2"])


@pytest.fixture(scope="module")
def adaptive_run(tmp_path_factory):
    return _reported(tmp_path_factory, "adaptive", ["simulation.duration=2"])


@pytest.fixture(scope="module")
def mmt_run(tmp_path_factory):
    return _reported(tmp_path_factory, "mmt", MMT)


def png_size(path):
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", header[16:24])


def assert_drawn(path, height_in):
    """A PNG at the figures' width and the given height, with something drawn on it."""
    assert path.is_file(), path
    assert path.stat().st_size > 20_000, path  # a drawn figure, not an empty canvas
    assert png_size(path) == (round(FIGURE_SIZE[0] * DPI), round(height_in * DPI))


def rows(text):
    """The metrics table's rows: {metric: (value, definition)}."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.split("|")]
        if line.startswith("| ") and len(cells) == 5:
            out[cells[1]] = (cells[2], cells[3])
    return out


def summary(run):
    return json.loads((run / "summary.json").read_text())


def test_energy_tank_gets_the_book_and_the_tanks(tank_run):
    run, out = tank_run
    assert_drawn(out / "energy.png", 6.2)  # three panels: master, slave, the tanks
    assert not (out / "mmt_estimate.png").exists()
    text = (out / "report.md").read_text()
    assert f"- [{PASSIVITY_FIGURES['energy']}](energy.png)" in text
    table, p = rows(text), summary(run)["passivity"]
    for side in ("master", "slave"):
        value, definition = table[f"passivity violation, {side}"]
        assert value == f"{p['violation'][side]:.4g} J"
        assert "<= 0 is passive" in definition and "H_min - H" in definition
        e = p["energy"]
        assert table[f"energy book, {side}"][0] == (f"in {e[f'{side}_in']:.4g} J, out {e[f'{side}_out']:.4g} J, "
                                                    f"dissipated {e[f'{side}_dissipated']:.4g} J")
    lowest = p["tank_lowest"]
    assert table["lowest tank"][0] == f"master {lowest['master']:.4g} J, slave {lowest['slave']:.4g} J"
    assert "H_min = 0.01 J" in table["lowest tank"][1]
    assert table["transparency, relative error"][0] == f"{summary(run)['transparency']['relative_error']:.4g}"
    assert not set(MMT_ROWS) & set(table)


def test_the_tank_panel_draws_both_tanks_and_h_min_dashed(tank_run):
    log = read_state_log(tank_run[0])
    tank_min = log.scenario().controller.energy_tank.tank_min
    fig = _energy(log, figure_title(log, "energy"))
    try:
        master, slave, tanks = fig.axes[:3]
        assert master.get_title(loc="left").startswith("master port") and slave.get_title(loc="left").startswith(
            "slave port")
        assert tanks.get_title(loc="left").startswith("energy tanks")
        assert "J" in master.get_ylabel() and "J" in tanks.get_ylabel() and "s" in tanks.get_xlabel()
        for ax in (master, slave):  # E_in, E_out, D, each the logged book
            assert len(ax.get_lines()) == 3
        for side, line in zip(("master", "slave"), tanks.get_lines()[:2]):
            np.testing.assert_array_equal(line.get_ydata(), log[f"tank.{side}"].reshape(-1))
        floor = [line for line in tanks.get_lines() if line.get_linestyle() == "--"
                 and np.allclose(line.get_ydata(), tank_min)]
        assert len(floor) == 1 and floor[0].get_label().startswith("$H_{min}$")
        # The legends sit right of the axes, clear of the data.
        for ax in (master, slave, tanks):
            legend = ax.get_legend()
            fig.canvas.draw()
            assert legend.get_window_extent().x0 >= ax.get_window_extent().x1
    finally:
        plt.close(fig)


def test_pd_gets_the_energy_book_but_no_tank_panel(pd_run):
    run, out = pd_run
    assert_drawn(out / "energy.png", FIGURE_SIZE[1])  # two panels: master and slave
    assert not (out / "mmt_estimate.png").exists()
    log = read_state_log(run)
    fig = _energy(log, "energy")
    try:
        assert len(fig.axes) == 2 and not any("tank" in ax.get_title(loc="left") for ax in fig.axes)
    finally:
        plt.close(fig)
    text = (out / "report.md").read_text()
    table, p = rows(text), summary(run)["passivity"]
    assert "(energy.png)" in text and "(mmt_estimate.png)" not in text
    for side in ("master", "slave"):
        value, definition = table[f"passivity violation, {side}"]
        assert value == f"{p['violation'][side]:.4g} J" and "<= 0 is passive" in definition
        assert "E_out(k) - A(k)" in definition
    assert "lowest tank" not in table and not set(MMT_ROWS) & set(table)


def test_the_adaptive_law_gets_neither_figure_nor_the_passivity_rows(adaptive_run):
    run, out = adaptive_run
    assert not (out / "energy.png").exists() and not (out / "mmt_estimate.png").exists()
    assert not set(PASSIVITY_FIGURES) & set(figure_names(read_state_log(run)))
    text = (out / "report.md").read_text()
    assert "(energy.png)" not in text and "(mmt_estimate.png)" not in text
    table = rows(text)
    assert not (set(PASSIVITY_ROWS) | {"lowest tank", *MMT_ROWS}) & set(table)
    # A joint-space run: its transparency is in summary.json, and in the table.
    transparency = summary(run)["transparency"]
    assert table["transparency, relative error"][0] == f"{transparency['relative_error']:.4g}"
    assert f"over {transparency['samples']:,} logged samples" in table["transparency, relative error"][1]


def test_mmt_gets_its_estimate_against_the_true_stiffness(mmt_run):
    run, out = mmt_run
    assert_drawn(out / "mmt_estimate.png", 6.2)
    assert_drawn(out / "energy.png", FIGURE_SIZE[1])
    text = (out / "report.md").read_text()
    assert f"- [{PASSIVITY_FIGURES['mmt_estimate']}](mmt_estimate.png)" in text
    m, table = summary(run)["mmt"], rows(text)
    assert m["true_stiffness"] is not None and m["true_damping"] is None  # an elastic tissue
    assert table["MMT final estimate"][0] == (f"k = {m['stiffness']:.4g} N/m, b = {m['damping']:.4g} N s/m, "
                                              f"z_0 = {m['rest']:.4g} m")
    assert f"from {m['samples']:,} physics steps in contact" in table["MMT final estimate"][1]
    error = table["MMT estimate, relative error"][0]
    assert error.startswith(f"k {m['stiffness_error']:.4g} = {m['stiffness_error']:+.2%} "
                            f"(true {m['true_stiffness']:.4g} N/m)") and error.endswith("b n/a")
    assert abs(m["stiffness_error"]) < 0.05  # it learnt the tissue
    for row in (*PASSIVITY_ROWS, "transparency, relative error"):
        assert row in table, row
    assert "lowest tank" not in table


def test_the_mmt_figure_draws_the_true_stiffness_dashed_and_the_samples(mmt_run):
    log = read_state_log(mmt_run[0])
    true_k = summary(mmt_run[0])["mmt"]["true_stiffness"]
    fig = _mmt_estimate(log, figure_title(log, "mmt_estimate"))
    try:
        stiffness, damping, samples = fig.axes[:3]
        assert "N/m" in stiffness.get_ylabel() and "N s/m" in damping.get_ylabel()
        assert "samples" in samples.get_ylabel() and "s" in samples.get_xlabel()
        np.testing.assert_array_equal(stiffness.get_lines()[0].get_ydata(), log["mmt.stiffness"].reshape(-1))
        dashed = [line for line in stiffness.get_lines() if line.get_linestyle() == "--"]
        assert len(dashed) == 1 and np.allclose(dashed[0].get_ydata(), true_k)
        assert not [line for line in damping.get_lines() if line.get_linestyle() == "--"]  # no true b
        assert "no true damping" in damping.get_title(loc="left")
        np.testing.assert_array_equal(samples.get_lines()[0].get_ydata(), log["mmt.samples"].reshape(-1))
        lo, hi = stiffness.get_ylim()
        assert lo <= true_k <= hi and lo <= float(log["mmt.stiffness"][-1]) <= hi
    finally:
        plt.close(fig)


def test_without_its_summary_the_rows_are_recomputed_from_the_log(tank_run, pd_run, mmt_run, tmp_path):
    for (run, _), name in ((tank_run, "tank"), (pd_run, "pd"), (mmt_run, "mmt")):
        log_file = tmp_path / name / "run.mcap"
        log_file.parent.mkdir()
        log_file.write_bytes((run / "run.mcap").read_bytes())
        data, m = summary(run), log_metrics(read_state_log(log_file))
        assert m["passivity"]["energy"] == pytest.approx(data["passivity"]["energy"], rel=1e-12)
        for key in ("samples", "torque_error_rms", "relative_error"):  # the same logged samples
            assert m["transparency"][key] == pytest.approx(data["transparency"][key], rel=1e-9)
        if name == "tank":  # the whole report once; the others' rows without drawing their figures again
            table = rows(report_run(log_file, tmp_path / name / "report").markdown_path.read_text())
        else:
            table = {metric: (value, definition) for metric, value, definition in
                     metrics_rows(m, read_state_log(log_file).scenario())}
        if name == "tank":  # H_min - H at the samples
            assert m["passivity"]["violation"] == pytest.approx(data["passivity"]["violation"], abs=1e-9)
            assert "lowest tank" in table
        else:  # the allowance is not logged
            assert table["passivity violation, master"][0] == "n/a"
            assert "not the log" in table["passivity violation, master"][1]
        if name == "mmt":
            for key, value in data["mmt"].items():  # the log's last sample is the final step
                assert m["mmt"][key] == (value if value is None else pytest.approx(value, rel=1e-12)), key
            assert table["MMT final estimate"] == rows((run / "report" / "report.md").read_text())[
                "MMT final estimate"]
        else:
            assert "mmt" not in m


def test_a_report_of_another_law_clears_the_passivity_figures(mmt_run, adaptive_run, tmp_path):
    assert {f"{stem}.png" for stem in PASSIVITY_FIGURES} <= set(report_files())
    report_run(mmt_run[0], tmp_path)
    assert (tmp_path / "energy.png").is_file() and (tmp_path / "mmt_estimate.png").is_file()
    report_run(adaptive_run[0], tmp_path)
    assert not (tmp_path / "energy.png").exists() and not (tmp_path / "mmt_estimate.png").exists()


def test_a_task_space_tank_run_reports_its_own_tank_floor(tmp_path):
    """task_tank keeps its keys in [controller.task_tank]: the report's floor is that table's tank_min."""
    overrides = ['master.arm="mtm"', 'slave.arm="psm"', 'simulation.integrator="implicitfast"',
                 'controller.law="task_tank"', "controller.task_tank.tank_min=0.02", "simulation.duration=0.5"]
    s = load_scenario(None, overrides)
    assert simulate(s, tmp_path, progress=False, scene=False).status == "ok"
    table = {metric: definition for metric, _, definition in metrics_rows(summary(tmp_path), s)}
    assert "H_min = 0.02 J" in table["lowest tank"]
    fig = _energy(read_state_log(tmp_path), "energy")
    assert any("0.02 J" in (line.get_label() or "") for ax in fig.axes for line in ax.get_lines())
    plt.close(fig)
