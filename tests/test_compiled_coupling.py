"""The explicit coupling in the compiled engine (fmus/c/cf_explicit.c) against the Python
explicit strategy (crawlerfeed/coupling/explicit.py) and against the analytic two-mass
oscillator: the same bits on small diagrams (one closed form of the extrapolation weights,
the same order of operations, -ffp-contract=off), to rounding where a node's step tables are
a matrix exponential (numpy's BLAS against the C loop, as tests/test_compiled_engine.py), the
observed order, and the couplings it refuses."""

import math

import numpy as np
import pytest

from crawlerfeed.diagram import load_diagram, load_spec
from crawlerfeed.errors import UserError
from crawlerfeed.run import SimulationError, engine_problem, simulate
from test_master import D0, TWO_MASSES, analytic

pytestmark = pytest.mark.skipif(engine_problem("compiled") is not None, reason="no C compiler")

RIG = "tests/data/stick_slip.yaml"
MASTERS = ["gauss-seidel", "jacobi"]
BOND = "\nbonds:\n  left: {effort: spring.F -> m1.F, flow: m1.v -> spring.v1}\n"


def _both(model, **kw):
    py, c = simulate(model, engine="python", **kw), simulate(model, engine="compiled", **kw)
    assert py.meta["strategy"] == c.meta["strategy"] == "explicit" and c.meta["engine"] == "compiled"
    assert c.names == py.names
    return py, c


def _same(py, c):
    np.testing.assert_array_equal(c.time, py.time)
    for s in py.names:
        np.testing.assert_array_equal(c[s], py[s], err_msg=s)


