"""The one place a run's engine and strategy are chosen, and the run itself.

Engines: ``python`` (the strategies of this package, always there) and ``compiled`` (the
blocks' C models and the C master in-process; a plug-in of the entry-point group
crawlerfeed.engines, registered by the FMU bridge that holds the C models; this package
never imports it). The engine is the experiment's ``engine`` (``experiment: {engine:
compiled}``, ``run --engine``), else the caller's, else python; ``default_engine()`` is what
the analyses use: compiled where a C compiler is found. The strategy follows from the
coupling options (strategies.choose). Every result says in ``meta["engine"]`` which engine ran.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from .. import plugins
from ..diagram import prepare
from ..diagram.coupling import coupling_of
from ..diagram.experiment import ENGINES
from ..errors import UserError
from ..results import Result
from . import kernel, strategies
from .kernel import SimulationError


@dataclass(frozen=True)
class Choice:
    engine: str          # python | compiled
    strategy: str        # a registered strategy (strategies.REGISTRY)
    coupling: object     # the run's coupling options (crawlerfeed.diagram.coupling.Coupling)


def engine_problem(name: str) -> str | None:
    """None when engine `name` can run here, else why not."""
    if name == "python":
        return None
    if name not in ENGINES:
        return f"unknown engine {name!r}; expected one of {', '.join(ENGINES)}"
    engine = plugins.get(plugins.ENGINES, name)
    if engine is None:
        return f"the {name} engine is not installed" + plugins.missing_hint(plugins.ENGINES)
    return engine.available()


@lru_cache(maxsize=1)
def default_engine() -> str:
    """'compiled' when it can run here (its plug-in and a C compiler), else 'python'."""
    return "compiled" if engine_problem("compiled") is None else "python"


def choose(model, engine: str | None = None, coupling=None, step: float | None = None) -> Choice:
    """Engine and strategy of a run of `model` (Spec or Diagram): the experiment's engine,
    else `engine`, else python; the strategy its coupling options (with `coupling`'s changes)
    ask for at the base step `step` (default the experiment's). UserError when the engine
    cannot run here or cannot run that strategy."""
    name = getattr(model.experiment, "engine", None) or engine or "python"
    problem = engine_problem(name)
    if problem:
        raise UserError(f"engine {name}: {problem}")
    c = coupling_of(model, coupling)
    strategy = strategies.choose(c, step if step is not None else model.experiment.step)
    if name != "python":
        problem = strategy_problem(name, strategy, c)
        if problem:
            raise UserError(f"engine {name}: {problem}; use the python engine")
    return Choice(name, strategy, c)


def strategy_problem(name: str, strategy: str, c) -> str | None:
    """None when engine `name` runs `strategy` with the coupling options `c`, else why not:
    an engine lists the strategies it runs (``strategies``, default plain only); power bonds'
    energy columns are the Python strategies' alone."""
    runs = getattr(plugins.get(plugins.ENGINES, name), "strategies", ("plain",))
    if strategy not in runs:
        what = {"adaptive": f"step control {c.step_control!r}", "iterative": "coupling 'iterative'"}.get(
            strategy, f"the {strategy} coupling (extrapolation or node steps)")
        return f"it runs the {' and '.join(runs)} couplings, not {what}"
    if c.bonds:
        return (f"power bonds ({', '.join(b.name for b in c.bonds)}) record their energy columns on the "
                f"python engine only")
    return None


def simulate(model, stop=None, step=None, master=None, output_interval=None, progress: bool = False,
             record=None, engine: str | None = None, coupling=None, chunk: int = 5000) -> Result:
    """Run `model` (Spec or Diagram) with the engine and strategy `choose` picks; a
    SimulationError keeps the rows recorded before the run stopped, whatever the engine."""
    choice = choose(model, engine, coupling, step)
    try:
        if choice.engine == "python":
            result = simulate_python(model, stop, step, master, output_interval, progress, record, choice.coupling,
                                     chunk, choice.strategy)
        else:
            result = plugins.get(plugins.ENGINES, choice.engine).simulate(
                model, stop=stop, step=step, master=master, output_interval=output_interval, progress=progress,
                record=record, coupling=choice.coupling)
    except SimulationError as exc:
        exc.result.meta["engine"] = choice.engine
        raise
    result.meta["engine"] = choice.engine
    return result


def simulate_python(model, stop=None, step=None, master=None, output_interval=None, progress: bool = False,
                    record=None, coupling=None, chunk: int = 5000, strategy: str | None = None) -> Result:
    """The python engine: `model` planned (a Spec afresh, a Diagram's own blocks), the
    strategy its coupling asks for (or `strategy`), run under the kernel."""
    diagram, signals, exp = prepare(model, record, stop=stop, step=step, master=master,
                                    output_interval=output_interval)
    c = coupling_of(diagram, coupling)
    cls = strategies.get(strategy or strategies.choose(c, exp.step))
    return kernel.run(cls(diagram, exp, signals, c), progress, chunk)
