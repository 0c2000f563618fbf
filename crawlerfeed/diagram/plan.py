"""Plan: a spec's components built as blocks, in execution order, ready for a run.

A Diagram is one such plan: its blocks are live, stateful objects, so a run that must not
share them with another builds its own plan from the spec (``plan(spec)``). A registry
type is built as ``Type(name, SI parameters)`` (its own parameter checks run here, in
``setup``); a node kind's file by ``kind.instantiate(name, path, parameters)``. Every
node that cannot be built is reported at once, located at the node.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import plugins
from ..blas import one_thread
from ..block import Block, BlockError
from ..errors import DiagramError, Location, UserError
from ..registry import block_types
from .check import execution_order
from .experiment import Experiment
from .problems import Problems
from .spec import Component, Connection, Spec


@dataclass
class Node:
    name: str
    block: Block
    type: str  # block type name, or the node kind's key ("fmu")
    where: Location | None = None
    fmu: Path | None = None
    constant_inputs: dict[str, float] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)  # SI values given (for export)


@dataclass
class Diagram:
    """A planned diagram: the spec's components as blocks, in execution order."""

    path: Path
    nodes: dict[str, Node]
    connections: list[Connection]
    experiment: Experiment
    record: list[str]
    order: list[str]  # execution order (Gauss-Seidel), by direct feedthrough
    parameter_sets: dict[str, dict[str, Any]] = field(default_factory=dict)
    spec: Spec | None = None  # what it was planned from

    def block(self, name: str) -> Block:
        return self.nodes[name].block

    def port_unit(self, signal: str) -> str | None:
        node, port = signal.split(".", 1)
        blk = self.nodes[node].block
        for v in list(blk.outputs) + list(blk.inputs):
            if v.name == port:
                return v.unit
        return None


def plan(spec: Spec, built: dict[str, Block] | None = None) -> Diagram:
    """Build the blocks of `spec`; DiagramError naming every node that cannot be built.
    `built`: blocks to take as they are for some nodes (the caller's copies of blocks built
    from components equal to these, never stepped: crawlerfeed.sweep_points)."""
    order, found = execution_order(spec.components, spec.connections)
    if found:
        raise DiagramError(found)
    problems = Problems()
    nodes: dict[str, Node] = {}
    built = built or {}
    with one_thread():  # blocks factorise small matrices as they are built (modes, expm)
        for name, comp in spec.components.items():
            block = built[name] if name in built else _build(comp, problems)
            if block is not None:
                nodes[name] = Node(name, block, comp.type, comp.type_where, comp.source, dict(comp.constant_inputs),
                                   {} if comp.source else {k: b.value for k, b in comp.parameters.items()})
    problems.raise_if_any()
    return Diagram(spec.path, nodes, list(spec.connections), spec.experiment, list(spec.record), order,
                   {k: dict(s) for k, s in spec.parameter_sets.items()}, spec)


def prepare(model: Spec | Diagram, record=None, **changes) -> tuple[Diagram, list[str], Experiment]:
    """What a run needs: a Diagram (a Spec is planned afresh, with blocks of its own), the
    signals to record (`record`, else the diagram's) and the experiment with `changes`
    (stop, step, master, output_interval; None keeps the diagram's), validated before any
    block is built. UserError when a signal names no port or the experiment cannot run."""
    spec = model if isinstance(model, Spec) else model.spec
    exp = model.experiment.replace(**changes)
    signals = None if record is None else list(spec.with_record(record).record)
    diagram = plan(model) if isinstance(model, Spec) else model
    return diagram, list(diagram.record) if signals is None else signals, exp


def _build(comp: Component, problems: Problems) -> Block | None:
    values = {k: b.value for k, b in comp.parameters.items()}
    if comp.source is None:
        try:
            block = block_types()[comp.type](comp.name, values)
        except BlockError as exc:
            problems.add(comp.body_where, str(exc))
            return None
        except (ArithmeticError, ValueError) as exc:  # numerics a block's own checks did not foresee
            problems.add(comp.body_where, f"node {comp.name!r}: its parameters give no usable {comp.type} block "
                                          f"({type(exc).__name__}: {str(exc)[:200]})")
            return None
    else:
        try:
            kind = plugins.get(plugins.NODE_KINDS, comp.type)
            block = kind.instantiate(comp.name, comp.source, values, {k: b.value for k, b in comp.options.items()})
        except (UserError, BlockError) as exc:  # located at the option the error names, if any
            key = getattr(exc, "key", None)
            where = comp.options[key].where if key in comp.options else comp.type_where
            problems.add(where, f"node {comp.name!r}: {exc}")
            return None
    described = ([c.name for c in comp.inputs], [c.name for c in comp.outputs])
    built = ([v.name for v in block.inputs], [v.name for v in block.outputs])
    if built != described:  # a block whose declare_ports reads more than its parameters
        problems.add(comp.body_where, f"node {comp.name!r}: the block has ports {built} but was described "
                                      f"with {described}")
        return None
    return block