def _file(tmp_path, text, name="d.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("master", MASTERS)
@pytest.mark.parametrize("order", [1, 2])
def test_stick_slip_rig_is_the_python_strategy_bit_for_bit(master, order):
    # 1 s of the LuGre rig (sticking and the first slip), every input extrapolated; recorded
    # inputs are the values held over the last step (or refreshed at its end) in both
    spec = load_spec(RIG, experiment={"stop": 1.0, "master": master})
    _same(*_both(spec, coupling={"extrapolation": order}, record=["body.v", "body.F", "net.in2", "spring.x1"]))


@pytest.mark.parametrize("master", MASTERS)
def test_per_connection_orders_are_the_python_strategy_bit_for_bit(tmp_path, master):
    # every order at once: order 2 by default, m1.F held (0), reaction.u linear (1)
    d = _file(tmp_path, TWO_MASSES.replace("stop: 1 s", "stop: 0.3 s"))
    _same(*_both(load_spec(d), master=master, coupling={"extrapolation": 2, "inputs": {"m1.F": 0, "reaction.u": 1}}))


@pytest.mark.parametrize("master", MASTERS)
@pytest.mark.parametrize("transition", ["hold", "extrapolate"])
def test_node_rates_are_the_python_strategy_bit_for_bit(tmp_path, master, transition):
    # the reaction gain (direct feedthrough, refreshed) every 2 base steps, m1 every 3: the
    # common period 6, the histories' times of three rates, hold (order 0 across rates) and
    # extrapolate across them
    text = (TWO_MASSES.replace("stop: 1 s", "stop: 0.3 s").replace("reaction: {type: gain,", "reaction: {type: gain, step: 2,")
            .replace("m1: {type: mass,", "m1: {type: mass, step: 3,"))
    py, c = _both(load_spec(_file(tmp_path, text)), master=master,
                  coupling={"extrapolation": 2, "rate_transition": transition})
    _same(py, c)
    one_rate = load_spec(_file(tmp_path, TWO_MASSES.replace("stop: 1 s", "stop: 0.3 s"), "one.yaml"))
    assert not np.array_equal(c["m1.x"], simulate(one_rate, engine="compiled", master=master,
                                                  coupling={"extrapolation": 2})["m1.x"])


@pytest.mark.parametrize("master", MASTERS)
def test_a_slow_node_with_step_tables_agrees_to_rounding(tmp_path, master):
    # a transfer function (ZOH tables from the matrix exponential) stepping every 4 base
    # steps over 4 h, fed by extrapolation: packed with the tables of its own step; to
    # rounding (the matvec's summation order against numpy's), measured <= 1e-16
    text = ("experiment: {stop: 0.2 s, step: 1e-3 s, output_interval: 1e-3 s}\nnodes:\n"
            "  src: {type: sine, parameters: {amplitude: 1, frequency: 3 Hz}}\n"
            "  tf: {type: transfer_function, step: 4, parameters: {num: [1.0], den: [0.01, 0.3, 1.0]}}\n"
            "connections: [src.y -> tf.u]\nrecord: [tf.y]\n")
    py, c = _both(load_spec(_file(tmp_path, text)), master=master,
                  coupling={"extrapolation": 2, "rate_transition": "extrapolate"})
    assert np.max(np.abs(c["tf.y"] - py["tf.y"])) <= 1e-12 * np.max(np.abs(py["tf.y"]))


@pytest.mark.parametrize("master", MASTERS)
def test_order_two_converges_at_second_order_against_the_analytic_oscillator(tmp_path, master):
    # the free two-mass oscillator (analytic solution, test_master.analytic) in C: order 2 is
    # second order (measured 2.00), order 0 first order; the Python strategy's errors are
    # the same numbers (tests/test_coupling.py: 4.0x below order 1)
    path = _file(tmp_path, TWO_MASSES)

    def error(h, order):
        res = simulate(load_spec(path), engine="compiled", step=h, master=master, coupling={"extrapolation": order})
        x1, x2 = analytic(res.time)
        return max(np.max(np.abs(res["m1.x"] - x1)), np.max(np.abs(res["m2.x"] - x2))) / D0

    for order, (lo, hi) in ((2, (1.9, 2.1)), (0, (0.9, 1.15))):
        errors = [error(h, order) for h in (1e-3, 5e-4, 2.5e-4, 1.25e-4)]
        orders = [math.log2(errors[i] / errors[i + 1]) for i in range(3)]
        assert all(lo < o < hi for o in orders), (order, errors, orders)
    assert errors[-1] > 100 * error(1.25e-4, 2)


def test_non_finite_stops_at_the_step_with_the_python_rows(tmp_path):
    # y' = 2000 y, the loop's input extrapolated: the C strategy stops at the same step,
    # names the same signal and keeps the same rows as the Python one
    text = ("experiment: {stop: 1 s, step: 1e-3 s, output_interval: 4e-3 s, coupling: {extrapolation: 1}}\n"
            "nodes:\n  x: {type: integrator, parameters: {x0: 1}}\n  k: {type: gain, parameters: {k: 2000}}\n"
            "connections: [x.y -> k.u, k.y -> x.u]\nrecord: [x.y]\n")
    runs = {}
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as info:
            simulate(load_spec(_file(tmp_path, text)), engine=engine)
        runs[engine] = info.value
    c, py = runs["compiled"], runs["python"]
    assert str(c) == str(py) and "non-finite value" in str(c) and c.result.meta["status"] == "non-finite"
    assert c.result.meta["steps"] == py.result.meta["steps"]
    _same(py.result, c.result)


def test_bonds_iterative_and_step_control_are_refused_with_what_to_do(tmp_path):
    # what the C strategy does not do stays on the python engine, as before, with a message
    path = _file(tmp_path, TWO_MASSES + BOND)
    with pytest.raises(UserError, match=r"engine compiled: power bonds \(left\) record their energy columns on "
                                        r"the python engine only; use the python engine"):
        simulate(load_diagram(path), engine="compiled", coupling={"extrapolation": 2})
    res = simulate(load_diagram(path), engine="python", coupling={"extrapolation": 2})
    assert "bonds.left.residual" in res.names and res.meta["engine"] == "python"
    plain = _file(tmp_path, TWO_MASSES, "plain.yaml")
    with pytest.raises(UserError, match="not coupling 'iterative'; use the python engine"):
        simulate(load_diagram(plain), engine="compiled", coupling={"algorithm": "iterative"})
    with pytest.raises(UserError, match="not step control 'error'; use the python engine"):
        simulate(load_diagram(plain), engine="compiled", coupling={"step_control": "error"})


def test_a_node_without_a_c_form_is_refused_by_name(monkeypatch):
    # the plain coupling steps such nodes beside compiled parts; the explicit one runs whole
    # in C or not at all (here: the friction node's C form taken away)
    from crawlerfeed.fmus import compiled_explicit as ce

    real = ce.native_node
    monkeypatch.setattr(ce, "native_node", lambda node, step: None if node.name == "friction" else real(node, step))
    with pytest.raises(UserError, match="node 'friction' is type 'lugre', without a C model here; use the python"):
        simulate(load_spec(RIG, experiment={"stop": 0.01}), engine="compiled", coupling={"extrapolation": 1})


def test_a_change_to_an_included_c_file_rebuilds_the_engine_object(tmp_path):
    # cf_engine.c includes cf_core.c and cf_explicit.c: the object cache's key must see them
    # (it saw the headers only, and reused a stale engine after cf_explicit.c changed)
    import shutil

    from crawlerfeed.fmus.build import _object_key
    from crawlerfeed.fmus.c_models import C_DIR
    from crawlerfeed.fmus.compiled_engine import ENGINE_FILES

    src = tmp_path / "src"
    src.mkdir()
    for f in ENGINE_FILES:
        shutil.copyfile(C_DIR / f, src / f)
    before = _object_key("cc", src, "cf_engine.c")
    for f in ("cf_explicit.c", "cf_core.c"):
        (src / f).write_text((src / f).read_text() + "\n/* changed */\n")
        after = _object_key("cc", src, "cf_engine.c")
        assert after != before, f
        before = after
