"""Reproduce the paper: run one scenario per figure, bisect the critical speeds, and write the
figures and the report of results R1–R6 (docs/MODEL.md §1; the criteria were declared before
the runs in docs/identification.md and are the rules of crawlerfeed.paper.verdicts).

Scenario files live in ``scenarios/paper``. A name ``figNN_<drive>_<what>.yaml`` is paper
figure NN; other files (``r5_<drive>_<speed>.yaml``) are extra runs the report needs. Each
file extends ``../single_drive.yaml`` or ``../dual_drive.yaml`` and sets the command
(``command.speed``, ``command.shape``, ``command.period``) through ``overrides``.

Three steps: ``plan`` (the scenarios, the runs without the Stribeck term that R3/R5 compare
against, the bisections), ``execute`` (all runs in one process pool; a constant feed whose
envelope is still undecided is run again twice as long, as in critical-speed), ``report``
(metrics, verdicts, figures with their CSV, report.json, report.md, readme_table.md).
Everything is written completely or not at all (temporary file, then rename).
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import write_text_files
from ..errors import UserError
from ..executors import make_executor
from .signals import COMMAND_VELOCITY as REF, FEED_SPEED, TABLE_VELOCITY as SIGNAL
from .critical_speed import DEFAULT_HI, DEFAULT_LO, DEFAULT_TOL
from .verdicts import PAPER  # noqa: F401  (re-exported: the paper's statements)

# the bisection of `crawlerfeed critical-speed` with its defaults, so that both give the same V_cr
BISECTION = {"single": (DEFAULT_LO, DEFAULT_HI), "dual": (DEFAULT_LO, DEFAULT_HI)}  # m/s
BISECTION_TOL = DEFAULT_TOL
BASES = {"single": "single_drive.yaml", "dual": "dual_drive.yaml"}
NO_STRIBECK_SPEEDS = (2.5, 3.8)  # mm/s: the runs repeated with Fs = Fc (R3, R5)
PAIRS = ((10, 16), (18, 19), (22, 20), (23, 21))  # (single, dual) figures at the same command
OUTPUT_INTERVAL = 2e-4  # s
_NAME = re.compile(r"^(?:fig(?P<fig>\d+)|(?P<tag>[a-z]\w*?))_(?P<drive>single|dual)_")


def default_scenario_dir() -> Path:
    import crawlerfeed.scenarios as sc

    return Path(sc.__file__).parent / "paper"


@dataclass
class Scenario:
    name: str
    path: Path
    figure: int | None
    drive: str
    shape: str
    speed: float  # m/s: constant speed or sine amplitude
    period: float | None
    stop: float
    description: str


def discover(directory: Path, signal: str = SIGNAL, ref: str = REF) -> list[Scenario]:
    from .constant_runs import has_port
    from ..diagram import load_diagram
    from ..yamlsource import load_yaml

    directory = Path(directory)
    if not directory.is_dir():
        raise UserError(f"no scenario directory {directory}")
    out = []
    for path in sorted(directory.glob("*.yaml")):
        m = _NAME.match(path.name)
        if not m:
            raise UserError(f"{path}: name it figNN_<single|dual>_<what>.yaml or <tag>_<single|dual>_<what>.yaml")
        d = load_diagram(path)
        if "command" not in d.nodes:
            raise UserError(f"{path}: no node 'command' (the feed profile)")
        for sig in (signal, ref):
            if not has_port(d, sig):
                raise UserError(f"{path}: the diagram has no port {sig!r} (needed for the figure and the metric)")
        p = d.nodes["command"].block.p
        desc = load_yaml(path).get("description", "") or ""
        shape = str(p.get("shape", "constant"))
        out.append(Scenario(path.stem, path, int(m["fig"]) if m["fig"] else None, m["drive"], shape,
                            float(p["speed"]), float(p["period"]) if shape == "sine" else None,
                            d.experiment.stop, " ".join(str(desc).split())))
    return out


def select(scenarios: list[Scenario], only: list[str] | None) -> list[Scenario]:
    if not only:
        return scenarios
    keep = []
    for s in scenarios:
        if s.name in only or (s.figure is not None and str(s.figure) in only):
            keep.append(s)
    unknown = [o for o in only if not any(o == s.name or (s.figure is not None and o == str(s.figure))
                                          for s in scenarios)]
    if unknown:
        raise UserError(f"--only: no scenario {', '.join(unknown)} (figures: "
                        f"{', '.join(str(s.figure) for s in scenarios if s.figure)})")
    return keep


# ---------------------------------------------------------------------------------------------
def no_stribeck(path: str) -> dict:
    """Overrides that remove the Stribeck term from every friction contact: Fs = Fc."""
    from ..diagram import load_diagram

    d = load_diagram(path)
    return {f"{n}.Fs": float(node.block.p["Fc"]) for n, node in d.nodes.items()
            if "Fc" in node.block.p and "Fs" in node.block.p}


def judged_length(path: str, speed: float, stop: float) -> float:
    """The length [s] a constant feed of the scenario `path` is judged on: the scenario's stop
    time, longer when the loop linearised at `speed` asks for it (crawlerfeed.paper.run_length;
    the scenario's own parameters, so the run without the Stribeck term gets the same length)."""
    from .run_length import required_length

    return required_length(path, {}, FEED_SPEED, [speed], base=stop)["stop_s"]


def run_scenario(path: str, output_interval: float = OUTPUT_INTERVAL, signal: str = SIGNAL, ref: str = REF,
                 overrides: dict | None = None, speed: float | None = None, extensions: int = 3) -> dict:
    """Simulate one scenario file (in a worker process); time and the two velocities back. With
    `speed` (a constant feed) the run is as long as judged_length says, and an undecided
    envelope makes it twice as long, up to `extensions` times."""
    from ..compiled import SimulationError, default_engine, simulate
    from ..diagram import load_diagram
    from .creep import constant_feed_arrays

    d = load_diagram(path, overrides or {})
    wall0 = time.perf_counter()
    stop = d.experiment.stop if speed is None else judged_length(path, speed, d.experiment.stop)
    for k in range(extensions + 1):
        status, message = "ok", ""
        try:
            res = simulate(d, stop=stop, output_interval=output_interval, record=[signal, ref],
                           engine=default_engine())
        except SimulationError as exc:
            res, status, message = exc.result, "failed", str(exc)
            break
        if speed is None or constant_feed_arrays(res.time, res[signal], speed, final=False).creeping is not None:
            break
        stop *= 2.0
    return {"time": res.time, "v": res[signal], "v_ref": res[ref], "status": status, "message": message,
            "final": k == extensions, "wall_s": time.perf_counter() - wall0}


def metrics(s, run: dict) -> dict:
    from .creep import constant_feed_arrays, sine_feed_arrays

    if run["status"] != "ok":
        return {"status": run["status"], "message": run["message"]}
    if s.shape == "sine":
        m = sine_feed_arrays(run["time"], run["v"], run["v_ref"], s.speed, s.period).as_dict()
    else:
        m = constant_feed_arrays(run["time"], run["v"], s.speed, final=True).as_dict()
    m["status"] = "ok"
    return m


# -- plan -------------------------------------------------------------------------------------
@dataclass
class Plan:
    directory: Path
    scenarios: list
    drives: list  # bisected
    brackets: dict
    tol: float
    jobs: int
    signal: str = SIGNAL
    ref: str = REF
    extra: list = field(default_factory=list)  # (scenario, overrides): runs without the Stribeck term
    search: dict = field(default_factory=dict)  # critical_speed's options (auto_length, mechanism, sliding)


def plan(scenario_dir=None, only=None, bisection=True, jobs=None, signal=SIGNAL, ref=REF,
         brackets=None, tol=BISECTION_TOL, search=None) -> Plan:
    from .critical_speed import DEFAULT_PARAM, check_diagram

    directory = Path(scenario_dir) if scenario_dir else default_scenario_dir()
    scenarios = select(discover(directory, signal, ref), only)
    drives = (sorted({s.drive for s in scenarios}) if only else ["dual", "single"]) if bisection else []
    for drive in drives:
        check_diagram(str(directory.parent / BASES[drive]), {}, DEFAULT_PARAM, signal)
    extra = [(s, no_stribeck(str(s.path))) for s in scenarios
             if s.shape == "constant" and any(abs(s.speed * 1e3 - v) < 1e-6 for v in NO_STRIBECK_SPEEDS)]
    return Plan(directory, scenarios, drives, dict(BISECTION, **(brackets or {})), tol,
                jobs or os.cpu_count() or 1, signal, ref, extra, dict(search or {}))


# -- execute ----------------------------------------------------------------------------------
def _bar(p: Plan, progress: bool):
    from .critical_speed import planned_runs

    if not progress:
        return None
    from tqdm import tqdm

    # the bisections' share is an estimate: run lengths and flutter edges add runs as they go
    total = len(p.scenarios) + len(p.extra) + sum(planned_runs(*p.brackets[d], p.tol) for d in p.drives)
    return tqdm(total=total, unit="run", desc="reproduce", file=sys.stderr, dynamic_ncols=True)


def _bisect_all(p: Plan, executor, tick, crit, errors) -> list:
    """critical-speed's own search per drive (the same V_cr, mechanism and length check), the
    drives in threads sharing the pool."""
    from .critical_speed import critical_speed

    def one(drive):
        try:
            base = str(p.directory.parent / BASES[drive])
            lo, hi = p.brackets[drive]
            res = critical_speed(base, lo, hi, p.tol, signal=p.signal, jobs=p.jobs, executor=executor,
                                 hopf=p.signal == SIGNAL, on_run=tick, **p.search)  # hopf: the paper's blocks
            crit[drive] = res.as_json()
        except BaseException as exc:  # reported after the join
            errors.append(exc)

    threads = [threading.Thread(target=one, args=(d,), daemon=True) for d in p.drives]
    for th in threads:
        th.start()
        if executor is None:
            th.join()
    return threads


def execute(p: Plan, progress: bool = False) -> tuple[dict, dict, dict]:
    """(runs by name, runs without the Stribeck term by name, critical speeds by drive)."""
    bar, lock = _bar(p, progress), threading.Lock()

    def tick(_=None):
        if bar is not None:
            with lock:
                bar.update(1)

    crit, errors = {}, []
    executor = make_executor(p.jobs) if p.jobs > 1 else None
    if executor is not None:
        # start the workers now, from this thread alone: a pool forked later from the bisection
        # threads can copy a lock another thread holds (an import under way) and hang
        executor.submit(abs, 0).result()
    jobs = [(s.name, s, None) for s in p.scenarios] + [(s.name, s, o) for s, o in p.extra]

    def submit(s, over):
        args = (str(s.path), OUTPUT_INTERVAL, p.signal, p.ref, over, s.speed if s.shape == "constant" else None)
        return executor.submit(run_scenario, *args) if executor else args

    try:
        threads = _bisect_all(p, executor, tick, crit, errors)
        pending = [(name, over, submit(s, over)) for name, s, over in jobs]
        runs, plain = {}, {}
        for name, over, f in pending:
            (plain if over else runs)[name] = f.result() if executor else run_scenario(*f)
            tick()
        for th in threads:
            th.join()
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
        if bar is not None:
            bar.close()
    if errors:
        raise errors[0]
    return runs, plain, crit


# -- report -----------------------------------------------------------------------------------
def facts(p: Plan, runs: dict, plain: dict, crit: dict, ms: dict):
    from .creep import fluctuation
    from .verdicts import Facts

    f = Facts(crit=crit)
    key = {}

    def put(table, k, fl):
        getattr(f, table)[k] = fl["after"]
        f.transient[(table, k)] = {"transient": fl["transient"], "from_s": fl["from_s"]}

    for s in p.scenarios:
        m = ms[s.name]
        if m.get("status") != "ok":
            continue
        k = (s.drive, round(s.speed * 1e3, 6))
        (f.sine if s.shape == "sine" else f.const)[k] = m
        if s.shape == "constant":
            key[k] = s
            if s.name in plain and plain[s.name]["status"] == "ok":
                put("fif", k, fluctuation(runs[s.name]["time"], runs[s.name]["v"], plain[s.name]["v"], s.speed))
    for (drive, v), s in key.items():
        other = key.get(("dual", v))
        if drive == "single" and other is not None:
            a, b = runs[s.name], runs[other.name]
            put("gap", v, fluctuation(a["time"], a["v"], b["v"], s.speed))
    return f


def _shown(s, run: dict) -> dict:
    """The part of a run a figure shows: the scenario's own stop time (a constant feed may have
    been judged on a longer run; its metrics say how long)."""
    if run["status"] != "ok" or run["time"][-1] <= s.stop + 1e-9:
        return run
    m = run["time"] <= s.stop + 1e-9
    return dict(run, time=run["time"][m], v=run["v"][m], v_ref=run["v_ref"][m])


def figures(p: Plan, runs: dict, ms: dict, out: Path) -> list[str]:
    """Every figure with its CSV, drawn in a process pool of p.jobs workers (a figure is ≈ 0.25 s
    of matplotlib, half of it the constrained layout: 5 s of the reproduction drawn one by one)."""
    from .figures import plot_figure, plot_pair

    runs = {s.name: _shown(s, runs[s.name]) for s in p.scenarios}
    by_fig = {s.figure: s for s in p.scenarios if s.figure is not None}
    tasks = [(plot_figure, (s, runs[s.name], ms[s.name], out / f"fig{s.figure:02d}.png"))
             for s in p.scenarios if s.figure is not None]
    for a, b in PAIRS:
        if a in by_fig and b in by_fig and runs[by_fig[a].name]["status"] == runs[by_fig[b].name]["status"] == "ok":
            sa, sb = by_fig[a], by_fig[b]
            tasks.append((plot_pair, ((sa, runs[sa.name]), (sb, runs[sb.name]), out / f"pair_fig{a:02d}_fig{b:02d}.png")))
    if p.jobs > 1 and len(tasks) > 1:
        with make_executor(min(p.jobs, len(tasks))) as pool:
            drawn = [pool.submit(fn, *args) for fn, args in tasks]
            return [f for d in drawn for f in d.result()]
    return [f for fn, args in tasks for f in fn(*args)]


def _run_rows(p: Plan, runs: dict, ms: dict) -> list[dict]:
    return [{"name": s.name, "figure": s.figure, "drive": s.drive, "shape": s.shape,
             "command": (f"sine {s.speed * 1e3:g} mm/s, T {s.period:g} s" if s.shape == "sine"
                         else f"{s.speed * 1e3:g} mm/s"),
             "speed_mm_s": s.speed * 1e3, "period_s": s.period, "stop_s": float(runs[s.name]["time"][-1]),
             "description": s.description, "status": runs[s.name]["status"],
             "wall_s": round(runs[s.name]["wall_s"], 3), "metrics": ms[s.name]} for s in p.scenarios]


def reproduce(out_dir="reproduction", jobs=None, only=None, bisection=True, scenario_dir=None, progress=False,
              signal=SIGNAL, ref=REF, brackets=None, tol=BISECTION_TOL, readme=None, search=None) -> dict:
    """Plan, execute, report: figures, CSV and both reports in out_dir; the report back.
    `readme`: a file whose generated table (between the markers of crawlerfeed.paper.report)
    is replaced by this run's. `signal`/`ref`/`brackets` exist for test rigs with other names;
    `search`: options of critical_speed (e.g. {"sliding": False} for a quick rig)."""
    from .report import render_markdown, render_readme_table, update_readme
    from .verdicts import judge

    wall0 = time.perf_counter()
    p = plan(scenario_dir, only, bisection, jobs, signal, ref, brackets, tol, search)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs, plain, crit = execute(p, progress)
    ms = {s.name: metrics(s, runs[s.name]) for s in p.scenarios}
    report = {
        "paper": "Science Progress 2021, doi 10.1177/00368504211031387",
        "results": judge(facts(p, runs, plain, crit, ms)),
        "critical_speeds": crit,
        "runs": _run_rows(p, runs, ms),
        "criteria": "docs/identification.md (declared before the runs); rules: crawlerfeed/paper/verdicts.py",
        "bisection": {d: {"bracket_mm_s": [p.brackets[d][0] * 1e3, p.brackets[d][1] * 1e3], "tol_mm_s": p.tol * 1e3}
                      for d in p.drives} or "skipped",
        "parameters": identified_parameters(p.directory),
        "monte_carlo": _stored_monte_carlo(),
        "figures": figures(p, runs, ms, out),
        "jobs": p.jobs,
        "wall_s": time.perf_counter() - wall0,
    }
    table = render_readme_table(report)
    write_text_files({out / "report.json": json.dumps(report, indent=1, default=_json_default) + "\n",
                      out / "report.md": render_markdown(report), out / "readme_table.md": table})
    if readme is not None:
        update_readme(Path(readme), table)
    return report


def _stored_monte_carlo() -> str | None:
    """The Monte Carlo table over the tag-A ranges (crawlerfeed uncertainty mc), when stored."""
    from .uncertainty import stored_table

    return stored_table()


def identified_parameters(directory: Path) -> list[dict]:
    """Entries tagged C or D with a docs/identification.md source, in the parameter files."""
    from ..yamlsource import load_yaml

    out = []
    params = directory.parent / "params"
    for f in sorted(params.glob("*.yaml")) if params.is_dir() else []:
        for set_name, entries in (load_yaml(f).get("parameter_sets", {}) or {}).items():
            for pname, e in (entries or {}).items():
                if isinstance(e, dict) and "identification" in str(e.get("source", "")):
                    out.append({"set": set_name, "parameter": pname, "value": str(e.get("value")),
                                "tag": str(e.get("tag", "")), "source": str(e.get("source", ""))})
    return out


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, float) and not math.isfinite(o):
        return None
    raise TypeError(type(o).__name__)
