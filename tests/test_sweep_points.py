"""A sweep point built from the study's base spec (crawlerfeed.sweep_points: the file read once,
the varied parameters written in, the untouched nodes' blocks copied) against the point
loaded from the file as before: the same spec, and the same table byte for byte with either
engine (the table holds every metric in 17 digits, so equal bytes are equal runs). The
rigs are the repository's single drive (a screw whose modal set-up is the cost copied) and
the stick-slip test diagram."""

from __future__ import annotations

from pathlib import Path

import pytest

from crawlerfeed import compiled, sweep, sweep_points
from crawlerfeed.diagram import load_spec
from crawlerfeed.executors import SerialExecutor

ROOT = Path(__file__).resolve().parents[1]
SINGLE = str(ROOT / "scenarios" / "single_drive.yaml")
RIG = str(Path(__file__).parent / "data" / "stick_slip.yaml")


def _values(spec):
    return {n: ({k: b.value for k, b in c.parameters.items()}, c.inputs, c.outputs, c.constant_inputs)
            for n, c in spec.components.items()}


def test_point_spec_is_what_loading_the_file_gives():
    study = sweep.plan_study(SINGLE, ["command.speed=1.5,3 mm/s", "friction.vs=0.8 mm/s"], ["max:screw.v_table"],
                             sets={"motorA.K_pp": "40 1/s"}, experiment={"stop": 0.2})
    for i in range(len(study.points)):
        task = study.task(i, "t1")
        fast = sweep_points.point_spec("t1", task.path, task.sets, task.experiment, task.varied)
        slow = load_spec(task.path, dict(task.overrides), dict(task.experiment))
        assert fast is not None
        assert _values(fast) == _values(slow)
        assert fast.connections == slow.connections and fast.record == slow.record
        assert fast.experiment == slow.experiment and fast.coupling == slow.coupling


def _table(study, out, monkeypatch, fast: bool) -> bytes:
    with monkeypatch.context() as m:
        if not fast:
            m.setattr(sweep_points, "point_spec", lambda *a: None)
        sweep.run_study(study, out, SerialExecutor(), overwrite=True)
    return Path(out).read_bytes()


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_same_table_as_loading_every_point(tmp_path, monkeypatch, engine):
    if engine == "compiled" and compiled.engine_problem("compiled"):
        pytest.skip("no compiled engine here")
    monkeypatch.setattr(compiled, "default_engine", lambda: engine)
    study = sweep.plan_study(SINGLE, ["command.speed=1.5,3 mm/s", "friction.vs=0.8,2 mm/s"],
                             ["max:screw.v_table", "final:*"], experiment={"stop": 0.05})
    fast = _table(study, tmp_path / "fast.csv", monkeypatch, True)
    slow = _table(study, tmp_path / "slow.csv", monkeypatch, False)
    assert fast == slow
    assert fast.count(b",ok,") == 4


def test_invalid_point_reported_as_loading_it_would(tmp_path, monkeypatch):
    """friction.Fs <= 0 is refused by the block (its declared bound) whichever way the point
    is built: the row is 'invalid' with the same message."""
    study = sweep.plan_study(RIG, ["friction.Fs=-1,1.5 N"], ["ptp:body.v"], experiment={"stop": 0.2})
    fast = _table(study, tmp_path / "fast.csv", monkeypatch, True)
    slow = _table(study, tmp_path / "slow.csv", monkeypatch, False)
    assert fast == slow
    assert b"invalid" in fast and b",ok," in fast


def test_a_new_run_of_the_study_reads_the_file_again(tmp_path):
    """The base spec is kept for one run of a study: a file edited between two runs (a
    parameter no point varies) is seen by the second, as loading every point would see it."""
    path = tmp_path / "rig.yaml"
    path.write_text(Path(RIG).read_text())
    study = sweep.plan_study(str(path), ["friction.Fs=1.2,1.5 N"], ["final:body.v"], experiment={"stop": 0.5})
    sweep.run_study(study, tmp_path / "a.csv", SerialExecutor())
    path.write_text(Path(RIG).read_text().replace("{m: 1 kg}", "{m: 3 kg}"))
    study = sweep.plan_study(str(path), ["friction.Fs=1.2,1.5 N"], ["final:body.v"], experiment={"stop": 0.5})
    sweep.run_study(study, tmp_path / "b.csv", SerialExecutor())
    a, b = (sweep.table_mod.read(tmp_path / f).rows for f in ("a.csv", "b.csv"))
    assert [r["body.v:final"] for r in a] != [r["body.v:final"] for r in b]
    for row in b:
        task = study.task(row["point"])
        res = compiled.simulate(load_spec(task.path, dict(task.overrides), dict(task.experiment)),
                                engine=compiled.default_engine())
        assert row["body.v:final"] == res["body.v"][-1]
