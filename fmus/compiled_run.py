"""The compiled engine's entry (the ``compiled`` entry of crawlerfeed.engines): the whole
diagram in C when every node is native (compiled_engine.CompiledWhole, a strategy of the run
kernel), else compiled parts beside the other nodes in the Python master (compiled_parts.py);
the explicit coupling (extrapolation, node steps) in C (compiled_explicit.CompiledExplicit).
Either way the run kernel (crawlerfeed.run) owns the loop's contract."""

from __future__ import annotations

from crawlerfeed.blas import one_thread
from crawlerfeed.diagram import prepare
from crawlerfeed.diagram.coupling import coupling_of
from crawlerfeed.errors import UserError
from crawlerfeed.run import run, strategies
from crawlerfeed.run.engines import strategy_problem

from .compiled_engine import CHUNK, CompiledWhole, available, native_node
from .compiled_explicit import CompiledExplicit
from .compiled_parts import simulate_parts, split


def simulate(model, stop=None, step=None, master=None, output_interval=None, progress=False, chunk=CHUNK,
             record=None, coupling=None):
    """Run the diagram (Spec or Diagram) with the compiled engine, with its coupling options
    (and `coupling`'s changes): the plain coupling as the C master (whole or in parts), the
    explicit one in C (compiled_explicit.py, every node native).

    With one BLAS thread: the blocks' setup (eigenproblems, step tables) is on small matrices,
    where OpenBLAS's worker threads cost more than they give, and after a call they spin
    waiting for the next one, taking the second core from the C loop (10 s of the dual drive
    on a loaded 2-core machine: 0.38 s with the default threads, 0.07 s with one). The limit
    is crawlerfeed.blas's, whose controller is built once per process (threadpoolctl's scan of
    the loaded libraries cost ≈ 2-5 ms a run: a sweep point's budget)."""
    with one_thread():
        diagram, record, exp = prepare(model, record, stop=stop, step=step, master=master,
                                       output_interval=output_interval)
        c = coupling_of(diagram, coupling)
        strategy = strategies.choose(c, exp.step)
        problem = strategy_problem(ENGINE.name, strategy, c)   # also when called directly, not by engines.choose
        if problem:
            raise UserError(f"engine {ENGINE.name}: {problem}; use the python engine")
        if strategy == "explicit":
            return run(CompiledExplicit(diagram, exp, record, c), progress, chunk)
        groups = split(diagram, exp.step)
        if len(groups) == 1 and groups[0][1] is not None:
            names, cnodes = groups[0]
            return run(CompiledWhole(diagram, exp, record, c, names, cnodes), progress, chunk)
        return simulate_parts(diagram, groups, record, exp, progress)


def write_table(f, columns) -> bool:
    """Result tables as CSV in C (compiled_csv; False without a compiler: the caller writes)."""
    from .compiled_csv import write_table as write

    return write(f, columns)


def row_formatter(ncols: int, chunk_rows: int):
    """The C text of row-major blocks of result rows (compiled_csv.RowFormatter), or None
    without a compiler."""
    from .compiled_csv import RowFormatter, library

    return RowFormatter(ncols, chunk_rows) if library() is not None else None


def native(node, step: float) -> bool:
    """Whether a run at `step` steps the diagram node in C (its block then is only read:
    parameters packed, ports located), so that runs may share the block."""
    return native_node(node, step) is not None


class _Engine:
    """The entry of crawlerfeed.engines: available() and simulate(), whether a node is run
    in C (native), and the C writer of result tables (write_table, row_formatter)."""

    name = "compiled"
    strategies = ("plain", "explicit")   # the couplings it runs (crawlerfeed.run.strategies)
    available = staticmethod(available)
    simulate = staticmethod(simulate)
    write_table = staticmethod(write_table)
    row_formatter = staticmethod(row_formatter)
    native = staticmethod(native)


ENGINE = _Engine()
