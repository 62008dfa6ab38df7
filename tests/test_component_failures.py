"""A user's component cannot fake success (issue 24, item 4): whatever it raises, BaseException included,
and whatever wrong thing it returns, ends the run with exit 1, summary.json "failed", its log kept, and one
line naming the key, the class and the method.

The BaseExceptions that would end a process (SystemExit, KeyboardInterrupt, ...) run as ``python -m
telesurg run`` children on the python engine, started together (module fixture) so that they share the
machine's cores; the other cases run the same command in this process (telesurg.cli.main), which is
much faster than a child's imports.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from _cli import cli, one_line

MODULE = textwrap.dedent('''
    import sys


    class Boom(BaseException):
        pass


    def fail(mode, good, k):
        """Raise or return the mode's mistake, else the good answer."""
        if mode == "exit":
            sys.exit(3)
        if mode == "kbd":
            raise KeyboardInterrupt("mine")
        if mode == "boom":
            raise Boom("custom")
        if mode == "generator":
            raise GeneratorExit
        if mode == "value":
            raise ValueError("bad value")
        if mode == "type":
            return "12" if len(good) == 2 else {"a": 1}
        if mode == "length":
            return (*good, 0.0)
        return good


    class Part:
        def __init__(self, params, context):
            self.mode, self.calls = params.get("mode", "ok"), 0
            if params.get("init"):
                raise SystemExit(4)

        def later(self, good, k=0):
            self.calls += 1
            return fail(self.mode, good, k) if self.calls > 3 else good


    class Law(Part):
        def message(self, q, dq, received):
            return (q[0], q[1])

        def torque(self, q, dq, received):
            return self.later((0.0, 0.0))


    class Net(Part):
        def receive(self, step):
            return None

        def send(self, step, sample):
            sample = tuple(sample)
            if self.calls > 3 and self.mode == "type":
                return (sample,)  # a malformed pair
            if self.calls > 3 and self.mode.startswith("step"):
                return sample, {"step-1": -1, "step+1": step + 1, "step1.5": 1.5}[self.mode]
            return self.later(sample, step), step


    class Force(Part):
        def force(self, t, tip, tip_velocity):
            return self.later((0.0, 0.0))
''')

KINDS = {"controller": ("controller.law", "Law", "torque"), "channel": ("channel.model", "Net", "send"),
         "tissue": ("tissue.model", "Force", "force"), "operator": ("operator.model", "Force", "force")}
RAISES = {"exit": "raised SystemExit: 3", "kbd": "raised KeyboardInterrupt: mine", "boom": "raised Boom: custom",
          "generator": "raised GeneratorExit", "value": "raised ValueError: bad value"}
RETURNS = {"type": "returned", "length": "returned"}
CASES = [(kind, mode) for kind in KINDS for mode in [*RAISES, *RETURNS]]
CASES += [("channel", "step-1"), ("channel", "step+1"), ("channel", "step1.5"), ("controller", "init"),
          ("channel", "init")]
#: Run as children: each BaseException on the controller, and one on each other kind.
CHILDREN = {("controller", m) for m in ("exit", "kbd", "boom", "generator", "init")} | {
    ("channel", "exit"), ("tissue", "kbd"), ("operator", "boom")}


def args(kind: str, mode: str, out) -> list[str]:
    key, cls, _ = KINDS[kind]
    custom = f"{kind}.custom.init=true" if mode == "init" else f'{kind}.custom.mode="{mode}"'
    return ["run", "--set", 'simulation.engine="python"',
            "--set", "simulation.duration=0.02", "--set", f'{key}="bad_components:{cls}"', "--set", custom,
            "--out", str(out)]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(exit status, stderr, out folder) of every case, the children run together."""
    root = tmp_path_factory.mktemp("failures")
    (root / "bad_components.py").write_text(MODULE)
    env = {**os.environ, "PYTHONPATH": str(root)}
    command = [sys.executable, "-m", "telesurg"]
    children = {case: (subprocess.Popen([*command, *args(*case, root / "-".join(case))], stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, env=env), root / "-".join(case))
                for case in sorted(CHILDREN)}
    done = {}
    sys.path.insert(0, str(root))
    try:
        for case in CASES:
            if case not in CHILDREN:
                status, _, err = cli(*args(*case, root / "-".join(case)))
                done[case] = status, err, root / "-".join(case)
    finally:
        sys.path.remove(str(root))
    for case, (child, out) in children.items():
        _, err = child.communicate(timeout=300)
        done[case] = child.returncode, err, out
    return done


@pytest.mark.parametrize("kind,mode", CASES)
def test_a_failing_component_fails_the_run_in_one_line(runs, kind, mode):
    status, err, out = runs[kind, mode]
    key, cls, method = KINDS[kind]
    assert status == 1, err
    if mode == "init":
        words = [f"{cls}(params, context) raised SystemExit: 4"]
    elif mode in RAISES:
        words = [f"{cls}.{method} {RAISES[mode]}"]
    elif mode.startswith("step"):
        words = [f"{cls}.{method} returned send_step", "expected (sample, send_step)", "0 <= send_step <="]
    else:
        words = [f"{cls}.{method} returned", "expected"]
    line = one_line(err, f"{key} = 'bad_components:{cls}': ", *words)
    assert "h1" not in line and "h2" not in line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and words[0] in summary["message"]
    status, text, err = cli("check", out / "run.mcap")
    assert status == 0 and "complete MCAP log" in text, (text, err)


def test_a_signal_is_still_a_signal_when_it_comes_inside_a_component(tmp_path):
    """SIGINT while a component's method runs is the user's Ctrl-C (130), not the component's failure."""
    (tmp_path / "slow_law.py").write_text(textwrap.dedent('''
        import time


        class Slow:
            def __init__(self, params, context):
                pass

            def message(self, q, dq, received):
                return (q[0], q[1])

            def torque(self, q, dq, received):
                print("in torque", flush=True)
                for _ in range(200):
                    time.sleep(0.01)  # the signal's handler runs in this frame
                return (0.0, 0.0)
    '''))
    child = subprocess.Popen([sys.executable, "-m", "telesurg", "run", "--set", 'simulation.engine="python"',
                              "--set", "simulation.duration=0.02", "--set", 'controller.law="slow_law:Slow"',
                              "--out", str(tmp_path / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert child.stdout.readline().strip() == "in torque"
    time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 130, err
    one_line(err, "interrupted by SIGINT")
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["status"] == "interrupted"
