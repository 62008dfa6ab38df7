"""Named scenarios (scenarios/*.toml, installed as telesurg.scenarios): listed, loaded, run by name, and
the two surgical tasks doing what their files say."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from _cli import cli, one_line

from telesurg.library import named_scenarios, resolve, scenarios_dir
from telesurg.mcaplog import read_state_log
from telesurg.runner import simulate
from telesurg.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent
REQUIRED = {"paper", "paper-unilateral", "lindbergh", "satellite", "beating-heart-palpation", "liver-retraction"}


def test_the_required_scenarios_ship_each_saying_what_it_is_and_where_its_numbers_come_from():
    named = {n.name: n for n in named_scenarios()}
    assert REQUIRED <= set(named)
    for n in named.values():
        assert n.what and n.source, n.name
        text = n.path.read_text()
        # every key line of the file carries a comment or sits under one (its numbers' origin)
        assert text.count("#") >= 4, n.name
    assert scenarios_dir() == ROOT / "scenarios" or (scenarios_dir() / "paper.toml").is_file()


def test_the_package_ships_them():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "telesurg.scenarios" in project["packages"]
    assert project["package-dir"]["telesurg.scenarios"] == "scenarios"
    assert project["package-data"]["telesurg.scenarios"] == ["*.toml", "sweeps/*.toml"]  # and the sweep specs


def test_paper_is_the_default_scenario():
    assert load_scenario(resolve("paper")) == Scenario()


@pytest.mark.parametrize("name", sorted(REQUIRED))
def test_each_named_scenario_loads_and_a_short_version_runs(name, tmp_path):
    scenario = load_scenario(resolve(name), ["simulation.duration=1.0"])
    result = simulate(scenario, tmp_path, progress=False, scene=False)
    assert result.status == "ok", result.message
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["controller"]["law"] == scenario.controller.law
    assert np.all(np.isfinite(summary["sync_error"]["rms"]))


def test_presets_and_laws_are_what_the_files_say():
    assert load_scenario(resolve("lindbergh")).channel.forward_delay == 0.078
    assert load_scenario(resolve("satellite")).channel.forward_delay == 0.3
    heart = load_scenario(resolve("beating-heart-palpation"))
    assert (heart.tissue.model, heart.tissue.contact, heart.tissue.motion, heart.operator.intent) == (
        "hunt_crossley", "unilateral", "cardiac", "waypoints")
    liver = load_scenario(resolve("liver-retraction"))
    assert liver.tissue.model in ("fractional", "kelvin_boltzmann") and liver.operator.intent == "waypoints"


def _hold(run, start, end):
    log = read_state_log(run)
    hold = (log.t >= start) & (log.t < end)
    return log, log["penetration"][hold], log["in_contact"][hold]


def test_the_palpation_presses_about_5_mm_into_the_beating_heart_and_holds_contact(tmp_path):
    simulate(load_scenario(resolve("beating-heart-palpation")), tmp_path, progress=False, scene=False)
    log, depth, contact = _hold(tmp_path, 4.0, 9.0)
    assert 4e-3 <= depth.mean() <= 6e-3, depth.mean()
    assert contact.min() == 1.0  # the heart never slips away from the tool during the hold
    assert depth.max() - depth.min() > 3e-3  # the heartbeat and breathing move it under the tool
    assert log["penetration"][log.t < 0.5].max() < 0  # it starts with a gap to close
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["tissue"]["time_above_limit"] > 0  # the heartbeat's peaks cross the task's limit
    assert log["penetration"][-1] < 0  # and the tool is withdrawn


def test_the_liver_retraction_holds_the_lobe_about_15_mm_aside_and_lets_it_go(tmp_path):
    simulate(load_scenario(resolve("liver-retraction")), tmp_path, progress=False, scene=False)
    log, depth, contact = _hold(tmp_path, 7.0, 12.0)
    assert 12e-3 <= depth.mean() <= 18e-3, depth.mean()
    assert contact.min() == 1.0
    assert log["penetration"][-1] < 0


def test_scenarios_lists_one_line_each_with_its_source():
    status, out, err = cli("scenarios")
    assert status == 0 and err == ""
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == [n.name for n in named_scenarios()]
    assert all("(source: " in line for line in lines)


def test_run_takes_a_name_and_writes_under_runs_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = cli("run", "lindbergh", "--set", "simulation.duration=0.2", "--no-scene", "--no-progress")
    assert status == 0, err
    assert (tmp_path / "runs" / "lindbergh" / "run.mcap").is_file()
    assert read_state_log(tmp_path / "runs" / "lindbergh").scenario().channel.preset == "transatlantic"


def test_a_path_still_works_and_an_unknown_name_exits_2_listing_the_names(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[simulation]\nduration = 0.1\n")
    status, _, err = cli("run", path, "--out", tmp_path / "out", "--no-scene", "--no-progress")
    assert status == 0, err
    status, _, err = cli("run", "no-such-scenario", "--out", tmp_path / "x")
    assert status == 2
    one_line(err, "no-such-scenario", *sorted(REQUIRED))
    assert not (tmp_path / "x").exists()


def test_scenario_prints_a_named_file_as_shipped_and_resolves_it_with_overrides():
    status, out, _ = cli("scenario", "satellite")
    assert status == 0 and out == resolve("satellite").read_text()
    status, out, _ = cli("scenario", "satellite", "--set", "simulation.duration=3")
    data = tomllib.loads(out)
    assert data["simulation"]["duration"] == 3.0 and data["channel"]["forward_delay"] == 0.3
