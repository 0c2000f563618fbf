"""The run kernel's contract holds in every strategy: a block's StopRun ends the run as
"stopped" with its rows, Ctrl-C keeps the rows, a non-finite value is caught at the step it
appears (also between recorded rows), a failing step names its node. The blocks are the
two-mass oscillator of test_master.py with its reaction gain swapped for a trapping one."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from crawlerfeed.block import StopRun
from crawlerfeed.blocks.signal_math import Gain
from crawlerfeed.diagram import load_diagram
from crawlerfeed.master import SimulationError, SimulationInterrupted, simulate
from test_master import TWO_MASSES

H = 1e-3
BASE = TWO_MASSES.replace("experiment: {stop: 1 s, step: 1e-3 s, master: gauss-seidel}",
                          "experiment: {stop: 0.2 s, step: 1e-3 s, output_interval: 10 ms}")
BONDS = "bonds:\n  nut: {effort: spring.F -> m1.F, flow: m1.v -> spring.v1}\n"

# (name, diagram text, master, coupling options): one of each way of stepping
STRATEGIES = [
    ("plain gauss-seidel", BASE, "gauss-seidel", None),
    ("plain jacobi", BASE, "jacobi", None),
    ("extrapolation 1", BASE, "gauss-seidel", {"extrapolation": 1}),
    ("extrapolation 2, jacobi", BASE, "jacobi", {"extrapolation": 2}),
    ("iterative", BASE, "gauss-seidel", {"algorithm": "iterative", "extrapolation": 1}),
    ("node steps", BASE.replace("m1: {type: mass,", "m1: {type: mass, step: 2,"), "gauss-seidel", None),
    ("bonds", BASE + BONDS, "gauss-seidel", None),
    ("adaptive error", BASE, "gauss-seidel", {"step_control": "error", "step_tol": 0.5}),
    ("adaptive energy, jacobi", BASE + BONDS, "jacobi", {"step_control": "energy", "step_tol": 0.5}),
]
IDS = [s[0] for s in STRATEGIES]


class Trap(Gain):
    """The gain y = k u, trapping on its step from `at` [s] on: `what` is "stop" (StopRun),
    "interrupt" (KeyboardInterrupt, as Ctrl-C raises it), "fail" (ValueError); "nan" makes
    its output at t = `at` (only) NaN."""

    what, at = "stop", 0.09

    def value(self, t):
        nan = self.what == "nan" and abs(t - self.at) < 1e-9
        self.y[0] = float("nan") if nan else self._k * self.u[0]

    def compute_outputs(self, t, h=0.0):
        self.value(t)

    def trapped_step(self, t, h):
        if t >= self.at - 1e-9 and self.what != "nan":
            if self.what == "stop":
                raise StopRun(f"node {self.name!r} asks to stop at t = {t:g} s", t)
            if self.what == "interrupt":
                raise KeyboardInterrupt
            raise ValueError("the trap's step failed")
        self.value(t + h)


Trap.do_step = Trap.trapped_step


def _diagram(tmp_path, text, what, at):
    path = tmp_path / "d.yaml"
    path.write_text(text)
    d = load_diagram(path)
    blk = d.nodes["reaction"].block
    blk.__class__ = Trap
    blk.what, blk.at = what, at
    return d


@pytest.mark.parametrize("name, text, master, coupling", STRATEGIES, ids=IDS)
def test_a_blocks_stop_ends_every_strategy_as_stopped_with_its_rows(tmp_path, name, text, master, coupling):
    res = simulate(_diagram(tmp_path, text, "stop", 0.09), master=master, coupling=coupling)
    assert res.meta["status"] == "stopped" and "asks to stop at t = 0.09 s" in res.meta["reason"]
    assert res.meta["steps"] == 90 and res.meta["stop"] == pytest.approx(0.09)
    np.testing.assert_allclose(res.time, np.arange(10) * 0.01, atol=1e-12)   # every row before the stop
    assert np.all(np.isfinite(res["m2.x"]))


@pytest.mark.parametrize("name, text, master, coupling", STRATEGIES, ids=IDS)
def test_ctrl_c_keeps_the_rows_in_every_strategy(tmp_path, name, text, master, coupling):
    with pytest.raises(SimulationInterrupted) as info:
        simulate(_diagram(tmp_path, text, "interrupt", 0.05), master=master, coupling=coupling)
    res = info.value.result
    assert res.meta["status"] == "interrupted" and info.value.interrupt.name == "SIGINT"
    np.testing.assert_allclose(res.time, np.arange(6) * 0.01, atol=1e-12)   # rows to 0.05 s
    assert "the 6 rows so far are kept" in str(info.value)


@pytest.mark.parametrize("name, text, master, coupling", STRATEGIES, ids=IDS)
def test_a_non_finite_value_between_rows_is_caught_at_its_step(tmp_path, name, text, master, coupling):
    # the gain's output is NaN at t = 16 ms only (rows are every 10 ms): the run stops at
    # t = 16 ms naming it, with the rows to 10 ms
    with pytest.raises(SimulationError) as info:
        simulate(_diagram(tmp_path, text, "nan", 0.016), master=master, coupling=coupling)
    msg, res = str(info.value), info.value.result
    assert "non-finite value reaction.y = nan at t = 0.016 s" in msg, msg
    assert res.meta["status"] == "non-finite" and res.meta["steps"] == 16
    np.testing.assert_allclose(res.time, [0.0, 0.01], atol=1e-12)


@pytest.mark.parametrize("name, text, master, coupling", STRATEGIES, ids=IDS)
def test_a_failing_step_names_its_node_and_the_step_in_every_strategy(tmp_path, name, text, master, coupling):
    with pytest.raises(SimulationError) as info:
        simulate(_diagram(tmp_path, text, "fail", 0.03), master=master, coupling=coupling)
    msg = str(info.value)
    assert msg.startswith("step failed in node 'reaction' between t = 0.03 s and t = 0.031 s; the 4 rows to "
                          "t = 0.03 s are kept: the trap's step failed"), msg
    assert info.value.result.meta["status"] == "failed" and len(info.value.result.time) == 4


# ---------------------------------------------------------------- the CLI, with a stopping FMU
@pytest.fixture(scope="module")
def stair(tmp_path_factory):
    """The strict FMI 3 stair (tests/fmus/): it asks to terminate at t = 4 s."""
    pytest.importorskip("fmpy")
    from strict_fmus import build

    from crawlerfeed.fmus.build import fmi_headers_dir

    return build("stair", tmp_path_factory.mktemp("stair"), fmi_headers_dir(), 3)


STAIR = """\
experiment: {{stop: 9 s, step: 0.5 s}}
nodes:
  stair: {{fmu: {fmu}}}
  twice: {{type: gain, parameters: {{k: 2}}{step}}}
