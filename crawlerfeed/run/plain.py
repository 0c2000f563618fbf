"""The plain strategy: the generated fixed-step Gauss-Seidel/Jacobi loop.

Communication step h, inputs held constant over a step (zero-order hold).

- **Gauss-Seidel** (default): blocks in execution order (every direct-feedthrough source
  before its user); each block takes its inputs from the latest values — outputs at t+h of the
  blocks already stepped, at t of the others — then steps.
- **Jacobi**: every block takes its inputs from the outputs at t, all step, then blocks with
  direct feedthrough refresh those outputs in order with the inputs at t+h.

The step loop is generated as Python source from the wiring (one line per connection and
per block call, lists and bound methods as local variables: arguments with defaults), because
a generic loop over connection objects costs several times more than the arithmetic of small
blocks. After every step it tests all outputs for NaN/Inf (one sum: s - s is 0 for a finite
s only; a block's list of outputs summed by the builtin sum) and returns at the first bad
step; a step that raises leaves it as StepFailed with its step number (a try costs nothing
in the loop).
"""

from __future__ import annotations

from . import signals
from .kernel import StepFailed
from .strategies import Strategy, register


@register("plain")
class Plain(Strategy):
    def __init__(self, diagram, exp, record, coupling):
        super().__init__(diagram, exp, record, coupling)
        index = {n: i for i, n in enumerate(self.names)}
        blocks = self.blocks
        gathers: list[list[tuple[int, int, int]]] = [[] for _ in self.names]
        for c in diagram.connections:
            dst, src = index[c.dst], index[c.src]
            gathers[dst].append((blocks[dst].input_index(c.dst_port), src, blocks[src].output_index(c.src_port)))
        self.gathers = [sorted(g) for g in gathers]
        self.constants = [[(b.input_index(k), v) for k, v in diagram.nodes[n].constant_inputs.items()]
                          for n, b in zip(self.names, blocks)]
        self.feedthrough = [any(deps for deps in b.feedthrough().values()) for b in blocks]
        ns = {"StepFailed": StepFailed}
        for i, b in enumerate(blocks):
            ns[f"u{i}"], ns[f"y{i}"] = b.u, b.y
            ns[f"step{i}"], ns[f"out{i}"] = b.do_step, b.compute_outputs
        self.source = generate(self, exp.master, self.record)
        exec(compile(self.source, f"<master:{diagram.path.name}>", "exec"), ns)  # noqa: S102 - our own code
        self._run = ns["run"]

    def initialize(self, t0: float) -> None:
        for i, b in enumerate(self.blocks):
            for ii, v in self.constants[i]:
                b.u[ii] = v
        for i, b in enumerate(self.blocks):
            for ii, s, oi in self.gathers[i]:
                b.u[ii] = self.blocks[s].y[oi]
            b.initialize(t0)
        for i, b in enumerate(self.blocks):
            for ii, s, oi in self.gathers[i]:
                b.u[ii] = self.blocks[s].y[oi]
            b.compute_outputs(t0)

    def advance(self, k, kend, rec):
        return self._run(k, kend, self.exp.record_every, self.exp.start, self.exp.step, rec)


def generate(plan: Plain, master: str, record: list[str]) -> str:
    """The source of ``run(k, kend, every, t0, h, rec) -> (k, non-finite?)``."""
    def gather(i):
        return [f"            u{i}[{ii}] = y{s}[{oi}]" for ii, s, oi in plan.gathers[i]]

    n = len(plan.blocks)
    body: list[str] = []
    if master == "gauss-seidel":
        for i in range(n):
            body += gather(i)
            body.append(f"            step{i}(t, h)")
    else:
        for i in range(n):
            body += gather(i)
        for i in range(n):
            body.append(f"            step{i}(t, h)")
        body.append("            th = t + h")
        for i in range(n):
            if plan.feedthrough[i]:
                body += gather(i)
                body.append(f"            out{i}(th)")
    outs = []
    for i, b in enumerate(plan.blocks):
        if type(b.y) is list and len(b.y) == len(b.outputs) and b.outputs:
            outs.append(f"sum(y{i})")      # the same test, one C call for the block's outputs
        else:
            outs += [f"y{i}[{j}]" for j in range(len(b.outputs))]
    row = ", ".join(["t0 + k * h"] + [signals.expression(plan.names, plan.blocks, s) for s in record])
    # the blocks' lists and methods as arguments with defaults: locals of run (LOAD_FAST),
    # not globals of its namespace (a dictionary look-up each), 7-10 % of a step
    bound = ", ".join([f"{v}{i}={v}{i}" for i in range(n) for v in ("u", "y", "step", "out")] + ["sum=sum"])
    lines = [f"def run(k, kend, every, t0, h, rec, {bound}):",
             "    try:",
             "        while k < kend:",
             "            t = t0 + k * h"]
    lines += body or ["            pass"]
    lines.append("            k += 1")
    lines += finite_test(outs, "            ", "                return k, True")
    lines.append("            if k % every == 0:")
    lines.append(f"                rec(({row},))")
    lines.append("    except Exception as exc:")
    lines.append("        raise StepFailed(k, exc) from exc")
    lines.append("    return k, False")
    return "\n".join(lines)


def finite_test(terms: list[str], indent: str, then: str, chunk: int = 200) -> list[str]:
    """Lines that run `then` when any term is NaN or infinite: s - s is 0 for every finite sum
    and NaN otherwise. Sums of at most `chunk` terms per line, so that any number of outputs
    compiles (one long expression overflows the parser's recursion)."""
    if not terms:
        return []
    lines = []
    for i in range(0, len(terms), chunk):
        lines.append(f"{indent}s {'=' if i == 0 else '+='} " + " + ".join(terms[i:i + chunk]))
    return lines + [f"{indent}if s - s != 0.0:", then]
