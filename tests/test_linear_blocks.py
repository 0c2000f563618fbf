"""Linear blocks (integrator, state_space, transfer_function) against scipy and analytic truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from crawlerfeed.block import BlockError
from crawlerfeed.blocks.linear import Integrator, StateSpace, TransferFunction


def run_held(block, u_seq, h, t0=0.0):
    """Co-simulation loop: set u_k, refresh feedthrough, read y_k, step with u_k held.

    Returns y_k = y(t_k) with u_k applied, which is what scipy's dlsim/lsim(ZOH) report."""
    block.initialize(t0)
    ys = np.empty((len(u_seq), len(block.y)))
    for k, uk in enumerate(u_seq):
        block.u[:] = np.atleast_1d(uk).tolist()
        block.compute_outputs(t0 + k * h)
        ys[k] = block.y
        block.do_step(t0 + k * h, h)
    return ys


def rel_err(y, yref):
    return float(np.max(np.abs(np.asarray(y) - np.asarray(yref))) / np.max(np.abs(yref)))


# ---------------------------------------------------------------------------------------------
# transfer_function vs scipy.signal: both are exact for a piecewise-constant input, so they
# agree to rounding; 1e-10 relative leaves room for the different order of floating operations
# over a few thousand steps.
RNG = np.random.default_rng(1234)
U_RANDOM = RNG.uniform(-1.0, 1.0, 3000)
H = 1.0e-3

WN, ZETA = 2 * math.pi * 20.0, 0.3
TF_CASES = {
    "lowpass2": ([WN ** 2], [1.0, 2 * ZETA * WN, WN ** 2]),            # n = 2, no feedthrough
    "leadlag1": ([0.05, 1.0], [0.01, 1.0]),                           # n = 1, D = 5
    "leadlag2": ([1.0, 30.0, 200.0], [1.0, 3.0, 2.0 + 0.5]),           # n = 2 with D = 1
    "order3": ([2.0, 1.0], [1.0, 6.0, 11.0, 6.0]),                    # n = 3: numpy path
    "order3ft": ([0.5, 1.0, 2.0, 3.0], [1.0, 6.0, 11.0, 6.0]),        # n = 3 with feedthrough
}


@pytest.mark.parametrize("case", sorted(TF_CASES))
def test_transfer_function_matches_scipy_dlsim(case):
    num, den = TF_CASES[case]
    blk = TransferFunction("tf", {"num": num, "den": den})
    y = run_held(blk, U_RANDOM, H)[:, 0]
    # scipy's own realisation and ZOH discretisation, in state-space form (the discrete
    # polynomial form loses digits: its coefficients are badly conditioned at small h)
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete(signal.tf2ss(num, den), H, method="zoh")
    _, yref, _ = signal.dlsim((Ad, Bd, Cd, Dd, H), U_RANDOM)
    assert rel_err(y, yref[:, 0]) < 1e-10
    # and against the continuous simulation with a ZOH input (lsim, interp=False)
    t = np.arange(len(U_RANDOM)) * H
    _, ylsim, _ = signal.lsim((num, den), U_RANDOM, t, interp=False)
    assert rel_err(y, ylsim) < 1e-10


def test_transfer_function_feedthrough_declared():
    assert TransferFunction("a", {"num": [1.0], "den": [1.0, 1.0]}).feedthrough() == {"y": ()}
    assert TransferFunction("b", {"num": [2.0, 1.0], "den": [1.0, 1.0]}).feedthrough() == {"y": ("u",)}
    # leading zeros in num do not count as degree
    assert TransferFunction("c", {"num": [0.0, 1.0], "den": [1.0, 1.0]}).feedthrough() == {"y": ()}


def test_transfer_function_lowpass_step_is_analytic():
    # y(t) = 1 - exp(-z wn t) (cos wd t + z/sqrt(1-z^2) sin wd t); exact at every step for a
    # held unit step, so only rounding remains (1e-12 absolute on a unit response).
    wn, z = 2 * math.pi * 5.0, 0.2
    blk = TransferFunction("lp", {"num": [wn * wn], "den": [1.0, 2 * z * wn, wn * wn]})
    h, N = 2e-3, 500
    blk.initialize(0.0)
    blk.u[0] = 1.0
    wd = wn * math.sqrt(1 - z * z)
    err = 0.0
    for k in range(N):
        blk.do_step(k * h, h)
        t = (k + 1) * h
        yan = 1 - math.exp(-z * wn * t) * (math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))
        err = max(err, abs(blk.y[0] - yan))
    assert err < 1e-12
    assert type(blk.y[0]) is float


