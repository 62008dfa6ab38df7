"""Sweeps at scale: the fast paths are the slow ones' equals.

- a run's scenario, built from the base with only its keys set (replace_keys), equals the one
  built from the whole TOML data (scenario_from_dict), or fails with the same message;
- a buffer repacked from the last run's (RunSlot) equals, bit for bit, one laid out afresh;
- runs on a reused MjData give the summaries of runs made alone;
- the spec's expansion refuses what would silently drop an axis, before drawing or running.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from telesurg.config import ConfigError
from telesurg.engine.components import fill, lay_out, pack
from telesurg.engine.native import USERDATA_QUANTUM, RunSlot
from telesurg.library import resolve
from telesurg.model import plant_for
from telesurg.runner import simulate
from telesurg.scenario import STRUCTURAL_KEYS, read_scenario_file, reference_rows, replace_keys, scenario_from_dict
from telesurg.sweep import SweepError, load_sweep
from telesurg.sweep.spec import _assigned_data

SCENARIOS = ("paper", "satellite", "passivity-satellite", "dvrk-palpation", "beating-heart-palpation",
             "liver-retraction")
#: Numeric keys with a number as their default: the keys a sweep sets.
NUMERIC = [f"{section}.{key}" for section, key, default, *_ in reference_rows()
           if f"{section}.{key}" not in STRUCTURAL_KEYS and default.replace(".", "", 1).replace("-", "", 1)
           .replace("e", "", 1).isdigit()]


def _raw(name: str) -> dict:
    return read_scenario_file(resolve(name))


RAW = {name: _raw(name) for name in SCENARIOS}
BASES = {name: scenario_from_dict(data) for name, data in RAW.items()}


def _default(key: str) -> float:
    section, name = key.split(".", 1)
    return next(float(d) for s, k, d, *_ in reference_rows() if s == section and k == name)


values = st.one_of(st.floats(-1.0, 3.0), st.sampled_from([0.0, 1e-3, 0.5, 2.0, 1e6, -1e-9]),
                   st.integers(0, 5))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(SCENARIOS), st.lists(st.tuples(st.sampled_from(NUMERIC), values), min_size=1, max_size=3,
                                             unique_by=lambda kv: kv[0]), st.booleans())
def test_a_run_s_scenario_from_its_keys_alone_is_the_one_from_the_whole_data(name, assignments, scale):
    """Every check that spans keys runs on the result, so a bad combination fails the same way."""
    chosen = {key: (value * _default(key) if scale and isinstance(value, float) else value)
              for key, value in assignments}
    try:
        slow = scenario_from_dict(_assigned_data(RAW[name], chosen, frozenset()))
    except ConfigError as exc:
        with pytest.raises(ConfigError) as fast:
            replace_keys(BASES[name], chosen)
        if len(chosen) == 1:  # with two bad keys, either may be named first
            assert str(fast.value) == str(exc)
        return
    assert replace_keys(BASES[name], chosen) == slow
    assert replace_keys(BASES[name], chosen, check=False) == slow


def test_a_structural_key_is_left_to_the_whole_data():
    with pytest.raises(ValueError, match="changes how other keys are read"):
        replace_keys(BASES["paper"], {"slave.arm": "psm"})


def _fresh_image(scenario, row_capacity: int, event_capacity: int) -> np.ndarray:
    packs = pack(scenario)
    buffer = lay_out(scenario, packs, row_capacity, event_capacity, USERDATA_QUANTUM)
    fill(buffer, plant_for(scenario, buffer.size))
    return buffer.image


@pytest.mark.parametrize("spec", ["delay-gain-map", "law-league", "tissue-stiffness", "passivity-league",
                                  "dvrk-pf-stability"])
def test_a_repacked_buffer_is_the_one_laid_out_afresh_bit_for_bit(spec):
    """Consecutive runs of each shipped sweep on one slot: repacked or laid out, the same image."""
    from telesurg.sweep.spec import spec_path

    sweep = load_sweep(spec_path(spec))
    slot = RunSlot()
    picks = np.random.default_rng(0).choice(sweep.total, size=min(sweep.total, 24), replace=False)
    for i in sorted(int(k) for k in picks) + [0, 0]:
        scenario = sweep.scenario(i)
        _, data, buffer = slot.prepare(scenario, pack(scenario), 0, 2002)
        assert buffer.image.tobytes() == _fresh_image(scenario, 0, 2002).tobytes(), (spec, i)
        assert data.time == 0.0 and not data.userdata.any()
    assert slot.repacked + slot.laid_out == len(picks) + 2


def test_a_gain_sweep_repacks_and_its_runs_on_one_mjdata_equal_runs_made_alone():
    from telesurg.engine.native import callback
    from telesurg.runner import installed

    sweep = load_sweep(data={"set": {"simulation": {"duration": 0.3}}, "random": {
        "n": 12, "seed": 3, "controller": {"coupling_gain": {"uniform": [1.0, 20.0]},
                                            "leakage": {"uniform": [0.0, 0.5]}}}})
    slot = RunSlot()
    timing = ("wall_seconds", "real_time_factor", "cpu_seconds")
    with installed(callback()):
        on_slot = [simulate(r.scenario, None, progress=False, scene=False, callback_installed=True, overlap=False,
                            slot=slot).summary() for r in sweep.runs]
    assert slot.repacked == 11 and slot.laid_out == 1
    for run, summary in zip(sweep.runs, on_slot):
        alone = simulate(run.scenario, None, progress=False).summary()
        assert json.dumps({k: v for k, v in summary.items() if k not in timing}, sort_keys=True) == \
            json.dumps({k: v for k, v in alone.items() if k not in timing}, sort_keys=True)


def test_a_key_set_by_two_axes_is_refused():
    with pytest.raises(SweepError, match="sets controller.coupling_gain, which grid controller.coupling_gain"):
        load_sweep(data={"grid": {"controller": {"coupling_gain": [1.0, 2.0]}},
                         "random": {"n": 2, "controller": {"coupling_gain": {"uniform": [1.0, 2.0]}}}})
    with pytest.raises(SweepError, match="sets channel.seed, which repeats sets too"):
        load_sweep(data={"repeats": 3, "grid": {"channel": {"seed": [1, 2]}}})
    with pytest.raises(SweepError, match="sets tissue.stiffness, which grid tissue.stiffness sets too"):
        load_sweep(data={"grid": {"tissue": {"stiffness": [50.0, 80.0]},
                                  "both": {"keys": ["tissue.stiffness", "tissue.damping"], "values": [1.0]}}})


def test_a_huge_random_axis_is_refused_before_it_is_drawn():
    with pytest.raises(SweepError, match="expands to 1,000,000,000 runs, more than --max-runs 100,000"):
        load_sweep(data={"random": {"n": 1_000_000_000, "controller": {"leakage": {"uniform": [0.0, 0.5]}}}})


def test_the_table_of_run_parameters_is_columnar_and_in_the_runs_order():
    sweep = load_sweep(data={"set": {"simulation": {"duration": 0.1}}, "repeats": 2,
                             "grid": {"channel": {"forward_delay": [0.0, 0.01]},
                                      "controller": {"coupling_gain": [1.0, 2.0, 3.0]}}})
    columns = sweep.columns()
    assert columns["run"] == [r.key for r in sweep.runs]
    assert columns["seed"] == [r.seed for r in sweep.runs]
    for name in ("channel.forward_delay", "controller.coupling_gain"):
        assert columns[name] == [r.values[name] for r in sweep.runs]


# -- figures at any size -----------------------------------------------------------------------------

def _pd_map(tmp_path, name: str, extra: dict | None = None, law: str = "pd"):
    from telesurg.sweep import run_sweep

    data = {"set": {"simulation": {"duration": 0.3}, "controller": {"law": law}},
            "grid": {"delay": {"keys": ["channel.forward_delay", "channel.backward_delay"],
                               "values": [0.0, 0.05, 0.1, 0.2]},
                     "controller": {f"{law}": {"stiffness": [20.0, 100.0, 400.0]}} if law != "adaptive" else
                     {"coupling_gain": [1.0, 2.0, 4.0]}}, **(extra or {})}
    run_sweep(load_sweep(data=data), tmp_path / name, jobs=1)
    return tmp_path / name


def test_the_pd_map_s_boundary_is_nuno_s_curve_where_the_margin_is_one(tmp_path):
    """The contour drawn is rho = 4 B^2 / (K^2 (T_f + T_b)^2) = 1, i.e. K = 2 B / (2 d) on a linked delay
    axis with B = 20: K d = 20, to the tracing grid's resolution (240 points over each axis)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.contour import ContourSet

    from telesurg.sweep.report import _Layout, _trace_boundary, boundary, draw, load_results

    folder = _pd_map(tmp_path, "pd")
    description, columns = load_results(folder)
    layout = _Layout(description, columns)
    condition, margin = boundary(layout, "delay", "controller.pd.stiffness")
    assert condition.law == "pd"
    assert margin(np.array(0.1), np.array(200.0)) == pytest.approx(1.0, rel=1e-12)  # closed form: 4*20^2/(200^2*0.2^2)
    fig, ax = plt.subplots()
    label = _trace_boundary(ax, layout, "delay", "controller.pd.stiffness", np.array([0.01, 0.2]),
                            np.array([20.0, 400.0]), ("linear", "log"))
    assert label.startswith("Nuno et al.")
    vertices = np.concatenate([p.vertices for c in ax.get_children() if isinstance(c, ContourSet)
                               for p in c.get_paths()])
    plt.close(fig)
    assert np.allclose(vertices[:, 0] * vertices[:, 1], 20.0, rtol=0.02)
    report = draw(folder)
    assert [p.name for p in report.figures] == ["stability_map.png"]