connections: [stair.y -> twice.u]
record: [stair.counter, twice.y]
"""


@pytest.mark.parametrize("options, step", [([], ""), (["--extrapolation", "1"], ""), ([], ", step: 2"),
                                           (["--engine", "compiled"], "")],
                         ids=["plain", "extrapolation 1", "node steps", "compiled engine"])
def test_cli_run_of_a_stopping_fmu_exits_0_with_its_rows_in_every_strategy(stair, tmp_path, options, step):
    if "compiled" in options:
        from crawlerfeed.compiled import engine_problem

        if engine_problem("compiled"):
            pytest.skip(engine_problem("compiled"))
    (tmp_path / "d.yaml").write_text(STAIR.format(fmu=stair, step=step))
    env = dict(os.environ, TMPDIR=str(tmp_path))
    proc = subprocess.run([sys.executable, "-m", "crawlerfeed.cli", "run", "d.yaml", "--json", "--quiet",
                           "--out", "o.csv", *options], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          env=env)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "stopped" and summary["steps"] == 8 and summary["stop"] == 4.0, summary
    assert "terminate the simulation at t = 4 s" in proc.stderr and "Traceback" not in proc.stderr
    assert len((tmp_path / "o.csv").read_text().splitlines()) == 1 + 9


def test_crawlerfeed_run_builds_every_block_once(tmp_path, monkeypatch, capsys):
    """The pre-run stability check and the run share one plan: each mass is set up once."""
    from crawlerfeed.blocks.mechanics import Mass
    from crawlerfeed.cli import main

    built = []
    setup = Mass.setup
    monkeypatch.setattr(Mass, "setup", lambda self: (built.append(self.name), setup(self))[1])
    path = tmp_path / "d.yaml"
    path.write_text(BASE)
    assert main(["run", str(path), "--quiet", "--json", "--extrapolation", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "ok"
    assert sorted(built) == ["m1", "m2"]


@pytest.mark.parametrize("options", [["--extrapolation", "1"], ["--coupling", "iterative"]],
                         ids=["explicit", "iterative"])
def test_sigint_to_a_coupled_cli_run_writes_the_rows_so_far(tmp_path, options):
    """A real SIGINT, sent once the run has used 1.0 s of CPU (its start-up is past whatever the
    load): exit 130, the rows so far in the CSV, the JSON summary says interrupted. Start-up
    to the first step costs 0.35-0.45 s of CPU with one OpenBLAS thread (the suite's), 0.65-0.7 s
    with the default pool (measured: the whole 0.2 s run; a 20 s run 1.1 s explicit, 1.6 s
    iterative), so the signal comes at least 4 s of simulated time, 400 rows, into the run
    (0.3 s past even the default start-up; 1.5 s of CPU proved the same)."""
    import signal
    import time

    psutil = pytest.importorskip("psutil")
    (tmp_path / "d.yaml").write_text(BASE.replace("stop: 0.2 s", "stop: 100000 s"))
    proc = subprocess.Popen([sys.executable, "-m", "crawlerfeed.cli", "run", "d.yaml", "--quiet", "--json",
                             "--out", "o.csv", *options], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ, TMPDIR=str(tmp_path)))
    try:
        p, t0 = psutil.Process(proc.pid), time.monotonic()
        while proc.poll() is None and time.monotonic() - t0 < 120 and sum(p.cpu_times()[:2]) < 1.0:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    summary = json.loads(out)
    rows = (tmp_path / "o.csv").read_text().splitlines()[1:]
    assert summary["status"] == "interrupted" and len(rows) > 10 and "interrupted by SIGINT" in err
    assert float(rows[-1].split(",")[0]) == pytest.approx(summary["stop"], abs=1e-9)