def test_transfer_function_static_gain_and_errors():
    g = TransferFunction("g", {"num": [3.0], "den": [2.0]})
    g.initialize(0.0)
    g.u[0] = 4.0
    g.do_step(0.0, 0.1)
    assert g.y[0] == pytest.approx(6.0, abs=0, rel=1e-15)
    with pytest.raises(BlockError, match="improper"):
        TransferFunction("bad", {"num": [1.0, 0.0, 0.0], "den": [1.0, 1.0]})
    with pytest.raises(BlockError, match="den must not be zero"):
        TransferFunction("bad", {"num": [1.0], "den": [0.0, 0.0]})


# ---------------------------------------------------------------------------------------------
def test_state_space_siso2_step_vs_analytic():
    # dx/dt = [[-a, w], [-w, -a]] x + [1, 0]^T u: e^{At} = e^{-at} R(wt), so with x0 and a held
    # unit step x(t) = e^{At} x0 + A^{-1}(e^{At} - I) B. Exact scheme -> rounding only (1e-12).
    a, w = 1.5, 4.0
    A = np.array([[-a, w], [-w, -a]])
    B = np.array([[1.0], [0.0]])
    x0 = np.array([0.3, -0.2])
    blk = StateSpace("ss", {"A": A.tolist(), "B": [1.0, 0.0], "C": [[1.0, 0.0]], "x0": x0.tolist()})
    assert [v.name for v in blk.inputs] == ["u1"] and [v.name for v in blk.outputs] == ["y1"]
    assert blk.feedthrough() == {"y1": ()}
    blk.initialize(0.0)
    assert blk.y[0] == pytest.approx(0.3, abs=1e-15)
    blk.u[0] = 1.0
    Ainv = np.linalg.inv(A)
    t, err = 0.0, 0.0
    for h in [1e-3] * 300 + [5e-3] * 100:        # h changes: Φ must be recomputed
        blk.do_step(t, h)
        t += h
        E = math.exp(-a * t) * np.array([[math.cos(w * t), math.sin(w * t)], [-math.sin(w * t), math.cos(w * t)]])
        x = E @ x0 + Ainv @ (E - np.eye(2)) @ B[:, 0]
        err = max(err, abs(blk.y[0] - x[0]))
    assert err < 1e-12


def test_state_space_mimo_numpy_path_vs_analytic():
    # Diagonal A: x_i(t) = e^{l_i t} x0_i + (B u)_i (e^{l_i t} - 1) / l_i; y = C x + D u.
    lam = np.array([-1.0, -2.0, -5.0])
    B = np.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]])
    C = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    D = np.array([[0.0, 0.0], [0.7, 0.0]])
    x0 = np.array([1.0, 0.0, -1.0])
    blk = StateSpace("ss", {"A": np.diag(lam).tolist(), "B": B.tolist(), "C": C.tolist(),
                            "D": D.tolist(), "x0": x0.tolist()})
    assert blk.feedthrough() == {"y1": (), "y2": ("u1",)}
    u = np.array([2.0, -1.0])
    blk.initialize(0.0)
    blk.u[:] = u.tolist()
    h, err = 0.01, 0.0
    for k in range(200):
        blk.do_step(k * h, h)
        t = (k + 1) * h
        x = np.exp(lam * t) * x0 + (B @ u) * (np.exp(lam * t) - 1) / lam
        err = max(err, float(np.max(np.abs(np.array(blk.y) - (C @ x + D @ u)))))
    assert err < 1e-12
    assert all(type(v) is float for v in blk.y)


