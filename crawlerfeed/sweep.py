"""Parameter studies: one simulation per point of a design (crawlerfeed.sweep_design), the
chosen metrics of each (crawlerfeed.sweep_metrics) in one results table
(crawlerfeed.sweep_table), on any executor (crawlerfeed.executors).

- **Deterministic**: a point's run depends only on the diagram file, the overrides and the
  experiment (each worker loads the diagram itself; only names and numbers travel), and rows
  are written in point order, so the table is the same serially, on a pool or on Dask.
- **Resumable**: the table is rewritten (atomically) every `checkpoint_s` seconds and when
  the study ends or is interrupted; run again, the points whose key is in it are skipped.
  The table's `study` column is a fingerprint of what the rows depend on besides the point
  (diagram file, --set, experiment options, varied parameter names, metrics); resuming a
  table of another study is refused.
- **Batched**: on a pool or a cluster, an executor task runs several points in turn
  (``batches``: long tasks first, single points last, at most 16 points), so that
  scheduling a task (3-13 ms on Dask) does not cost as much as a compiled point (4-15 ms)
  and the slots finish together; an interrupted worker loses the points of its unfinished
  task, which the next run computes.
- **Read once**: the diagram is read and planned once per study run in the process that
  runs the study; a pool forked from it inherits that, a cluster's workers are sent it
  (``_prepare``).
- A run that fails (non-finite, a block's error) or a point the diagram rejects is a row
  with status 'failed' or 'invalid' and the message; its metrics are empty. A metric that
  cannot be computed on a run (no sample in its window, a plug-in's refusal such as a run too
  short for the creep metric) makes the point 'failed' with the reason; what can be known
  before (a window outside the run, a run shorter than a plug-in's ``min_duration``) refuses
  the study before any run.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from . import sweep_design as design
from . import sweep_metrics as metrics_mod
from . import sweep_table as table_mod
from .errors import UserError

FIXED = ("point", "key")
TRAILER = ("status", "message", "study")


@dataclass(frozen=True)
class PointTask:
    """Everything one run needs; small and picklable."""

    path: str
    overrides: tuple  # ((node.param, value as the loader reads it), ...)
    experiment: tuple  # ((key, SI value), ...)
    record: tuple
    metrics: tuple
    sets: tuple = ()    # the study's --set, ((node.param, value as the loader reads it), ...)
    varied: tuple = ()  # the point's varied parameters, ((node.param, SI value), ...)
    run: str = ""       # the study run: the base spec is read once per worker and run


def run_point(task: PointTask) -> dict:
    """Load, simulate and measure one point (top-level: runs in any worker process). The
    point's spec is the study's base spec with the varied parameters written in
    (crawlerfeed.sweep_points) where that is what loading the file would give, else loaded
    from the file; with the compiled engine, the nodes the point does not touch keep the
    blocks built once (sweep_points.point_diagram)."""
    from .compiled import SimulationError, default_engine, simulate
    from .diagram import load_spec, plan

    try:
        spec = None
        if task.run and task.varied:
            from .sweep_points import point_diagram, point_spec

            spec = point_spec(task.run, task.path, task.sets, task.experiment, task.varied)
        engine = default_engine()
        if spec is None:
            diagram = plan(load_spec(task.path, dict(task.overrides), dict(task.experiment)))
        else:
            diagram = point_diagram(task.run, task.path, task.sets, task.experiment, spec, task.varied, engine)
    except UserError as exc:
        return {"status": "invalid", "message": str(exc), "values": {}, "units": {}}
    try:  # recording only what the metrics need keeps the runs light
        result = simulate(diagram, record=list(task.record), engine=engine)
    except SimulationError as exc:
        return {"status": "failed", "message": str(exc), "values": {}, "units": {}}
    values, units, problems = metrics_mod.evaluate(list(task.metrics), result, diagram)
    # a metric that could not be computed fails the point: never a row 'ok' with a hole
    return {"status": "failed" if problems else "ok", "message": "; ".join(problems),
            "values": values, "units": units}


def run_points(tasks: tuple, base: tuple | None = None) -> list[dict]:
    """run_point of each task in turn: one executor task for several points (top-level);
    `base`: the study's base spec and shared blocks from the process that planned the
    study (sweep_points.payload), so that a worker does not read the diagram itself."""
    if base is not None:
        from .sweep_points import install

        install(base)
    return [run_point(t) for t in tasks]


MAX_BATCH = 16        # points in one executor task at most (what Ctrl-C on a worker can lose)
TASKS_PER_SLOT = 4    # a task takes about 1/(TASKS_PER_SLOT · slots) of the points left


def batches(todo: list[int], slots: int, guided: bool = True) -> list[list[int]]:
    """The points of each executor task, in order: one a task in a single slot. Else, on a
    pool (`guided`, a task costs ≈ 0.3 ms) each task takes about 1/(TASKS_PER_SLOT · slots)
    of the points not yet given out (at least one), so that the last tasks are single points
    and the slots finish together (39 points on 2 slots: 4, 4, 3, 3, 3, 2, 2, 2, 2, then
    single points); on a cluster (a Dask task costs 3-13 ms to schedule and report, a
    compiled point 4-15 ms) about TASKS_PER_SLOT equal tasks per slot. At most MAX_BATCH."""
    if slots <= 1:
        return [[i] for i in todo]
    if not guided:
        size = max(1, min(MAX_BATCH, -(-len(todo) // (TASKS_PER_SLOT * slots))))
        return [todo[j:j + size] for j in range(0, len(todo), size)]
    out, at = [], 0
    while at < len(todo):
        size = max(1, min(MAX_BATCH, (len(todo) - at) // (TASKS_PER_SLOT * slots)))
        out.append(todo[at:at + size])
        at += size
    return out


@dataclass
class Study:
    path: str
    sets: dict[str, Any]
    experiment: dict[str, float]
    axes: list[design.Axis]
    points: list[dict[str, tuple[Any, Any]]]  # {node.param: (loader value, SI value)}
    metrics: list[metrics_mod.Metric]
    fingerprint: str

    def keys(self) -> list[str]:
        return [design.point_key({k: si for k, (_, si) in p.items()}) for p in self.points]

    def task(self, i: int, run: str = "") -> PointTask:
        over = dict(self.sets)
        over.update({k: raw for k, (raw, _) in self.points[i].items()})
        return PointTask(self.path, tuple(over.items()), tuple(self.experiment.items()),
                         tuple(metrics_mod.signals_needed(self.metrics)), tuple(self.metrics),
                         tuple(self.sets.items()), tuple((k, si) for k, (_, si) in self.points[i].items()), run)


def plan_study(path: str | Path, vary: list[str], metrics: list[str] | None = None,
               sets: Mapping[str, Any] | None = None, experiment: Mapping[str, Any] | None = None,
               random: int | None = None, seed: int = 0) -> Study:
    """Check everything and list the points before any run (errors name the option)."""
    from .diagram import load_diagram

    sets = dict(sets or {})
    experiment = {k: v for k, v in (experiment or {}).items() if v is not None}
    diagram = load_diagram(path, sets, experiment)
    axes = [design.parse_axis(v, diagram) for v in vary]
    design.check_axes(axes, random)
    if random is not None and seed < 0:
        raise UserError(f"--seed must be a non-negative integer, got {seed}")
    ms = [m for text in metrics for m in metrics_mod.parse_metric(text, diagram)] if metrics \
        else metrics_mod.default_metrics(diagram)
    if not ms:
        raise UserError("sweep: no metric (the diagram records no signal); give --metric STAT:SIGNAL")
    metrics_mod.check_against_run(ms, diagram.experiment.start, diagram.experiment.stop)
    points = design.grid(axes) if random is None else design.random_design(axes, random, seed, diagram)
    exp = {k: float(v) if isinstance(v, (int, float)) else v for k, v in experiment.items()}
    return Study(str(diagram.path), sets, exp, axes, points, ms, _fingerprint(diagram.path, sets, exp, axes, ms))


def _fingerprint(path: Path, sets, experiment, axes, ms) -> str:
    h = hashlib.sha256(Path(path).read_bytes())
    h.update(json.dumps([sorted((k, design.canonical(v)) for k, v in sets.items()),
                         sorted((k, design.canonical(v)) for k, v in experiment.items()),
                         [a.key for a in axes], [m.column for m in ms]], default=str).encode())
    return h.hexdigest()[:16]


def _existing(out: Path, study: Study, overwrite: bool) -> tuple[dict[str, dict], dict]:
    """The rows already in `out` by key, and its units."""
    if overwrite or not out.exists():
        return {}, {}
    old = table_mod.read(out)
    if "key" not in old.columns or "study" not in old.columns:
        raise UserError(f"{out}: not a sweep table (no key and study columns); choose another --out")
    other = {r["study"] for r in old.rows} - {study.fingerprint}
    if other:
        raise UserError(f"{out} holds the results of another study (the diagram, --set, the experiment, the "
                        "varied parameters or the metrics differ); choose another --out, or --overwrite")
    return {r["key"]: r for r in old.rows}, dict(old.units)


def run_study(study: Study, out: str | Path, executor, progress: bool = False, overwrite: bool = False,
              checkpoint_s: float = 10.0) -> dict:
    """Run the points not yet in `out`, write the table; a summary dict."""
    out = Path(out)
    table_mod.check_path(out)
    done, units = _existing(out, study, overwrite)
    keys = study.keys()
    todo = [i for i, k in enumerate(keys) if k not in done]
    rows: dict[str, dict] = dict(done)
    wall0 = last = time.perf_counter()
    bar = _bar(len(todo), progress)

    def save():
        table_mod.write(_table(study, keys, rows, units), out)

    def collect(f, batch):
        for i, res in zip(batch, f.result()):
            units.update(res["units"])
            rows[keys[i]] = _row(study, i, keys[i], res)
        if bar is not None:
            bar.update(len(batch))

    pending: dict = {}
    run = f"{study.fingerprint}-{os.getpid()}-{time.time_ns()}"   # this run of the study
    slots = getattr(executor, "slots", 1)   # a cluster's: asked again every second (it may grow)
    try:
        todo, shipped = _prepare(study, todo, run, executor, collect)
        asked = time.perf_counter()
        tasks = iter(batches(todo, slots, guided=getattr(executor, "where", "") == "pool"))
        while True:
            if time.perf_counter() - asked > 1.0:
                slots, asked = getattr(executor, "slots", 1), time.perf_counter()
            window = max(2, 4 * slots)
            for batch in tasks:
                pending[executor.submit(run_points, tuple(study.task(i, run) for i in batch), shipped)] = batch
                if len(pending) >= window:
                    break
            if not pending:
                break
            finished, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for f in finished:
                collect(f, pending.pop(f))
            if time.perf_counter() - last > checkpoint_s:
                save()
                last = time.perf_counter()
    finally:
        for f, batch in pending.items():  # after an error or Ctrl-C: keep what did finish
            if f.done() and not f.cancelled() and f.exception() is None:
                collect(f, batch)
        if bar is not None:
            bar.close()
        save()
    failed = sum(1 for k in keys if rows[k]["status"] != "ok")
    return {"points": len(keys), "computed": len(todo), "skipped": len(keys) - len(todo), "failed": failed,
            "out": str(out), "wall_s": time.perf_counter() - wall0,
            "executor": getattr(executor, "where", type(executor).__name__), "slots": getattr(executor, "slots", 1)}


def _prepare(study: Study, todo: list[int], run: str, executor, collect) -> tuple[list[int], tuple | None]:
    """What the workers should not each do again, done once here: (the points left, the base
    to ship with each task or None).

    - A pool that forks its workers (at its first task): the first point runs here first,
      so that the workers are forked with the base spec, its shared blocks, the engine's
      library for the diagram and every module a point needs, and compute from their first
      point on (its result is the table's row; serially it would be computed the same way).
    - Any other executor with workers of their own (a Dask cluster, a spawned pool): they
      are told to import what a point needs (``warm``, while the base is read here), and
      the base spec and shared blocks read here travel with each task (sweep_points.payload):
      each worker skips reading and planning the diagram (≈ 50 ms for the single drive)."""
    from .compiled import default_engine
    from .sweep_points import payload, prime

    if not todo or getattr(executor, "where", "serial") == "serial":
        return todo, None
    if getattr(executor, "forks", False):
        from .executors import SerialExecutor

        first = todo[0]
        collect(SerialExecutor().submit(run_points, (study.task(first, run),)), [first])
        return todo[1:], None
    warmer = getattr(executor, "warm", None)
    if warmer is not None:
        warmer(warm_worker)
    task = study.task(todo[0], run)
    if not prime(task, default_engine()):
        return todo, None
    share = getattr(executor, "share", None)   # sent to each worker once, not with every task
    return todo, share(payload(task)) if share is not None else payload(task)


def _row(study: Study, i: int, key: str, res: dict) -> dict:
    row = {"point": i, "key": key}
    row.update({k: si for k, (_, si) in study.points[i].items()})
    row.update(res["values"])
    row.update(status=res["status"], message=res["message"] or None, study=study.fingerprint)
    return row


def _table(study: Study, keys: list[str], rows: dict[str, dict], units: dict) -> table_mod.Table:
    """Rows in point order (rows of the table not in this design follow, as they were)."""
    in_design = set(keys)
    ordered = [dict(rows[k], point=i) for i, k in enumerate(keys) if k in rows]
    ordered += [r for k, r in rows.items() if k not in in_design]
    columns = list(FIXED) + [a.key for a in study.axes]
    for m in study.metrics:
        if m.kind in metrics_mod.STATS:
            columns.append(m.column)
        else:
            prefix = m.column + "."
            columns += list(dict.fromkeys(c for r in ordered for c in r if c.startswith(prefix)))
    columns += list(TRAILER)
    u = {a.key: a.unit for a in study.axes}
    u.update(units)
    return table_mod.Table(columns, ordered, {c: u.get(c) for c in columns})


def _bar(total: int, enabled: bool):
    if not enabled or total == 0:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="point", desc="sweep", file=sys.stderr, dynamic_ncols=True)


def warm_worker() -> None:
    """What a fresh worker imports for its first point, done while the study's base is being
    read (a task of its own): the sweep's modules (unpickling this function imports them), the
    engines and the BLAS controller."""
    from .blas import controller
    from .compiled import default_engine

    default_engine()
    controller()