def test_a_map_lays_out_even_values_linearly_geometric_ones_on_a_log_scale_and_others_as_equal_cells():
    from telesurg.sweep.report import axis_mode

    assert axis_mode(np.array([0.0, 0.2, 0.4, 0.6, 0.8])) == "linear"
    assert axis_mode(np.array([0.3, 1.0, 3.0, 10.0, 30.0, 100.0])) == "log"
    assert axis_mode(np.array([0.0, 0.025, 0.05, 0.1, 0.2, 0.4, 0.8])) == "index"  # a zero, then doubling
    assert axis_mode(np.array([1.0, 5.0, 10.0, 20.0, 40.0, 80.0])) == "index"


def test_passive_pd_draws_lee_spong_s_boundary_only_for_a_given_dissipation(tmp_path):
    from telesurg.sweep.report import _Layout, boundary, load_results

    derived = _Layout(*load_results(_pd_map(tmp_path, "derived", law="passive_pd")))
    condition, margin = boundary(derived, "delay", "controller.passive_pd.stiffness")
    assert margin(np.array(0.1), np.array(100.0)) is None  # K_dis derived from the delays: 1 everywhere
    given = _Layout(*load_results(_pd_map_given(tmp_path)))
    condition, margin = boundary(given, "delay", "controller.passive_pd.stiffness")
    assert condition.law == "passive_pd"
    assert margin(np.array(0.1), np.array(100.0)) == pytest.approx(5.0 / (0.5 * 0.2 * 100.0))


