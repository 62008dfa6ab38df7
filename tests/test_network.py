"""The network of MODELS.md section 2, re-derived from logged runs and checked against its figures.

The logged forward_age, backward_age and sync_error are compared, step by
step and exactly, with an independent simulation of the packet process
(tests/spec_model.py: send every P steps, D_s = max(0, round((T(t_s) +
J_s)/dt)), keep the newest arrived packet, playout buffer, t = 0 sample
first) fed with the same per-packet draws. Exact equality is right there: ages
are (k - s) dt and sync errors one subtraction of logged floats, computed the
same way.
"""

import json
import math

import numpy as np
import pytest
from _cli import cli, one_line
from spec_model import base_args, direction, network_figures, run_and_read, state_messages

from telesurg.network.draws import gilbert_elliott_states, jitter_draws, loss_draws, packet_draws, streams
from telesurg.scenario import ScenarioError, load_scenario


def scenario(*overrides, duration=0.3):
    return load_scenario(None, [*base_args(duration), *overrides])


def check_ages(s, log, min_steps=0):
    """Ages and sync error exactly as the spec's packet process gives them; returns both directions."""
    dt = s.simulation.timestep
    f, b = direction(s, "forward", min_steps), direction(s, "backward", min_steps)
    np.testing.assert_array_equal(log["forward_age"], f.age() * dt)
    np.testing.assert_array_equal(log["backward_age"], b.age() * dt)
    np.testing.assert_array_equal(log["sync_error"], log["master.q"][f.source()] - log["slave.q"])
    return f, b


def check_counters(s, summary, f, b):
    """Counters exactly; ages to 1e-12 relative (a sum of whole steps times dt, in another order)."""
    dt = s.simulation.timestep
    for name, d in (("forward", f), ("backward", b)):
        got, want = summary["network"][name], network_figures(d, dt)
        assert {k: got[k] for k in ("sent", "lost", "stale")} == {k: want[k] for k in ("sent", "lost", "stale")}
        assert got["max_age"] == pytest.approx(want["max_age"], rel=1e-12, abs=0)
        assert got["mean_age"] == pytest.approx(want["mean_age"], rel=1e-12, abs=0)


# -- sending and the delay profile ----------------------------------------------------------------