def test_state_space_static_gain_and_dimension_errors():
    g = StateSpace("g", {"A": [], "B": [], "C": [], "D": [[1.0, 2.0]]})
    assert [v.name for v in g.inputs] == ["u1", "u2"] and g.feedthrough() == {"y1": ("u1", "u2")}
    g.initialize(0.0)
    g.u[:] = [3.0, 4.0]
    g.do_step(0.0, 0.1)
    assert g.y == [11.0]
    with pytest.raises(BlockError, match="A must be square"):
        StateSpace("e", {"A": [[1.0, 2.0]], "B": [1.0], "C": [1.0]})
    with pytest.raises(BlockError, match="B must have 2 rows"):
        StateSpace("e", {"A": [[0.0, 1.0], [0.0, 0.0]], "B": [[1.0, 0.0, 0.0]], "C": [[1.0, 0.0]]})
    with pytest.raises(BlockError, match="D must be 1x1"):
        StateSpace("e", {"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[1.0, 1.0]]})
    with pytest.raises(BlockError, match="x0 must have 1 entries"):
        StateSpace("e", {"A": [[-1.0]], "B": [[1.0]], "C": [[1.0]], "x0": [1.0, 2.0]})
    with pytest.raises(BlockError, match="parameter 'A'"):
        StateSpace("e", {"A": [[1.0], [1.0, 2.0]], "B": [1.0], "C": [1.0]})


@pytest.mark.parametrize("n", [2, 3])
def test_state_space_continuous_form_matches_do_step(n):
    # solve_ivp (rtol 1e-11) on continuous() vs the exact discrete step, held input: they must
    # agree to the ODE solver's tolerance (1e-8 absolute on O(1) signals).
    rng = np.random.default_rng(n)
    M = rng.normal(size=(n, n))
    A = M - (np.max(np.real(np.linalg.eigvals(M))) + 1.0) * np.eye(n)   # stable
    B, C, D = rng.normal(size=(n, 1)), rng.normal(size=(1, n)), np.array([[0.3]])
    x0 = rng.normal(size=n)
    blk = StateSpace("ss", {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist(), "x0": x0.tolist()})
    cont = blk.continuous()
    u = np.array([0.8])
    T, h = 2.0, 0.01
    sol = solve_ivp(lambda t, x: cont.f(t, x, u), (0.0, T), cont.x0, method="DOP853", rtol=1e-11, atol=1e-13)
    blk.initialize(0.0)
    blk.u[0] = 0.8
    for k in range(int(round(T / h))):
        blk.do_step(k * h, h)
    assert np.allclose(np.array(blk.x, dtype=float), sol.y[:, -1], rtol=0, atol=1e-8)
    assert blk.y[0] == pytest.approx(cont.g(T, sol.y[:, -1], u)[0], abs=1e-8)


def test_state_space_get_set_state_round_trip():
    for params in ({"A": [[0.0, 1.0], [-4.0, -0.4]], "B": [0.0, 1.0], "C": [[1.0, 0.0]]},
                   {"A": np.diag([-1.0, -2.0, -3.0]).tolist(), "B": [1.0, 1.0, 1.0], "C": [[1.0, 1.0, 1.0]]}):
        blk = StateSpace("ss", params)
        blk.initialize(0.0)
        blk.u[0] = 1.0
        for k in range(10):
            blk.do_step(k * 0.01, 0.01)
        s = blk.get_state()
        first = []
        for k in range(10, 20):
            blk.do_step(k * 0.01, 0.01)
            first.append(blk.y[0])
        blk.u[0] = -5.0          # disturb, then roll back (u is part of the state)
        blk.do_step(0.2, 0.01)
        blk.set_state(s)
        again = []
        for k in range(10, 20):
            blk.do_step(k * 0.01, 0.01)
            again.append(blk.y[0])
        assert again == first


# ---------------------------------------------------------------------------------------------
def test_integrator_exact_for_held_input():
    blk = Integrator("i", {"x0": 1.0})
    blk.initialize(0.0)
    assert blk.y == [1.0]
    h, t, expect = 0.01, 0.0, 1.0
    for k in range(100):
        u = math.sin(k)               # a different held value each step
        blk.u[0] = u
        blk.do_step(t, h)
        t += h
        expect += u * h
    assert blk.y[0] == pytest.approx(expect, abs=1e-13)
    cont = blk.continuous()
    assert list(cont.x0) == [1.0] and cont.f(0.0, cont.x0, np.array([2.5]))[0] == 2.5
    s = blk.get_state()
    blk.do_step(t, h)
    blk.set_state(s)
    assert blk.y[0] == pytest.approx(expect, abs=1e-13) and blk.x == s["x"]
