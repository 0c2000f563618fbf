"""Sweeps: the same table serially, on a process pool and on a Dask cluster; resuming runs only
the missing points; the design (grid, seeded random) and its errors.

The rig is the stick-slip test diagram (a mass on LuGre friction pulled through a spring),
2 s at h = 1e-3 s, so that a point costs a few milliseconds: the tests exercise the study,
not the physics. Identity across executors is asserted on the table's bytes: each point is a
pure function of the diagram file and its overrides, and rows are written in point order."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crawlerfeed import sweep
from crawlerfeed.cli import main
from crawlerfeed.errors import UserError
from crawlerfeed.executors import SerialExecutor, make_executor
from crawlerfeed.sweep_design import point_key
from crawlerfeed.sweep_table import read

RIG = str(Path(__file__).parent / "data" / "stick_slip.yaml")
VARY = ["command.slope=0.02:0.1:0.04 m/s", "friction.Fs=1.2,1.5 N"]
METRICS = ["ptp:body.v@1:", "mean:body.v@1 s:2 s", "final:*"]
EXP = {"stop": 2.0}


def _study(vary=VARY, **kw):
    return sweep.plan_study(RIG, vary, METRICS, experiment=EXP, **kw)


def _run(study, out, jobs=1, **kw):
    with make_executor(jobs) as ex:
        return sweep.run_study(study, out, ex, **kw)


@pytest.fixture
def counted(monkeypatch):
    """Counts the runs that go through run_point in this process (serial executor)."""
    calls = []
    real = sweep.run_point

    def counting(task):
        calls.append(dict(task.overrides))
        return real(task)

    monkeypatch.setattr(sweep, "run_point", counting)
    return calls


def test_grid_table_is_the_same_serially_and_on_a_pool(tmp_path):
    study = _study()
    s1 = _run(study, tmp_path / "serial.csv", jobs=1)
    s2 = _run(study, tmp_path / "pool.csv", jobs=2)
    assert s1["points"] == s2["points"] == 6 and s1["failed"] == 0
    assert (tmp_path / "serial.csv").read_bytes() == (tmp_path / "pool.csv").read_bytes()
    t = read(tmp_path / "serial.csv")
    assert [r["point"] for r in t.rows] == list(range(6))
    # the last axis varies fastest; values in SI
    assert [(r["command.slope"], r["friction.Fs"]) for r in t.rows[:2]] == [(0.02, 1.2), (0.02, 1.5)]
    assert t.units["body.v:mean@1 s:2 s"] == "m/s" and t.units["friction.Fs"] == "N"
    # each row is the run of its point: one point redone by hand, its statistics with numpy
    from crawlerfeed.diagram import load_diagram
    from crawlerfeed.master import simulate

    row = t.rows[5]
    r = simulate(load_diagram(RIG, {"command.slope": "0.1 m/s", "friction.Fs": "1.5 N"}), stop=2.0)
    v, tt = r["body.v"], r.time
    w = (tt >= 1.0 - 1e-12) & (tt <= 2.0 + 1e-12)
    assert row["body.v:mean@1 s:2 s"] == np.mean(v[w])
    assert row["body.v:ptp@1:"] == np.ptp(v[w]) and row["body.v:final"] == v[-1]
    assert row["command.y:final"] == pytest.approx(0.1 * 2.0, rel=1e-12)


def test_dask_local_cluster_gives_the_same_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    study = _study()
    _run(study, tmp_path / "serial.csv", jobs=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        with make_executor(scheduler=cluster.scheduler_address) as ex:
            assert ex.where == "dask" and ex.slots == 2
            summary = sweep.run_study(study, tmp_path / "dask.csv", ex)
    assert summary["computed"] == 6
    assert (tmp_path / "serial.csv").read_bytes() == (tmp_path / "dask.csv").read_bytes()


def test_random_design_is_seeded_extensible_and_the_same_on_a_pool(tmp_path):
    vary = ["command.slope=uniform(0.02,0.1) m/s", "friction.Fs=normal(1.5,0.1) N", "friction.Fc=0.9,1.0 N"]
    a = _study(vary, random=5, seed=7)
    b = _study(vary, random=8, seed=7)
    c = _study(vary, random=5, seed=8)
    assert a.keys() == b.keys()[:5] and a.keys() != c.keys()
    slopes = [p["command.slope"][1] for p in b.points]
    assert all(0.02 <= s <= 0.1 for s in slopes) and len(set(slopes)) == 8
    assert {p["friction.Fc"][1] for p in b.points} <= {0.9, 1.0}
    _run(a, tmp_path / "s.csv", jobs=1)
    _run(a, tmp_path / "p.csv", jobs=2)
    assert (tmp_path / "s.csv").read_bytes() == (tmp_path / "p.csv").read_bytes()


def test_resume_runs_only_the_missing_points(tmp_path, counted, monkeypatch):
    out = tmp_path / "t.csv"
    first = _study(["command.slope=0.02,0.06 m/s", "friction.Fs=1.2,1.5 N"])
    assert _run(first, out)["computed"] == 4 and len(counted) == 4
    full = _study()  # adds slope 0.1 m/s: 2 more points
    s = _run(full, out)
    assert (s["computed"], s["skipped"]) == (2, 4) and len(counted) == 6
    assert {c["command.slope"] for c in counted[4:]} == {"0.1 m/s"}
    assert _run(full, out)["computed"] == 0 and len(counted) == 6
    monkeypatch.undo()  # the counting wrapper is local: a pool could not pickle it
    fresh = tmp_path / "fresh.csv"
    _run(full, fresh, jobs=2)
    assert out.read_bytes() == fresh.read_bytes()


def test_an_interrupted_study_keeps_its_rows_and_resumes(tmp_path, monkeypatch):
    out = tmp_path / "t.csv"
    real, calls = sweep.run_point, []

    def interrupted(task):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(1)
        return real(task)

    monkeypatch.setattr(sweep, "run_point", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_study(_study(), out, SerialExecutor())
    assert len(read(out).rows) == 3
    monkeypatch.setattr(sweep, "run_point", real)
    assert sweep.run_study(_study(), out, SerialExecutor())["computed"] == 3
    assert len(read(out).rows) == 6


def test_another_study_in_the_table_is_refused(tmp_path):
    out = tmp_path / "t.csv"
    _run(_study(["friction.Fs=1.2 N"]), out)
    other = sweep.plan_study(RIG, ["friction.Fs=1.2 N"], METRICS[:1], experiment=EXP)  # other metrics
    with pytest.raises(UserError, match="another study"):
        _run(other, out)
    assert _run(other, out, overwrite=True)["computed"] == 1


def test_point_identity_does_not_depend_on_spelling():
    assert point_key({"command.speed": 2.5e-3}) == point_key({"command.speed": 2.5 * 1e-3})
    grid_mm = _study(["command.slope=20,60 mm/s"])
    grid_m = _study(["command.slope=0.02,0.06 m/s"])
    assert grid_mm.keys() == grid_m.keys()


def test_rejected_and_failing_points_are_rows_with_their_reason(tmp_path):
    # a negative mass is refused by the block: the point is 'invalid', the others run
    s = sweep.plan_study(RIG, ["body.m=-1,1 kg"], ["final:body.v"], experiment=EXP)
    _run(s, tmp_path / "t.csv")
    rows = read(tmp_path / "t.csv").rows
    assert rows[0]["status"] == "invalid" and "m" in rows[0]["message"] and rows[0]["body.v:final"] is None
    assert rows[1]["status"] == "ok" and math.isfinite(rows[1]["body.v:final"])


def test_parquet_table_reads_back_as_the_csv(tmp_path):
    pytest.importorskip("pyarrow")
    study = _study()
    _run(study, tmp_path / "t.csv")
    _run(study, tmp_path / "t.parquet")
    a, b = read(tmp_path / "t.csv"), read(tmp_path / "t.parquet")
    assert a.columns == b.columns and a.units == b.units and a.rows == b.rows
    assert _run(study, tmp_path / "t.parquet")["computed"] == 0


def test_cli_sweep_json_and_table(tmp_path, capsys):
    out = tmp_path / "t.csv"
    rc = main(["sweep", RIG, "--vary", "command.slope=0.02,0.1 m/s", "--metric", "std:body.v@1:",
               "--stop", "1 s", "--out", str(out), "--jobs", "1", "--json", "--quiet"])
    assert rc == 0
    assert '"computed": 2' in capsys.readouterr().out
    rows = read(out).rows
    assert [r["command.slope"] for r in rows] == [0.02, 0.1]
    assert all(np.isfinite(r["body.v:std@1:"]) for r in rows)


@pytest.mark.parametrize("vary, expect", [
    ("command.slope=0.1:0.3:0 m/s", "--vary command.slope=0.1:0.3:0 m/s: step 0 does not lead"),
    ("command.slope=0.3:0.1:0.1 m/s", "step 0.1 does not lead from 0.3 to 0.1"),
    ("command.slope=0.1,,0.2 m/s", "an empty value"),
    ("friction.Fs=1.2,1.5 m/s", "--vary friction.Fs=1.2,1.5 m/s: '1.2 m/s': '1.2 m/s' has dimension"),
    ("command.slope=fast", "'fast' is not a number"),
    ("comand.slope=0.1", "no node 'comand'; did you mean 'command'?"),
    ("command.slop=0.1", "node 'command' has no parameter 'slop'; did you mean 'slope'?"),
    ("command.slope", "expected node.param=VALUES"),
    ("command.slope=uniform(0.1,0.2) m/s", "uniform() needs a random design (--random N)"),
    ("command.slope=0.1:0.2 m/s", "a range is start:stop:step"),
])
def test_bad_vary_is_a_located_error_without_traceback(tmp_path, capsys, vary, expect):
    rc = main(["sweep", RIG, "--vary", vary, "--out", str(tmp_path / "t.csv"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and expect in err and "Traceback" not in err
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("args, expect", [
    (["--metric", "avg:body.v"], "unknown metric 'avg'"),
    (["--metric", "mean:body.vv"], "--metric mean:body.vv: record 'body.vv': node 'body' has no port 'vv'; did you mean 'v'"),
    (["--metric", "mean:body.v@2:1"], "the window ends before it starts"),
    (["--random", "0"], "--random: need at least one point"),
    (["--out", "t.xlsx"], "written as .csv or .parquet"),
    (["--jobs", "0"], "--jobs must be at least 1"),
    (["--out", "/proc/sweep.csv"], "--out /proc/sweep.csv: cannot write there"),
])
def test_bad_options_are_errors_before_any_run(tmp_path, capsys, monkeypatch, args, expect):
    monkeypatch.chdir(tmp_path)
    rc = main(["sweep", RIG, "--vary", "command.slope=0.1 m/s", "--quiet"] + args)
    err = capsys.readouterr().err
    assert rc == 2 and expect in err and "Traceback" not in err


def test_unreachable_scheduler_is_a_user_error():
    pytest.importorskip("distributed")
    with pytest.raises(UserError, match="cannot connect to a Dask scheduler"):
        from crawlerfeed.executors import DaskExecutor

        # port 9 refuses at once; Dask retries until the timeout, so 0.5 s proves what 2 s did
        DaskExecutor("tcp://127.0.0.1:9", timeout=0.5)


def test_creep_metric_plugin_matches_the_creep_module(tmp_path):
    """--metric creep:SIGNAL is the paper's constant-feed creep metric of that run (on the
    engine the sweeps run by default)."""
    from crawlerfeed.compiled import default_engine, simulate
    from crawlerfeed.diagram import load_diagram
    from crawlerfeed.paper.creep import constant_feed

    single = str(Path(__file__).parents[1] / "scenarios" / "single_drive.yaml")
    study = sweep.plan_study(single, ["command.speed=2.5 mm/s"], ["creep:screw.v_table"], experiment={"stop": 6.0})
    _run(study, tmp_path / "t.csv")
    row = read(tmp_path / "t.csv").rows[0]
    d = load_diagram(single, {"command.speed": "2.5 mm/s"})
    m = constant_feed(simulate(d, stop=6.0, record=["screw.v_table"], engine=default_engine()), 2.5e-3, "screw.v_table")
    assert row["screw.v_table:creep.ripple"] == m.ripple and row["screw.v_table:creep.creeping"] is m.creeping
    assert row["screw.v_table:creep.v_mean"] == m.v_mean and row["status"] == "ok"


def test_integer_boolean_and_text_parameters_vary_too(tmp_path):
    single = str(Path(__file__).parents[1] / "scenarios" / "single_drive.yaml")
    study = sweep.plan_study(single, ["screw.n_elements=10,20", "screw.nut_follows_table=true,false",
                                      "command.shape=constant,sine"], ["final:screw.x_table"],
                             experiment={"stop": 0.05})
    assert len(study.points) == 8
    _run(study, tmp_path / "t.csv")
    rows = read(tmp_path / "t.csv").rows
    assert [r["screw.n_elements"] for r in rows[::4]] == [10, 20]
    assert [r["screw.nut_follows_table"] for r in rows[:4:2]] == [True, False]
    assert [r["command.shape"] for r in rows[:2]] == ["constant", "sine"]
    assert all(r["status"] == "ok" for r in rows)


def test_keys_that_look_like_numbers_stay_text(tmp_path):
    from crawlerfeed.sweep_table import Table, write

    rows = [{"point": 0, "key": "0123456789012345", "x": 1.5, "status": "ok", "message": None, "study": "12e4"},
            {"point": 1, "key": "1234e56789012345", "x": 2.5, "status": "ok", "message": "a, \"b\"\nc", "study": "12e4"}]
    t = Table(["point", "key", "x", "status", "message", "study"], rows, {"x": "m"})
    write(t, tmp_path / "t.csv")
    back = read(tmp_path / "t.csv")
    assert back.rows == rows and back.units["x"] == "m"


def test_a_metric_that_cannot_be_computed_fails_the_point_with_its_reason(tmp_path, capsys):
    """No sample in a window inside the run (between two recorded rows): the point is
    'failed' with the reason and counted among the failed, never an 'ok' row with a hole."""
    out = tmp_path / "t.csv"
    rc = main(["sweep", RIG, "--vary", "command.slope=0.02,0.1 m/s", "--metric", "mean:body.v@1.0001:1.0002",
               "--metric", "final:body.v", "--stop", "2", "--out", str(out), "--jobs", "1", "--quiet"])
    captured = capsys.readouterr()
    assert rc == 0 and "2 failed" in captured.out
    assert "no sample in the window @1.0001:1.0002" in captured.err
    rows = read(out).rows
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert all("no sample in the window" in r["message"] for r in rows)


@pytest.mark.parametrize("args, expect", [
    # the README's example of an earlier release: 2 s runs cannot give the creep metric
    (["--metric", "creep:body.v", "--stop", "2"], "needs at least 5 s of run, the run gives 2 s; give --stop 5"),
    (["--metric", "mean:body.v@7:8", "--stop", "2"], "the window @7:8 is outside the run (0 s to 2 s)"),
    (["--metric", "mean:body.v@1:3", "--stop", "2"], "the window @1:3 is outside the run"),
])
def test_a_metric_the_run_cannot_give_refuses_the_study_before_any_run(tmp_path, capsys, counted, args, expect):
    rc = main(["sweep", RIG, "--vary", "command.slope=0.1 m/s", "--out", str(tmp_path / "t.csv"), "--quiet"] + args)
    err = capsys.readouterr().err
    assert rc == 2 and expect in err and "Traceback" not in err
    assert counted == [] and not (tmp_path / "t.csv").exists()