def test_send_period_holds_the_latest_multiple_of_p(tmp_path):
    """P = 5 steps, D = 10 steps: at k >= 10 the slave holds step 5 floor((k - 10) / 5)."""
    s = scenario("channel.send_period=0.005", "channel.forward_delay=0.01", "channel.backward_delay=0.003")
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log)
    k = np.arange(s.steps + 1)
    np.testing.assert_array_equal(f.held, np.where(k >= 10, 5 * ((k - 10) // 5), -1))
    assert summary["network"]["forward"]["sent"] == s.steps // 5 + 1  # steps 0, 5, ..., n
    check_counters(s, summary, f, b)


@pytest.mark.parametrize("value", ["0.0015", "0.0005"])
def test_send_period_must_be_whole_steps(value):
    status, _, err = cli("run", "--set", f"channel.send_period={value}", "--out", "/nonexistent/x")
    assert status == 2
    one_line(err, "channel.send_period")


def test_sinusoidal_delay_profile(tmp_path):
    """T(t) = base + A sin(2 pi f t), per packet at its send time, rounded to whole steps."""
    s = scenario("channel.forward_delay=0.04", "channel.delay_amplitude=0.02", "channel.delay_frequency=5",
                 "channel.backward_delay=0.01")
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log)
    dt = s.simulation.timestep
    expected = [round((0.04 + 0.02 * math.sin(2 * math.pi * 5 * k * dt)) / dt) for k in f.sends]
    np.testing.assert_array_equal(f.delays, expected)
    assert set(f.delays) >= {20, 60}  # the profile's extremes were reached
    # both directions share the profile: the backward delay dips to max(0, 10 - 20) = 0 steps
    assert (b.delays == 0).any() and log["backward_age"].min() == 0.0
    check_counters(s, summary, f, b)


@pytest.mark.parametrize("amplitude,frequency,ok", [(0.05, 3.0, True), (0.1, 2.0, False), (0.2, 1.0, False)])
def test_sinusoidal_profile_needs_2_pi_a_f_below_one(amplitude, frequency, ok):
    args = [f"channel.delay_amplitude={amplitude}", f"channel.delay_frequency={frequency}"]
    if ok:
        load_scenario(None, args)
        return
    with pytest.raises(ScenarioError, match="2 pi A f"):
        load_scenario(None, args)
    status, _, err = cli("run", *(x for a in args for x in ("--set", a)), "--out", "/nonexistent/x")
    assert status == 2
    one_line(err, "channel.delay_amplitude", "< 1")


# -- jitter and loss in runs --------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["uniform", "normal", "exponential", "pareto"])
def test_each_jitter_kind_in_a_run(tmp_path, kind):
    s = scenario(f'channel.jitter="{kind}"', "channel.jitter_scale=0.008", "channel.forward_delay=0.02",
                 "channel.backward_delay=0.01", "channel.seed=3")
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log)
    assert len(set(f.delays.tolist())) > 5  # the jitter did vary the delays
    check_counters(s, summary, f, b)


@pytest.mark.parametrize("loss", [["channel.loss=\"bernoulli\"", "channel.loss_rate=0.3"],
                                  ["channel.loss=\"gilbert_elliott\"", "channel.ge_good_to_bad=0.1",
                                   "channel.ge_bad_to_good=0.3"],
                                  ["channel.loss=\"gilbert_elliott\"", "channel.ge_good_to_bad=0.2",
                                   "channel.ge_bad_to_good=0.2", "channel.ge_loss_good=0.1",
                                   "channel.ge_loss_bad=0.7"]], ids=["bernoulli", "ge", "ge-partial"])
def test_loss_in_a_run(tmp_path, loss):
    s = scenario(*loss, "channel.forward_delay=0.01", "channel.backward_delay=0.02", "channel.seed=5")
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log)
    assert f.lost > 10 and b.lost > 10
    check_counters(s, summary, f, b)


def test_everything_at_once_with_wave_variables(tmp_path):
    """Jitter, loss, a period, a profile and a playout buffer together; wave's one-step floor."""
    s = scenario('controller.law="wave"', 'channel.jitter="exponential"', "channel.jitter_scale=0.004",
                 'channel.loss="bernoulli"', "channel.loss_rate=0.1", "channel.send_period=0.002",
                 "channel.delay_amplitude=0.003", "channel.delay_frequency=4", "channel.playout_delay=0.006",
                 "channel.forward_delay=0.002", "channel.backward_delay=0.001", "channel.seed=9")
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log, min_steps=1)
    check_counters(s, summary, f, b)


# -- keep latest and the playout buffer ----------------------------------------------------------

def test_keep_latest_discards_out_of_order_arrivals(tmp_path):
    """A trace that reorders packets, worked by hand (delays 4, 1, 1, 6, 1, 2 ms, cycled).

    Packet s arrives at s + D_s; at step k the newest arrived is held. Packet 0 arrives at 4 after 1
    and 2 are held; 3 and 8 arrive together at 9 (8 held); 6 at 10, 9 at 15, 12 at 16 are older than
    what is held: 0, 3, 6, 9 and 12 are stale.
    """
    trace = tmp_path / "reorder.txt"
    trace.write_text("4\n1\n1\n6\n1\n2\n")
    s = load_scenario(None, ["simulation.duration=0.016", "simulation.log_rate=1000",
                             f'channel.forward_trace="{trace}"'])
    log, summary = run_and_read(s, tmp_path / "run", scene=False)
    held = [-1, -1, 1, 2, 2, 4, 4, 5, 7, 8, 8, 10, 10, 11, 13, 14, 14]
    k = np.arange(17)
    np.testing.assert_array_equal(log["forward_age"], (k - np.maximum(held, 0)) * 0.001)
    np.testing.assert_array_equal(log["sync_error"], log["master.q"][np.maximum(held, 0)] - log["slave.q"])
    assert summary["network"]["forward"] | {} == {
        "sent": 17, "lost": 0, "stale": 5, "mean_age": pytest.approx(np.mean(k - np.maximum(held, 0)) * 0.001),
        "max_age": pytest.approx(0.002)}
    f, b = check_ages(s, log)
    np.testing.assert_array_equal(f.held, held)


