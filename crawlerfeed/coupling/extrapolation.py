"""Polynomial extrapolation (and interpolation) of coupled signals over a step.

A block holds each input constant over its step (FMI 2 without input derivatives), so the
master gives it the mean over the step [a, b] of the polynomial p through the source's last
values y_j at times s_j (in base steps):

    u_held = 1/(b - a) * integral_a^b p(s) ds = sum_j w_j y_j

With the source not yet stepped (Jacobi, or a Gauss-Seidel feedback), s_j = 0, -1, -2 and the
weights are those of Adams-Bashforth: order 0 (y0), order 1 (3 y0 - y1)/2, order 2
(23 y0 - 16 y1 + 5 y2)/12. A source already stepped (Gauss-Seidel forward) has s_0 = 1, and
order 1 gives the trapezoid (y0 + y1)/2, order 2 Adams-Moulton (5 y0 + 8 y1 - y2)/12. With a
step held by the block, the state error of linear extrapolation is second order in h (the
mean is exact for linear signals; the shape within the step is not); order 2 improves the
constant, not the order. ``point`` (a = b) gives the polynomial's value at one time, used to
refresh direct-feedthrough outputs at the step end.
"""

from __future__ import annotations

from functools import lru_cache


def basis(nodes: tuple[float, ...], j: int, x: float) -> float:
    """The Lagrange basis polynomial of node j at x: prod_{i != j} (x - s_i) / (s_j - s_i),
    in the order of the nodes (the C engine's cf_explicit.c evaluates it the same way)."""
    v = 1.0
    for i, si in enumerate(nodes):
        if i != j:
            v *= (x - si) / (nodes[j] - si)
    return v


@lru_cache(maxsize=4096)
def weights(nodes: tuple[float, ...], a: float, b: float) -> tuple[float, ...]:
    """w_j with sum w_j y_j = mean over [a, b] (value at a when a == b) of the polynomial
    interpolating (nodes_j, y_j), at most 3 nodes (degree <= 2).

    The mean of a basis polynomial of degree <= 3 over [a, b] is Simpson's rule, exactly:
    (L(a) + 4 L((a + b) / 2) + L(b)) / 6; a closed form with one order of operations, so that
    the compiled engine's explicit coupling (fmus/c/cf_explicit.c) gets the same weights to
    the bit."""
    if len(nodes) > 3:
        raise ValueError(f"extrapolation through {len(nodes)} values: at most 3 (order 2)")
    if b == a:
        return tuple(basis(nodes, j, a) for j in range(len(nodes)))
    m = 0.5 * (a + b)
    return tuple((basis(nodes, j, a) + 4.0 * basis(nodes, j, m) + basis(nodes, j, b)) / 6.0
                 for j in range(len(nodes)))


class History:
    """Each node's last published outputs, newest first: [(time in base steps, outputs)]."""

    __slots__ = ("entries", "depth")

    def __init__(self, n_nodes: int, depth: int):
        self.depth = depth
        self.entries: list[list[tuple[int, list[float]]]] = [[] for _ in range(n_nodes)]

    def push(self, i: int, time: int, y) -> None:
        e = self.entries[i]
        e.insert(0, (time, list(y)))
        del e[self.depth:]

    def replace_latest(self, i: int, y) -> None:
        e = self.entries[i]
        e[0] = (e[0][0], list(y))

    def snapshot(self):
        return [list(e) for e in self.entries]

    def restore(self, snap) -> None:
        self.entries = [list(e) for e in snap]

    def mean(self, i: int, port: int, order: int, a: float, b: float) -> float:
        """Mean over [a, b] of node i's output `port`, polynomial of `order` (fewer values at the start)."""
        pts = self.entries[i][:order + 1]
        w = weights(tuple(float(T - a) for T, _ in pts), 0.0, float(b - a))   # offsets: cached
        return sum(wj * y[port] for wj, (_, y) in zip(w, pts))
