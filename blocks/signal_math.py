"""Static signal maths: gain, sum, product, saturation, dead zone.

All are pure direct feedthrough without state: the output is computed from the inputs in
``compute_outputs(t)``; ``do_step`` does the same computation (the inputs are held over the
step, so y at t+h equals y at t). Units follow the signals.
"""

from __future__ import annotations

import math

import numpy as np

from crawlerfeed.block import Block, BlockError, Continuous, inp, out, param, real_parameter

_EMPTY = np.zeros(0)


_real = real_parameter


def _algebraic(block: Block) -> Continuous:
    """Continuous form of a stateless block: no state, g = the block's output map."""
    probe = type(block)(block.name, block.p)

    def g(t, x, u):
        probe.u[:] = [float(v) for v in u]
        probe.compute_outputs(t)
        return list(probe.y)

    return Continuous(_EMPTY, lambda t, x, u: _EMPTY, g)


class Gain(Block):
    """Gain: y = k * u. Units follow the signal (k carries unit(y)/unit(u))."""

    type_name = "gain"
    description = "y = k u"
    PARAMETERS = (param("k", None, 1.0, "gain"),)
    INPUTS = (inp("u"),)
    OUTPUTS = (out("y", depends_on=("u",)),)

    def setup(self) -> None:
        self._k = _real(self, "k")

    def initialize(self, t0: float) -> None:
        self.y[0] = self._k * self.u[0]

    def compute_outputs(self, t: float) -> None:
        self.y[0] = self._k * self.u[0]

    def do_step(self, t: float, h: float) -> None:
        self.y[0] = self._k * self.u[0]  # same as compute_outputs, inlined for speed

    def continuous(self) -> Continuous:
        k = self._k
        return Continuous(_EMPTY, lambda t, x, u: _EMPTY, lambda t, x, u: (k * u[0],))


class Sum(Block):
    """Sum: out = s_1*in1 + s_2*in2 + ... + s_N*inN with s_i = +1 or -1 from ``signs`` ("+-+")."""

    type_name = "sum"
    description = "signed sum of N inputs"
    PARAMETERS = (param("signs", None, "++", "one '+' or '-' per input, e.g. '+-'", kind="string", tunable=False),)

    def declare_ports(self):
        raw = self.p["signs"]
        signs = raw.replace(" ", "") if isinstance(raw, str) else ""
        if not signs or any(c not in "+-" for c in signs):
            raise BlockError(f"sum '{self.name}': parameter 'signs' must be a string of '+' and '-' such as '+-', got {raw!r}")
        self._signs = [1.0 if c == "+" else -1.0 for c in signs]
        ins = [inp(f"in{i + 1}") for i in range(len(signs))]
        return ins, [out("out", depends_on=tuple(v.name for v in ins))]

    def setup(self) -> None:
        pattern = "".join("+" if s > 0 else "-" for s in self._signs)
        fast = {  # called as (t) and as (t, h)
            "+": self._p, "-": self._m, "++": self._pp, "+-": self._pm, "-+": self._mp}.get(pattern)
        if fast is not None:  # instance attributes: one call, no loop
            self.compute_outputs = fast
            self.do_step = fast

    def initialize(self, t0: float) -> None:
        self.compute_outputs(t0)

    def compute_outputs(self, t: float) -> None:
        u, acc = self.u, 0.0
        for i, s in enumerate(self._signs):
            acc += s * u[i]
        self.y[0] = acc

    def do_step(self, t: float, h: float) -> None:
        self.compute_outputs(t)

    def _p(self, t, h=0.0):
        self.y[0] = self.u[0]

    def _m(self, t, h=0.0):
        self.y[0] = -self.u[0]

    def _pp(self, t, h=0.0):
        u = self.u
        self.y[0] = u[0] + u[1]

    def _pm(self, t, h=0.0):
        u = self.u
        self.y[0] = u[0] - u[1]

    def _mp(self, t, h=0.0):
        u = self.u
        self.y[0] = u[1] - u[0]

    def continuous(self) -> Continuous:
        s = np.array(self._signs)
        return Continuous(_EMPTY, lambda t, x, u: _EMPTY, lambda t, x, u: (float(s @ u),))


class Product(Block):
    """Product: out = in1 * in2 * ... * inN (n inputs)."""

    type_name = "product"
    description = "product of n inputs"
    PARAMETERS = (param("n", "1", 2, "number of inputs", kind="integer", tunable=False),)

    def declare_ports(self):
        n = self.p["n"]
        if isinstance(n, bool) or not isinstance(n, (int, float)) or n != int(n) or n < 1:
            raise BlockError(f"product '{self.name}': parameter 'n' must be a whole number >= 1, got {n!r}")
        ins = [inp(f"in{i + 1}") for i in range(int(n))]
        return ins, [out("out", depends_on=tuple(v.name for v in ins))]

    def initialize(self, t0: float) -> None:
        self.compute_outputs(t0)

    def compute_outputs(self, t: float) -> None:
        acc = 1.0
        for v in self.u:
            acc *= v
        self.y[0] = acc

    def do_step(self, t: float, h: float) -> None:
        self.compute_outputs(t)

    def continuous(self) -> Continuous:
        return _algebraic(self)


class Saturation(Block):
    """Saturation: y = min(max(u, lower), upper); requires lower <= upper."""

    type_name = "saturation"
    description = "limit to [lower, upper]"
    PARAMETERS = (
        param("lower", None, -math.inf, "lower limit"),
        param("upper", None, math.inf, "upper limit"),
    )
    INPUTS = (inp("u"),)
    OUTPUTS = (out("y", depends_on=("u",)),)

    def setup(self) -> None:
        self._lo, self._hi = _real(self, "lower"), _real(self, "upper")
        if self._lo > self._hi:
            raise BlockError(f"saturation '{self.name}': lower ({self._lo:g}) must not exceed upper ({self._hi:g})")

    def initialize(self, t0: float) -> None:
        self.compute_outputs(t0)

    def compute_outputs(self, t: float) -> None:
        v = self.u[0]
        self.y[0] = self._lo if v < self._lo else (self._hi if v > self._hi else v)

    def do_step(self, t: float, h: float) -> None:
        self.compute_outputs(t)

    def continuous(self) -> Continuous:
        return _algebraic(self)


class DeadZone(Block):
    """Dead zone: y = u - upper for u > upper, y = u - lower for u < lower, else 0.

    Requires lower <= upper (usually lower < 0 < upper)."""

    type_name = "dead_zone"
    description = "zero output inside [lower, upper]"
    PARAMETERS = (
        param("lower", None, -0.5, "start of the dead zone"),
        param("upper", None, 0.5, "end of the dead zone"),
    )
    INPUTS = (inp("u"),)
    OUTPUTS = (out("y", depends_on=("u",)),)

    def setup(self) -> None:
        self._lo, self._hi = _real(self, "lower"), _real(self, "upper")
        if self._lo > self._hi:
            raise BlockError(f"dead_zone '{self.name}': lower ({self._lo:g}) must not exceed upper ({self._hi:g})")

    def initialize(self, t0: float) -> None:
        self.compute_outputs(t0)

    def compute_outputs(self, t: float) -> None:
        v = self.u[0]
        self.y[0] = v - self._hi if v > self._hi else (v - self._lo if v < self._lo else 0.0)

    def do_step(self, t: float, h: float) -> None:
        self.compute_outputs(t)

    def continuous(self) -> Continuous:
        return _algebraic(self)