@pytest.mark.parametrize("kind,scale", [("uniform", 0.004), ("exponential", 0.0007)])
def test_playout_buffer_turns_bounded_jitter_into_a_constant_delay(tmp_path, kind, scale):
    """With every D_s <= N_p the slave holds exactly the sample sent N_p steps ago, as a constant delay
    of N_p would (exponential jitter is unbounded; at this scale and seed no draw exceeds the slack)."""
    s = scenario(f'channel.jitter="{kind}"', f"channel.jitter_scale={scale}", "channel.forward_delay=0.01",
                 "channel.backward_delay=0.01", "channel.playout_delay=0.015", "channel.seed=2")
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log)
    assert f.delays.max() <= 15 and len(set(f.delays.tolist())) >= 3
    k = np.arange(s.steps + 1)
    np.testing.assert_array_equal(f.held, np.where(k >= 15, k - 15, -1))
    np.testing.assert_array_equal(log["forward_age"], np.minimum(k, 15) * 0.001)
    constant = scenario("channel.forward_delay=0.015", "channel.backward_delay=0.015")
    c_log, _ = run_and_read(constant, tmp_path / "constant", scene=False)
    np.testing.assert_array_equal(log["slave.tau"], c_log["slave.tau"])  # the same run as a constant delay
    np.testing.assert_array_equal(log["master.q"], c_log["master.q"])
    # without the buffer the same draws give a varying age
    bare = scenario(f'channel.jitter="{kind}"', f"channel.jitter_scale={scale}", "channel.forward_delay=0.01",
                    "channel.seed=2")
    assert len(set(direction(bare, "forward").age()[20:].tolist())) >= 3
    check_counters(s, summary, f, b)


# -- traces ------------------------------------------------------------------------------------

