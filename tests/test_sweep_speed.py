"""What makes a short study scale on a pool or a cluster (crawlerfeed.sweep): the tasks shrink
toward the end so that the slots finish together; a forking pool's first point runs in the
study's process before the fork (the workers inherit the base spec, its blocks and the
engine's library); a cluster's workers get the base spec and blocks read here instead of
reading the diagram, and what they compute from them is what reading the file gives
(the table byte for byte)."""

from __future__ import annotations

import pickle
from concurrent.futures import Future
from pathlib import Path

import pytest

from crawlerfeed import sweep, sweep_points
from crawlerfeed.compiled import default_engine
from crawlerfeed.executors import SerialExecutor

ROOT = Path(__file__).resolve().parents[1]
SINGLE = str(ROOT / "scenarios" / "single_drive.yaml")
RIG = str(Path(__file__).parent / "data" / "stick_slip.yaml")


@pytest.mark.parametrize("points", [1, 7, 39, 40, 200])
def test_pool_tasks_cover_every_point_once_and_end_in_single_points(points):
    todo = list(range(3, 3 + points))
    tasks = sweep.batches(todo, 2)
    assert [i for t in tasks for i in t] == todo                       # in order, each once
    sizes = [len(t) for t in tasks]
    assert sizes == sorted(sizes, reverse=True) and max(sizes) <= sweep.MAX_BATCH
    assert sizes[-min(len(sizes), 4):] == [1] * min(len(sizes), 4)     # the last ones are short
    assert len(tasks) <= points


def test_cluster_tasks_are_about_four_equal_ones_a_slot():
    tasks = sweep.batches(list(range(40)), 2, guided=False)
    assert [len(t) for t in tasks] == [5] * 8
    assert sweep.batches(list(range(5)), 1) == [[0], [1], [2], [3], [4]]


class _Forking(SerialExecutor):
    """A pool whose workers fork at their first task: here every task runs serially, the
    points the study runs before the first submit are counted."""

    where, forks, slots = "pool", True, 2

    def __init__(self):
        self.submitted: list = []

    def submit(self, fn, /, *args, **kwargs) -> Future:
        self.submitted.append([t.varied for t in args[0]])
        return super().submit(fn, *args, **kwargs)


def test_a_forking_pool_gets_its_workers_after_the_first_point_ran_here(tmp_path):
    sweep_points.clear()
    study = sweep.plan_study(RIG, ["friction.Fs=1.2,1.4,1.6 N"], ["max:body.v"], experiment={"stop": 0.3})
    pool = _Forking()
    sweep.run_study(study, tmp_path / "pool.csv", pool)
    first = study.task(0).varied
    assert all(first not in batch for batch in pool.submitted)                 # computed before the fork
    assert sorted(v for b in pool.submitted for v in b) == sorted(study.task(i).varied for i in (1, 2))
    assert sweep_points._BASES, "the base spec is loaded before the workers fork"
    with SerialExecutor() as ex:
        sweep.run_study(study, tmp_path / "serial.csv", ex)
    assert (tmp_path / "pool.csv").read_bytes() == (tmp_path / "serial.csv").read_bytes()


def test_a_shipped_base_gives_the_points_of_the_file(tmp_path, monkeypatch):
    # a worker that did not fork (a Dask worker): the base spec and blocks arrive pickled with
    # its tasks (sweep_points.payload); it must not read the diagram, and its rows must be
    # those of a process that reads the file for every point
    study = sweep.plan_study(SINGLE, ["command.speed=1.5,3 mm/s"], ["max:screw.v_table", "ripple:screw.v_table"],
                             experiment={"stop": 0.2})
    run = "shipped-1"
    sweep_points.clear()
    task = study.task(0, run)
    assert sweep_points.prime(task, default_engine())
    shipped = pickle.loads(pickle.dumps(sweep_points.payload(task)))   # as it travels
    sweep_points.clear()
    import crawlerfeed.diagram as diagram_pkg

    def no_read(*a, **k):
        raise AssertionError("the worker read the diagram")

    monkeypatch.setattr(diagram_pkg, "load_spec", no_read)
    fast = sweep.run_points(tuple(study.task(i, run) for i in range(2)), shipped)
    monkeypatch.undo()
    sweep_points.clear()
    slow = [sweep.run_point(sweep.PointTask(*(getattr(study.task(i), f) for f in
                                              ("path", "overrides", "experiment", "record", "metrics"))))
            for i in range(2)]
    assert [r["status"] for r in fast] == ["ok", "ok"]
    assert fast == slow


def test_no_base_to_ship_for_a_point_that_cannot_take_it():
    sweep_points.clear()
    study = sweep.plan_study(RIG, ["friction.Fs=1.2 N"], ["max:body.v"], experiment={"stop": 0.1})
    assert sweep_points.payload(study.task(0, "never-primed")) is None
    sweep_points.install(None)            # a worker told nothing reads the file as before
    assert sweep_points._BASES == {}
