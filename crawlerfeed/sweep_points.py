"""A sweep point's spec without reading the diagram again: the study's base spec (the file
with --set and the experiment options) is loaded once per worker process, and each point
writes its varied parameters into it.

What load_spec does with an override of a block type's real parameter is: convert it to SI
with the parameter's declared unit (the study did that already: ``Study.points`` holds the
SI value beside the text) and bind it in place of the file's value, located at ``--set
node.param``; the ports the block type declares for the new values are asked again. The
point's spec here is that: the base spec with the varied bindings replaced, the ports checked
against the base's. Anything else (a node kind's file, a parameter that is not real, ports
that change with the value) answers None, and the point is loaded from the file as before
(crawlerfeed.diagram.load_spec). The base is kept for one run of a study (`run`, a token
run_study makes afresh each time): a Dask worker that outlives the study reads the files
again for the next one, edited or not.

Reading the file is what a point saved: 16-21 ms of YAML and parameter sets a point at
20-35 ms of set-up (the single drive, 2 s points, tests/test_sweep_points.py checks the two
ways give the same spec and the same run).
"""

from __future__ import annotations

from dataclasses import replace

from .errors import Location

_BASES: dict = {}   # (run, path, sets, experiment) -> [base Spec, its blocks or None]
_MAX_BASES = 4


def _base(run: str, path: str, sets: tuple, experiment: tuple) -> list:
    from .diagram import load_spec

    key = (run, path, sets, experiment)
    entry = _BASES.get(key)
    if entry is None:
        entry = [load_spec(path, dict(sets), dict(experiment)), None]
        if len(_BASES) >= _MAX_BASES:
            _BASES.clear()
        _BASES[key] = entry
    return entry


def base_spec(run: str, path: str, sets: tuple, experiment: tuple):
    """The study's spec before any point, loaded once per process and study run."""
    return _base(run, path, sets, experiment)[0]


def point_diagram(run: str, path: str, sets: tuple, experiment: tuple, spec, varied: tuple, engine: str):
    """The planned point. With the compiled engine, the nodes no varied parameter touches
    take the blocks built once from the base spec, shared by the points, when the engine
    steps them in C (its entry's ``native``): a C run reads a block's parameters and ports
    and never steps or changes it, and a block type's block is built from its name and SI
    parameters alone, so it is what building it again gives (the screw's modal set-up: 6-8
    ms of a point). Every other block (the Python engine's, a node the compiled engine
    leaves to the Python master, a node kind's file such as an FMU) is built afresh."""
    from . import plugins
    from .diagram import DiagramError, plan

    native = getattr(plugins.get(plugins.ENGINES, engine), "native", None) if engine != "python" else None
    if native is None:
        return plan(spec)
    entry = _base(run, path, sets, experiment)
    base = entry[0]
    if entry[1] is None:
        try:
            nodes = plan(base).nodes
        except DiagramError:   # a value of the file no block takes, which every point replaces
            nodes = {}
        step = base.experiment.step
        entry[1] = {n: node.block for n, node in nodes.items()
                    if base.components[n].source is None and native(node, step)}
    touched = {key.partition(".")[0] for key, _ in varied}
    shared = {n: b for n, b in entry[1].items()
              if n not in touched and spec.components.get(n) == base.components[n]
              and spec.experiment.step == base.experiment.step}
    return plan(spec, shared)


def point_spec(run: str, path: str, sets: tuple, experiment: tuple, varied: tuple):
    """The point's Spec (`varied`: ((node.param, SI value), ...)) from the base spec, or None
    when the point must be loaded from the file (see the module's docstring)."""
    from .block import BlockError
    from .diagram.spec import Binding, Connector
    from .registry import block_types

    spec = base_spec(run, path, sets, experiment)
    by_node: dict[str, dict[str, float]] = {}
    for key, si in varied:
        node, _, param = key.partition(".")
        by_node.setdefault(node, {})[param] = si
    components = dict(spec.components)
    for node, values in by_node.items():
        comp = components.get(node)
        if comp is None or comp.source is not None:
            return None
        cls = block_types().get(comp.type)
        declared = {v.name: v for v in getattr(cls, "PARAMETERS", ())}
        if any(p not in declared or declared[p].kind != "real" or not isinstance(si, float)
               for p, si in values.items()):
            return None
        params = dict(comp.parameters)
        for p, si in values.items():
            params[p] = Binding(p, si, Location(f"--set {node}.{p}", 0, 0))
        try:
            inputs, outputs = cls.ports(node, {k: b.value for k, b in params.items()})
        except (BlockError, ArithmeticError, ValueError):
            return None   # the file's way reports it, located
        if (tuple(Connector.of(v) for v in inputs) != tuple(comp.inputs)
                or tuple(Connector.of(v) for v in outputs) != tuple(comp.outputs)):
            return None
        components[node] = replace(comp, parameters=params)
    return replace(spec, components=components)


def prime(task, engine: str) -> bool:
    """Load the base spec and the shared blocks of `task`'s study run in this process: before
    a pool forks its workers from it, each worker then starts with them (40-60 ms a worker
    less at its first point), and they are what ``payload`` ships to a cluster's workers.
    A point that cannot take this way primes nothing (False)."""
    from .errors import UserError

    try:
        spec = point_spec(task.run, task.path, task.sets, task.experiment, task.varied)
        if spec is not None:
            point_diagram(task.run, task.path, task.sets, task.experiment, spec, task.varied, engine)
            return True
    except UserError:
        pass   # the point reports it where it runs
    return False


def payload(task) -> tuple | None:
    """(key, base spec, shared blocks or None) of `task`'s study run as primed here, for
    ``install`` in a worker that did not fork from it (a Dask worker): the diagram read and
    planned once for the study instead of once per worker (unpickling it: < 1 ms, reading
    the single drive's YAML and planning it: ≈ 50 ms). None when it is not primed."""
    key = (task.run, task.path, task.sets, task.experiment)
    entry = _BASES.get(key)
    if entry is None:
        return None
    return key, entry[0], entry[1]


def install(shipped: tuple | None) -> None:
    """The base of a study run as ``payload`` made it, unless this process has it."""
    if shipped is None:
        return
    key, spec, blocks = shipped
    if key not in _BASES:
        if len(_BASES) >= _MAX_BASES:
            _BASES.clear()
        _BASES[key] = [spec, blocks]


def clear() -> None:
    """Forget the base specs (tests)."""
    _BASES.clear()