def test_trace_relative_to_the_scenario_file_cycled_lost_and_embedded(tmp_path, monkeypatch):
    """Lines: 3 ms, 'lost', empty (lost), 2 ms; cycled; the path is the scenario file's; the content is
    in the log, so --from re-runs it after the file is gone."""
    folder = tmp_path / "scenario"
    (folder / "traces").mkdir(parents=True)
    (folder / "traces" / "f.txt").write_text("3\nlost\n\n2.0\n")
    (folder / "traces" / "b.txt").write_text("1.0\n7\n")
    (folder / "s.toml").write_text('[simulation]\nduration = 0.05\nlog_rate = 1000\n[channel]\n'
                                   'forward_trace = "traces/f.txt"\nbackward_trace = "traces/b.txt"\n'
                                   'jitter = "normal"\njitter_scale = 0.5\nloss = "bernoulli"\nloss_rate = 1.0\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    status, _, err = cli("run", folder / "s.toml", "--out", tmp_path / "a")
    assert status == 0, err
    from telesurg.mcaplog import read_state_log

    log = read_state_log(tmp_path / "a")
    s = log.scenario()
    assert s.channel.forward_trace_ms[0] == 3.0 and math.isnan(s.channel.forward_trace_ms[1])
    assert math.isnan(s.channel.forward_trace_ms[2]) and s.channel.forward_trace_ms[3] == 2.0
    assert s.channel.backward_trace_ms == (1.0, 7.0)
    f, b = check_ages(s, log)
    # the trace replaces base, jitter and loss: packet s has 3, lost, lost, 2 ms by s mod 4
    np.testing.assert_array_equal(f.delays[:8], [3, -1, -1, 2, 3, -1, -1, 2])
    np.testing.assert_array_equal(b.delays[:4], [1, 7, 1, 7])
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["network"]["forward"]["lost"] == sum(1 for k in range(51) if k % 4 in (1, 2))
    check_counters(s, summary, f, b)
    # the content travels in the log
    (folder / "traces" / "f.txt").unlink()
    (folder / "traces" / "b.txt").unlink()
    status, _, err = cli("run", "--from", tmp_path / "a" / "run.mcap", "--out", tmp_path / "b")
    assert status == 0, err
    assert state_messages(tmp_path / "a") == state_messages(tmp_path / "b")


@pytest.mark.parametrize("text,line", [("3\n4\nabc\n", 3), ("-1\n", 1), ("2\n\n5\ninf\n", 4)])
def test_a_malformed_trace_names_its_line(tmp_path, text, line):
    (tmp_path / "t.txt").write_text(text)
    (tmp_path / "s.toml").write_text('[channel]\nforward_trace = "t.txt"\n')
    status, _, err = cli("run", tmp_path / "s.toml", "--out", tmp_path / "out")
    assert status == 2
    one_line(err, "channel.forward_trace", f"line {line}")


def test_a_missing_trace_file_is_refused(tmp_path):
    (tmp_path / "s.toml").write_text('[channel]\nbackward_trace = "nowhere.txt"\n')
    status, _, err = cli("run", tmp_path / "s.toml", "--out", tmp_path / "out")
    assert status == 2
    one_line(err, "channel.backward_trace", "nowhere.txt")


def test_overriding_a_trace_reads_the_new_file(tmp_path, monkeypatch):
    """--set channel.forward_trace on a scenario that names another trace uses the one given last."""
    (tmp_path / "a.txt").write_text("5\n")
    (tmp_path / "b.txt").write_text("9\n")
    (tmp_path / "s.toml").write_text('[channel]\nforward_trace = "a.txt"\n')
    monkeypatch.chdir(tmp_path)
    assert load_scenario(tmp_path / "s.toml").channel.forward_trace_ms == (5.0,)
    assert load_scenario(tmp_path / "s.toml", ['channel.forward_trace="b.txt"']).channel.forward_trace_ms == (9.0,)
    assert load_scenario(tmp_path / "s.toml", ['channel.forward_trace=""']).channel.forward_trace_ms == ()
    # and on --from: the log's embedded trace gives way to the file named (relative to the cwd)
    s = load_scenario(tmp_path / "s.toml", ["simulation.duration=0.01"])
    run_and_read(s, tmp_path / "run", scene=False)
    from telesurg.mcapcheck import logged_scenario

    assert logged_scenario(tmp_path / "run").channel.forward_trace_ms == (5.0,)
    again = logged_scenario(tmp_path / "run", ['channel.forward_trace="b.txt"'])
    assert again.channel.forward_trace_ms == (9.0,)


def test_a_trace_named_by_set_is_relative_to_the_working_directory(tmp_path, monkeypatch):
    """A path in the file is the file's; a path typed on the command line is the shell's, like any CLI path."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "t.txt").write_text("3\n")
    (tmp_path / "t.txt").write_text("7\n")
    (tmp_path / "sub" / "s.toml").write_text('[channel]\nforward_trace = "t.txt"\n')
    monkeypatch.chdir(tmp_path)
    assert load_scenario(tmp_path / "sub" / "s.toml").channel.forward_trace_ms == (3.0,)
    given = load_scenario(tmp_path / "sub" / "s.toml", ['channel.forward_trace="t.txt"'])
    assert given.channel.forward_trace_ms == (7.0,)


# -- presets ------------------------------------------------------------------------------------

#: MODELS.md's table, typed in from the spec: (base s, normal jitter sd s, loss keys)
PRESET_TABLE = {
    "lan": (0.002, 0.0005, {"loss": "bernoulli", "loss_rate": 0.001}),
    "metro_5g": (0.015, 0.003, {"loss": "bernoulli", "loss_rate": 0.005}),
    "transatlantic": (0.078, 0.005, {"loss": "gilbert_elliott", "ge_good_to_bad": 0.005, "ge_bad_to_good": 0.5}),
    "satellite": (0.3, 0.02, {"loss": "gilbert_elliott", "ge_good_to_bad": 0.02, "ge_bad_to_good": 0.5}),
}


@pytest.mark.parametrize("name", sorted(PRESET_TABLE))
def test_presets_fill_only_unset_keys(name):
    base, sd, loss = PRESET_TABLE[name]
    c = load_scenario(None, [f'channel.preset="{name}"']).channel
    assert (c.forward_delay, c.backward_delay, c.jitter, c.jitter_scale) == (base, base, "normal", sd)
    for key, value in loss.items():
        assert getattr(c, key) == value
    if loss["loss"] == "gilbert_elliott":  # ~1% and ~4%: the stationary loss with the default loss keys
        p, r = loss["ge_good_to_bad"], loss["ge_bad_to_good"]
        assert round(p / (p + r), 2) == {"transatlantic": 0.01, "satellite": 0.04}[name]
    # keys the scenario sets stay as set, key by key
    c = load_scenario(None, [f'channel.preset="{name}"', "channel.forward_delay=0.25", 'channel.jitter="uniform"',
                             'channel.loss="none"']).channel
    assert (c.forward_delay, c.backward_delay, c.jitter, c.jitter_scale, c.loss) == (0.25, base, "uniform", sd,
                                                                                      "none")


def test_a_preset_in_a_file_with_an_override(tmp_path):
    (tmp_path / "s.toml").write_text('[channel]\npreset = "satellite"\nbackward_delay = 0.2\n')
    c = load_scenario(tmp_path / "s.toml", ["channel.jitter_scale=0.001"]).channel
    assert (c.forward_delay, c.backward_delay, c.jitter_scale, c.loss) == (0.3, 0.2, 0.001, "gilbert_elliott")


def test_an_unknown_preset_lists_the_names():
    status, _, err = cli("run", "--set", 'channel.preset="moon"', "--out", "/nonexistent/x")
    assert status == 2
    one_line(err, "channel.preset", "lan", "metro_5g", "transatlantic", "satellite")


def test_a_preset_run_and_its_counters(tmp_path):
    s = scenario('channel.preset="metro_5g"', "channel.seed=4", duration=0.5)
    log, summary = run_and_read(s, tmp_path, scene=False)
    f, b = check_ages(s, log)
    check_counters(s, summary, f, b)


# -- randomness ---------------------------------------------------------------------------------

RANDOM = ['channel.jitter="normal"', "channel.jitter_scale=0.005", 'channel.loss="gilbert_elliott"',
          "channel.ge_good_to_bad=0.05", "channel.forward_delay=0.02"]


def test_a_fixed_seed_gives_bit_identical_runs_and_another_seed_differs(tmp_path):
    runs = {}
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        run_and_read(scenario(*RANDOM, f"channel.seed={seed}"), tmp_path / name, scene=False)
        runs[name] = state_messages(tmp_path / name)
    assert runs["a"] == runs["b"]
    assert runs["a"] != runs["c"]


def test_seed_streams_are_independent_per_direction_and_per_kind():
    c = scenario(*RANDOM, "channel.seed=7").channel
    f, b = packet_draws(c, "forward", 2000), packet_draws(c, "backward", 2000)
    assert not np.array_equal(np.isnan(f), np.isnan(b)) and not np.allclose(np.nan_to_num(f), np.nan_to_num(b))
    # changing the jitter model leaves the loss pattern as it was
    other = scenario(*RANDOM, "channel.seed=7", 'channel.jitter="uniform"').channel
    np.testing.assert_array_equal(np.isnan(packet_draws(other, "forward", 2000)), np.isnan(f))


def test_a_formula_channel_ignores_the_seed(tmp_path):
    run_and_read(scenario("channel.seed=1"), tmp_path / "a", scene=False)
    run_and_read(scenario("channel.seed=99"), tmp_path / "b", scene=False)
    assert state_messages(tmp_path / "a") == state_messages(tmp_path / "b")


# -- statistics of the draws ---------------------------------------------------------------------

N = 200_000


def draws_of(*overrides, n=N):
    return packet_draws(scenario(*overrides).channel, "forward", n)


@pytest.mark.parametrize("kind,mean,sd,kurtosis", [
    ("uniform", 0.0, 1 / math.sqrt(3), 1.8), ("normal", 0.0, 1.0, 3.0), ("exponential", 1.0, 1.0, 9.0)])
def test_jitter_mean_and_sd_match_the_configured_figures(kind, mean, sd, kurtosis):
    """Sample mean and sd of 200 000 draws (w = 4 ms) within 5 standard errors of the configured figures.

    SE(mean) = sd / sqrt(n); SE(sd) = sd sqrt((kurtosis - 1) / (4 n)) (the large-sample variance of a
    sample sd). Five standard errors fail a correct implementation with probability below 1e-6 for any
    seed, while a wrong scale (w/2, 2w, a variance where an sd belongs) misses by hundreds of them.
    """
    w = 0.004
    j = draws_of(f'channel.jitter="{kind}"', f"channel.jitter_scale={w}")
    assert j.size == N and np.isfinite(j).all()
    se_mean = sd * w / math.sqrt(N)
    se_sd = sd * w * math.sqrt((kurtosis - 1) / (4 * N))
    assert abs(j.mean() - mean * w) < 5 * se_mean
    assert abs(j.std() - sd * w) < 5 * se_sd
    if kind == "uniform":
        assert j.min() >= -w and j.max() <= w
    if kind == "exponential":
        assert j.min() >= 0.0


@pytest.mark.parametrize("shape", [3.0, 6.0])
def test_pareto_jitter_is_lomax(shape):
    """Lomax(w, a): P(J > x) = (1 + x/w)^-a, mean w/(a - 1), sd w sqrt(a / ((a-1)^2 (a-2))).

    The empirical CDF is within the Kolmogorov-Smirnov critical distance 1.95/sqrt(n) (significance
    0.001) of the Lomax CDF. The mean is within 5 standard errors (sd / sqrt(n)). For a = 6 the sd is
    checked too, within 5 SE, SE(sd) = sd sqrt((kurtosis - 1)/(4 n)) with Lomax's kurtosis 38.7 (for
    a = 3 the fourth moment is infinite, so the sample sd has no such bound and is not checked).
    """
    w = 0.002
    j = np.sort(draws_of('channel.jitter="pareto"', f"channel.jitter_scale={w}", f"channel.pareto_shape={shape}"))
    assert j.min() >= 0.0
    cdf = 1.0 - (1.0 + j / w) ** -shape
    ecdf_hi, ecdf_lo = np.arange(1, N + 1) / N, np.arange(N) / N
    assert max(np.max(ecdf_hi - cdf), np.max(cdf - ecdf_lo)) < 1.95 / math.sqrt(N)
    sd = w * math.sqrt(shape / ((shape - 1) ** 2 * (shape - 2)))
    assert abs(j.mean() - w / (shape - 1)) < 5 * sd / math.sqrt(N)
    if shape == 6.0:
        a = shape
        excess = 6 * (a ** 3 + a ** 2 - 6 * a - 2) / (a * (a - 3) * (a - 4))
        assert abs(j.std() - sd) < 5 * sd * math.sqrt((excess + 2) / (4 * N))


def test_bernoulli_loss_rate():
    """The lost fraction of 200 000 packets within 5 binomial standard errors sqrt(p (1 - p) / n)."""
    p = 0.07
    lost = np.isnan(draws_of('channel.loss="bernoulli"', f"channel.loss_rate={p}"))
    assert abs(lost.mean() - p) < 5 * math.sqrt(p * (1 - p) / N)


def bursts(lost: np.ndarray) -> np.ndarray:
    """Lengths of the runs of consecutive lost packets."""
    edges = np.diff(np.concatenate([[0], lost.astype(int), [0]]))
    return np.nonzero(edges == -1)[0] - np.nonzero(edges == 1)[0]


def test_gilbert_elliott_stationary_loss_and_mean_burst():
    """Default loss probabilities (0 in Good, 1 in Bad): loss = p/(p+r), mean burst 1/r packets.

    The loss indicator is the Bad state, a two-state chain with eigenvalue lam = 1 - p - r, so the
    variance of its mean over n packets is pi_B pi_G (1 + lam) / ((1 - lam) n); bursts are geometric
    with mean 1/r and sd sqrt(1 - r)/r, and about n pi_B r of them occur. Both within 5 SE.
    """
    p, r = 0.03, 0.4
    lost = np.isnan(draws_of('channel.loss="gilbert_elliott"', f"channel.ge_good_to_bad={p}",
                             f"channel.ge_bad_to_good={r}"))
    pi_b = p / (p + r)
    lam = 1 - p - r
    assert abs(lost.mean() - pi_b) < 5 * math.sqrt(pi_b * (1 - pi_b) * (1 + lam) / ((1 - lam) * N))
    runs = bursts(lost)
    assert abs(runs.size - N * pi_b * r) < 0.05 * N * pi_b * r
    assert abs(runs.mean() - 1 / r) < 5 * (math.sqrt(1 - r) / r) / math.sqrt(runs.size)


def test_gilbert_elliott_with_partial_loss_probabilities():
    """loss = (p lb + r lg)/(p + r). Its SE is bounded by the chain's term (lb - lg)^2 pi_B pi_G
    (1 + lam)/((1 - lam) n) plus the per-packet coin's E[l(1 - l)]/n; 5 SE."""
    p, r, lg, lb = 0.05, 0.25, 0.02, 0.6
    lost = np.isnan(draws_of('channel.loss="gilbert_elliott"', f"channel.ge_good_to_bad={p}",
                             f"channel.ge_bad_to_good={r}", f"channel.ge_loss_good={lg}",
                             f"channel.ge_loss_bad={lb}"))
    pi_b = p / (p + r)
    lam = 1 - p - r
    expected = (p * lb + r * lg) / (p + r)
    var = ((lb - lg) ** 2 * pi_b * (1 - pi_b) * (1 + lam) / (1 - lam)
           + pi_b * lb * (1 - lb) + (1 - pi_b) * lg * (1 - lg)) / N
    assert abs(lost.mean() - expected) < 5 * math.sqrt(var)


