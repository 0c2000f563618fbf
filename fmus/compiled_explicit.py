"""The explicit coupling in the compiled engine: extrapolated inputs (order 0, 1, 2 per
connection), node rates (rate_transition hold or extrapolate), Gauss-Seidel or Jacobi, the
feedthrough refresh; the algorithm of crawlerfeed/coupling/explicit.py in C (cf_explicit.c),
a ``bulk`` strategy of the run kernel like CompiledWhole.

The structure it steps (links with their orders, rates, which nodes are refreshed) is the
Python strategy's own (crawlerfeed.coupling.Network and Explicit), handed to C as arrays, so
that the two cannot disagree on it; the extrapolation weights are one closed form
(extrapolation.weights) that C evaluates in the same order, and the results agree to the bit
(tests/test_compiled_coupling.py). A node of rate m is packed with the step tables of its own
step m h. Not in C: power bonds (their energy columns), the iterative coupling and step
control; crawlerfeed.run.engines refuses those for this engine with a message.
"""

from __future__ import annotations

import numpy as np

from crawlerfeed.coupling.explicit import Explicit
from crawlerfeed.coupling.network import Network
from crawlerfeed.errors import UserError

from .compiled_engine import CompiledWhole, native_node


def explicit_nodes(diagram, coupling, h: float):
    """The C nodes of the diagram in execution order, each packed for its own step (rate x h);
    UserError naming the first node that has no C model."""
    cnodes = []
    for name in diagram.order:
        node = diagram.nodes[name]
        cn = native_node(node, coupling.rate(name, h) * h)
        if cn is None:
            what = "an FMU" if node.fmu is not None else f"type {node.block.type_name!r}, without a C model here"
            raise UserError(f"engine compiled: the explicit coupling (extrapolation, node steps) runs in C only "
                            f"when every node does, and node {name!r} is {what}; use the python engine")
        cnodes.append(cn)
    return cnodes


class CompiledExplicit(CompiledWhole):
    """``cfx_run`` steps a chunk of the explicit coupling and writes its rows; the rest is
    CompiledWhole's (rows, non-finite outputs, failures, meta)."""

    name = "explicit"

    def __init__(self, diagram, exp, record, coupling):
        self.net = net = Network(diagram, coupling, exp.step)
        net.check_steps(exp.steps)
        super().__init__(diagram, exp, record, coupling, net.names, explicit_nodes(diagram, coupling, exp.step))
        refresh = Explicit(net, exp.master).refresh
        links = [L for into in net.into for L in into]     # node by node, in the order Python gathers them
        start = np.cumsum([0] + [len(into) for into in net.into])
        arrays = [start, [L.src for L in links], [L.port for L in links], [L.input for L in links],
                  [L.order for L in links], net.rates, refresh, net.feedthrough]
        self._arrays = [np.array(list(a) + [0], dtype=np.intc) for a in arrays]   # kept alive with x
        lib = self.inst.lib
        self.x = lib.cfx_new(self.inst.ptr, int(exp.master == "jacobi"), *(a.ctypes.data for a in self._arrays))
        if not self.x:
            raise UserError("compiled engine: out of memory creating the explicit coupling")

    def initialize(self, t0: float) -> None:
        super().initialize(t0)
        self.inst.lib.cfx_start(self.x)

    def _run(self, *args) -> int:
        return self.inst.lib.cfx_run(self.x, *args)

    def meta(self) -> dict:
        c = self.coupling
        return {**super().meta(), "coupling": c.algorithm, "extrapolation": c.extrapolation, "strategy": self.name,
                "iterations": 0, "bonds": {}}

    def terminate(self, quiet: bool) -> None:
        if self.x:
            self.inst.lib.cfx_free(self.x)
            self.x = None
        super().terminate(quiet)