def _pd_map_given(tmp_path):
    from telesurg.sweep import run_sweep

    data = {"set": {"simulation": {"duration": 0.3}, "controller": {"law": "passive_pd",
                                                                    "passive_pd": {"dissipation": 5.0}}},
            "grid": {"delay": {"keys": ["channel.forward_delay", "channel.backward_delay"], "values": [0.0, 0.1]},
                     "controller": {"passive_pd": {"stiffness": [50.0, 100.0]}}}}
    run_sweep(load_sweep(data=data), tmp_path / "given", jobs=1)
    return tmp_path / "given"


def test_a_law_without_an_analytic_condition_or_a_law_axis_draws_no_boundary(tmp_path):
    from telesurg.sweep.report import _Layout, boundary, load_results

    layout = _Layout(*load_results(_pd_map(tmp_path, "adaptive", law="adaptive")))
    assert boundary(layout, "delay", "controller.coupling_gain") is None


def test_a_third_grid_axis_gives_small_multiples_and_random_axes_a_scatter(tmp_path):
    from telesurg.sweep import run_sweep
    from telesurg.sweep.report import draw

    cube = {"set": {"simulation": {"duration": 0.2}, "controller": {"law": "pd"}},
            "grid": {"channel": {"forward_delay": [0.0, 0.1]}, "controller": {"pd": {
                "stiffness": [20.0, 100.0], "damping": [5.0, 10.0, 20.0]}}}}
    run_sweep(load_sweep(data=cube), tmp_path / "cube", jobs=1)
    report = draw(tmp_path / "cube")
    assert [p.name for p in report.figures] == ["stability_map.png"]
    random = {"set": {"simulation": {"duration": 0.2}}, "random": {"n": 30, "controller": {
        "coupling_gain": {"loguniform": [1.0, 100.0]}, "leakage": {"uniform": [0.0, 0.5]}}}}
    run_sweep(load_sweep(data=random), tmp_path / "random", jobs=1)
    assert [p.name for p in draw(tmp_path / "random").figures] == ["scatter.png"]
