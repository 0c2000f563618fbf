"""A sweep of the single drive over (feed speed, Stribeck velocity), 40 points of 2 s by
default: wall time run serially, on a process pool of 2 workers and on a local Dask cluster
of 2 single-threaded worker processes, and the parallel efficiency T_serial / (2 · T_parallel)
(targets: 0.9 on the pool, 0.85 on Dask).

What each time includes (the study as a user runs it, `crawlerfeed sweep`, in a process that
has planned the study: plan_study is not timed, on any side):
- serial: run_study on the serial executor (reading the base spec for this run of the
  study, every point, writing the table);
- pool: the pool made for the study, its workers started (forked) and stopped, and
  run_study on it: a pool's start is the study's cost;
- Dask: a cluster the user already has, started before the timing (its start-up is printed,
  not counted), with workers that have run nothing yet: the client's connection and close,
  and run_study, with each fresh worker's first imports of crawlerfeed (its first task's
  cost). "dask, warm" is a second study on the same cluster (workers that have run one
  before: imports done, the base sent again), for comparison; the targets are judged on the
  fresh cluster.

Short runs (2 s of simulated time each, not the paper's 6 s) so that the benchmark takes
a minute; the peak and ripple of screw.v_table are the sweep's metrics (the creep metrics
need 5 s). Every side writes its own table afresh; the tables must be equal byte for byte.
The sides interleave (benchmarks/_paired.py) when --rounds > 1, each round with a new Dask
cluster.

Set-up per point (target: 5 ms with the compiled engine): the points run once more in this
process, and the time inside the run kernel's stepping (crawlerfeed.run.kernel._advance:
the C loop and the rows it records) is subtracted from each point's wall time; what is left
is loading, planning, packing, the engine's instance and the metrics.

On a machine shared with other work the cores the workers get vary with the load, and so
does the efficiency; what the executors themselves cost does not, so it is measured too
(on executors of their own): the wall time per task of 400 trivial tasks on each.

    python benchmarks/bench_sweep.py [--points 40] [--stop 2] [--rounds 3]

The load average is printed before and after: on a shared machine the efficiency is only
measured honestly when the second core is free.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

from _paired import paired  # benchmarks/ is on the path of a script run from it

from crawlerfeed.executors import make_executor, single_threaded
from crawlerfeed.run import kernel
from crawlerfeed.sweep import plan_study, run_point, run_study

DIAGRAM = Path(__file__).parents[1] / "scenarios" / "single_drive.yaml"
WORKERS = 2


def axes(points: int) -> list[str]:
    """About `points` points: 20 speeds by 10 Stribeck velocities at 200."""
    n_vs = max(1, round(math.sqrt(points / 2)))
    n_v = max(1, points // n_vs)
    speeds = ",".join(f"{1.0 + 4.0 * i / max(1, n_v - 1):.4g}" for i in range(n_v))
    stribeck = ",".join(f"{0.6 + 1.8 * i / max(1, n_vs - 1):.4g}" for i in range(n_vs))
    return [f"command.speed={speeds} mm/s", f"friction.vs={stribeck} mm/s"]


def trivial(i: int) -> int:
    return i * i


def overhead_per_task(executor, n: int = 400) -> float:
    """Seconds of wall time per trivial task, all submitted at once."""
    t = time.perf_counter()
    futures = [executor.submit(trivial, i) for i in range(n)]
    assert [f.result() for f in futures] == [i * i for i in range(n)]
    return (time.perf_counter() - t) / n


def setup_per_point(study) -> tuple[float, float]:
    """(wall s, stepping s) per point, the points run in this process (after one warm-up)."""
    stepping = [0.0]
    real = kernel._advance

    def timed_advance(*a, **kw):
        t = time.perf_counter()
        try:
            return real(*a, **kw)
        finally:
            stepping[0] += time.perf_counter() - t

    run = "bench-setup"
    single_threaded(run_point, (study.task(0, run),), {})
    kernel._advance = timed_advance
    try:
        t = time.perf_counter()
        for i in range(len(study.points)):
            single_threaded(run_point, (study.task(i, run),), {})
        wall = time.perf_counter() - t
    finally:
        kernel._advance = real
    n = len(study.points)
    return wall / n, stepping[0] / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=40)
    ap.add_argument("--stop", type=float, default=2.0, help="simulated seconds per run (default 2)")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    from distributed import LocalCluster

    study = plan_study(DIAGRAM, axes(args.points), ["max:screw.v_table", "ripple:screw.v_table"],
                       experiment={"stop": args.stop})
    n = len(study.points)
    load0 = os.getloadavg()
    point_s, step_s = setup_per_point(study)

    def cluster():
        return LocalCluster(n_workers=WORKERS, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address=None)

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        started: list[float] = []
        warm_s: list[float] = []

        def study_on(name, jobs=None, scheduler=None) -> float:
            t = time.perf_counter()
            with make_executor(jobs, scheduler) as ex:
                run_study(study, tmp / f"{name}.csv", ex, overwrite=True)
            return time.perf_counter() - t

        def dask_fresh() -> float:
            t = time.perf_counter()
            with cluster() as c:
                started.append(time.perf_counter() - t)
                elapsed = study_on("dask", scheduler=c.scheduler_address)
                warm_s.append(study_on("dask-warm", scheduler=c.scheduler_address))
            return elapsed

        res = paired({"serial": lambda: study_on("serial", 1), "pool": lambda: study_on("pool", WORKERS),
                      "dask": dask_fresh}, rounds=args.rounds, warmup=0)
        load1 = os.getloadavg()
        tables = {k: (tmp / f"{k}.csv").read_bytes() for k in ("serial", "pool", "dask", "dask-warm")}
    same = len(set(tables.values())) == 1
    cost = {}
    with cluster() as c:
        for name, (jobs, scheduler) in {"serial": (1, None), "pool": (WORKERS, None),
                                        "dask": (None, c.scheduler_address)}.items():
            with make_executor(jobs, scheduler) as ex:
                overhead_per_task(ex, 20)  # the pool's workers start here
                cost[name] = overhead_per_task(ex)
    ser = res.median("serial")
    from crawlerfeed.compiled import default_engine

    print(f"{DIAGRAM.name}: {n} points over (command.speed, friction.vs), {args.stop:g} s each, "
          f"{default_engine()} engine; {res.rounds} round(s); tables identical: {same}; load average "
          f"{load0[0]:.2f} before, {load1[0]:.2f} after (1/5/15 min after: {', '.join(f'{x:.2f}' for x in load1)})")
    print(f"  per point in this process: {point_s * 1e3:.1f} ms, of which stepping {step_s * 1e3:.1f} ms and "
          f"set-up {(point_s - step_s) * 1e3:.1f} ms")
    print(f"  serial                         {ser:7.3f} s  = {ser / n * 1e3:.1f} ms per point")
    for k, label in (("pool", f"process pool, {WORKERS} workers"), ("dask", f"Dask cluster, {WORKERS} fresh workers")):
        t = res.median(k)
        eff = [a / (WORKERS * b) for a, b in zip(res.times["serial"], res.times[k])]
        print(f"  {label:30s} {t:7.3f} s  parallel efficiency {statistics.median(eff):.2f} (median of "
              f"{len(eff)} paired rounds; min {min(eff):.2f}, max {max(eff):.2f})")
    eff = [a / (WORKERS * b) for a, b in zip(res.times["serial"], warm_s)]
    print(f"  {'Dask, warm (a second study)':30s} {statistics.median(warm_s):7.3f} s  parallel efficiency "
          f"{statistics.median(eff):.2f} (min {min(eff):.2f}, max {max(eff):.2f})")
    print(f"  (Dask cluster start-up {statistics.median(started):.1f} s, not counted)")
    print("  executor cost per trivial task: " + ", ".join(f"{k} {v * 1e3:.2f} ms" for k, v in cost.items())
          + f"  (a point here costs {ser / n * 1e3:.1f} ms)")
    if not same:
        raise SystemExit("the tables differ")


if __name__ == "__main__":
    main()
