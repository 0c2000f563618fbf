"""Model exchange integration (fmus/fmu_me.py with fmus/fmu_cvode.py) on an instance written
here in Python: the FMI calls the integrator makes, over a stiff linear ODE with a known
solution, so the default method (CVode) and the fixed-step warning are checked against the
exact answer, with no binary involved.

ODE: x' = -k (x - cos t), x(0) = 0, k = 1e6 (stiff: rk4 is stable only for dt < 2.8/k).
Exact: x(t) = k/(k²+1) (k cos t + sin t - k e^{-k t}).
"""

from __future__ import annotations

import ctypes
import math
import warnings

import pytest

pytest.importorskip("fmpy")

from crawlerfeed.fmus.fmu_api import EventInfo  # noqa: E402
from crawlerfeed.fmus.fmu_me import IntegrationWarning, MEOptions, ModelExchange  # noqa: E402

K = 1e6


class StiffInstance:
    """The calls of an FMI 3 model-exchange instance, for x' = -K (x - cos t)."""

    TYPES = {"Float64": ctypes.c_double}
    major = 3

    def __init__(self):
        self.t, self.x, self.f_calls = 0.0, 0.0, 0

    def set_time(self, t):
        self.t = float(t)

    def set_continuous_states(self, x, n):
        self.x = x[0]

    def get_continuous_states(self, x, n):
        x[0] = self.x

    def get_derivatives(self, dx, n):
        self.f_calls += 1
        dx[0] = -K * (self.x - math.cos(self.t))

    def get_nominals(self, x, n):
        x[0] = 1.0

    def get_event_indicators(self, z, n):
        pass

    def update_discrete_states(self):
        return EventInfo(False, False, False, None)

    def enter_continuous_time_mode(self):
        pass

    def enter_event_mode(self):
        pass

    def completed_integrator_step(self, noset=True):
        return False, False


def exact(t):
    return K / (K * K + 1) * (K * math.cos(t) + math.sin(t) - K * math.exp(-K * t))


def _run(options, h=0.05, n=40):
    inst = StiffInstance()
    me = ModelExchange(inst, 1, 0, options, "test node")
    me.start(0.0)
    worst = 0.0
    for i in range(n):
        assert me.advance(i * h, (i + 1) * h, h) is None
        worst = max(worst, abs(me.x[0] - exact((i + 1) * h)))
    return worst, inst.f_calls


def test_cvode_is_the_default_and_integrates_a_stiff_ode_to_its_tolerance():
    opt = MEOptions()
    assert opt.method == "cvode" and opt.tolerance == 1e-10
    err, calls = _run(opt)
    # the error control holds each step to 1e-10 (|x| + 1); BDF's global error on this
    # contracting ODE stays of that order (measured 4e-11 over 2 s)
    assert err < 1e-9
    # stiff solver: no step limit from K (rk4 would need > 2 s * K / 2.8 = 7e5 steps)
    assert calls < 20000


def test_a_looser_tolerance_is_less_accurate_and_cheaper():
    tight, n_tight = _run(MEOptions(tolerance=1e-10))
    loose, n_loose = _run(MEOptions(tolerance=1e-5))
    assert loose > tight and n_loose < n_tight
    assert loose < 1e-4


def test_fixed_step_rk4_above_its_tolerance_warns_once():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # 0.05 s / 10e3 sub-steps = 5e-6 s > 2.8 / K: unstable, the estimate is huge
        _run(MEOptions(method="rk4", substeps=10000, tolerance=1e-8), h=0.05, n=2)
    mine = [w for w in caught if issubclass(w.category, IntegrationWarning)]
    assert len(mine) == 1
    assert "local error estimate" in str(mine[0].message) and "test node" in str(mine[0].message)


def test_rk4_within_its_tolerance_does_not_warn():
    class Slow(StiffInstance):
        def get_derivatives(self, dx, n):
            dx[0] = -(self.x - math.cos(self.t))

    inst = Slow()
    me = ModelExchange(inst, 1, 0, MEOptions(method="rk4", substeps=10, tolerance=1e-6), "slow")
    me.start(0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IntegrationWarning)
        for i in range(20):
            me.advance(i * 0.05, (i + 1) * 0.05, 0.05)


class Slow(StiffInstance):
    """x' = -(x - cos t): smooth, so that CVode at 1e-10 takes steps longer than 0.02 s."""

    def get_derivatives(self, dx, n):
        self.f_calls += 1
        self.times.append(self.t)
        dx[0] = -(self.x - math.cos(self.t))

    times: list


def _longest_gap(options, span=None, h=0.5, n=4):
    """The longest stretch of time CVode passed over without evaluating f (an upper bound of
    none of its steps, a lower bound of its longest)."""
    inst = Slow()
    inst.times = []
    me = ModelExchange(inst, 1, 0, options, "slow", span=span)
    me.start(0.0)
    for i in range(n):
        me.advance(i * h, (i + 1) * h, h)
    ts = sorted(set(inst.times))
    return max(b - a for a, b in zip(ts, ts[1:]))


def test_cvode_steps_are_bounded_by_a_fiftieth_of_the_run_or_me_max_step():
    # unbounded, CVode at 1e-10 on this slow ODE steps over more than 0.02 s at a time
    assert _longest_gap(MEOptions()) > 0.02
    # the run's span (0.5 s) bounds every step by 0.01 s (fmpy's bound); me_max_step overrides it
    assert _longest_gap(MEOptions(), span=0.5) <= 0.01 * (1 + 1e-12)
    assert _longest_gap(MEOptions(max_step=0.002), span=0.5) <= 0.002 * (1 + 1e-12)