def test_gilbert_elliott_moves_before_packet_zero():
    """The chain starts Good and moves before each packet, packet 0 included: p = 1 loses packet 0."""
    always = draws_of('channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=1", "channel.ge_bad_to_good=0",
                      n=50)
    assert np.isnan(always).all()
    alternate = draws_of('channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=1", "channel.ge_bad_to_good=1",
                         n=50)
    np.testing.assert_array_equal(np.isnan(alternate), np.arange(50) % 2 == 0)  # B, G, B, G, ...
    never = draws_of('channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=0", n=50)
    assert not np.isnan(never).any()


def gilbert_elliott_loop(u: np.ndarray, p: float, r: float) -> np.ndarray:
    bad = False
    out = np.empty(u.size, dtype=bool)
    for i, x in enumerate(u):
        bad = (x >= r) if bad else (x < p)
        out[i] = bad
    return out


@pytest.mark.parametrize("p,r", [(0.01, 0.5), (0.3, 0.3), (0.5, 0.2), (0.9, 0.95), (0.0, 0.5), (1.0, 0.0),
                                 (1.0, 1.0), (0.0, 0.0), (0.7, 1.0)])
def test_vectorised_gilbert_elliott_chain_equals_a_loop(p, r):
    u = np.random.default_rng(int(p * 100 + r * 10)).random(20_000)
    np.testing.assert_array_equal(gilbert_elliott_states(u, p, r), gilbert_elliott_loop(u, p, r))


def test_loss_draws_follow_the_documented_streams():
    """GE: rng.random((n, 2)) of the direction's loss stream, column 0 moves the chain, column 1 loses."""
    c = scenario('channel.loss="gilbert_elliott"', "channel.ge_good_to_bad=0.2", "channel.ge_bad_to_good=0.3",
                 "channel.ge_loss_good=0.1", "channel.ge_loss_bad=0.8", "channel.seed=12").channel
    _, loss_rng = streams(12, "backward")
    u = loss_rng.random((5000, 2))
    bad = gilbert_elliott_loop(u[:, 0], 0.2, 0.3)
    expect = u[:, 1] < np.where(bad, 0.8, 0.1)
    _, rng = streams(12, "backward")
    np.testing.assert_array_equal(loss_draws(c, rng, 5000), expect)
    jitter_rng, _ = streams(12, "backward")
    np.testing.assert_array_equal(jitter_draws(c, jitter_rng, 10), np.zeros(10))


# -- defaults ----------------------------------------------------------------------------------

def test_every_new_key_at_its_default_is_the_paper_run(tmp_path):
    """Setting each key issues 9 and 10 added to its default changes no byte of the paper's run."""
    defaults = ['controller.law="adaptive"', "controller.leakage=0", 'channel.model="packets"',
                'channel.preset="none"', "channel.send_period=0.001", "channel.delay_amplitude=0",
                "channel.delay_frequency=0", 'channel.jitter="none"', "channel.jitter_scale=0",
                "channel.pareto_shape=3", 'channel.loss="none"', "channel.loss_rate=0",
                "channel.ge_good_to_bad=0.01", "channel.ge_bad_to_good=0.5", "channel.ge_loss_good=0",
                "channel.ge_loss_bad=1", "channel.playout_delay=0", 'channel.forward_trace=""',
                'channel.backward_trace=""', "channel.seed=0", 'tissue.model="kelvin_boltzmann"',
                'tissue.contact="attached"', 'tissue.motion="sinusoid"', 'operator.intent="sinusoid"',
                'operator.model="impedance"', "metrics.force_limit=1.0"]
    for name, extra in (("paper", []), ("explicit", defaults)):
        run_and_read(scenario(*extra, duration=0.5), tmp_path / name, scene=False)
    assert state_messages(tmp_path / "paper") == state_messages(tmp_path / "explicit")
    a = json.loads((tmp_path / "paper" / "summary.json").read_text())
    b = json.loads((tmp_path / "explicit" / "summary.json").read_text())
    for d in (a, b):
        d.pop("wall_seconds"), d.pop("real_time_factor"), d.pop("files")
    assert a == b
    # the paper's channel: constant 0.1 s both ways, nothing lost or stale
    for name in ("forward", "backward"):
        assert a["network"][name] | {} == {"sent": 501, "lost": 0, "stale": 0, "max_age": pytest.approx(0.1),
                                           "mean_age": pytest.approx(sum(min(k, 100) for k in range(501)) / 501e3)}


def test_channel_defaults_are_the_spec_figures():
    c = load_scenario(None).channel
    assert (c.forward_delay, c.backward_delay, c.send_period, c.delay_amplitude, c.delay_frequency) == (
        0.1, 0.1, None, 0.0, 0.0)
    assert (c.jitter, c.jitter_scale, c.pareto_shape, c.loss, c.loss_rate) == ("none", 0.0, 3.0, "none", 0.0)
    assert (c.ge_good_to_bad, c.ge_bad_to_good, c.ge_loss_good, c.ge_loss_bad) == (0.01, 0.5, 0.0, 1.0)
    assert (c.playout_delay, c.forward_trace, c.backward_trace, c.seed, c.preset) == (0.0, "", "", 0, "none")


@pytest.mark.parametrize("key", ["channel.loss_rate=1.5", "channel.ge_good_to_bad=-0.1", "channel.ge_loss_bad=2",
                                 'channel.jitter="gamma"', 'channel.loss="always"', "channel.playout_delay=0.0005"])
def test_bad_channel_values_exit_2_naming_the_key(key):
    status, _, err = cli("run", "--set", key, "--out", "/nonexistent/x")
    assert status == 2
    one_line(err, key.partition("=")[0])


def test_a_preset_set_on_a_logged_scenario_fills_its_keys(tmp_path):
    """--from a log with --set channel.preset: the log set every key, the preset still takes effect."""
    from telesurg.mcapcheck import logged_scenario
    from telesurg.runner import simulate

    simulate(load_scenario(None, ["simulation.duration=0.05"]), tmp_path, progress=False, scene=False)
    rerun = logged_scenario(tmp_path / "run.mcap", ["channel.preset=satellite"])
    assert (rerun.channel.forward_delay, rerun.channel.jitter, rerun.channel.loss) == (0.3, "normal",
                                                                                     "gilbert_elliott")
    kept = logged_scenario(tmp_path / "run.mcap", ["channel.preset=satellite", "channel.forward_delay=0.2"])
    assert (kept.channel.forward_delay, kept.channel.backward_delay) == (0.2, 0.3)
    assert logged_scenario(tmp_path / "run.mcap").channel.forward_delay == 0.1
