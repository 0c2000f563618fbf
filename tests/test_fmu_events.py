"""FMU import against strict FMI 3.0 test FMUs (tests/fmus/, built here with the C compiler):
state, time and step events in model exchange and co-simulation, a terminate request,
every numeric variable type as a port, and the call sequence (the FMUs refuse any call made
in the wrong state, so a run that succeeds made only legal calls).

Truths: the bouncing ball in closed form (free fall between impacts, v -> -e v), event times
k T and k X of the ticker, the stair's counter; tolerances are stated at each assertion.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402
from strict_fmus import MODELS, MODELS2, build  # noqa: E402

from crawlerfeed.diagram import load_diagram  # noqa: E402
from crawlerfeed.errors import DiagramError, UserError  # noqa: E402
from crawlerfeed.fmus.build import fmi_headers_dir  # noqa: E402
from crawlerfeed.fmus.fmu_block import FMUBlock  # noqa: E402
from crawlerfeed.fmus.fmu_errors import FMICallError  # noqa: E402
from crawlerfeed.master import simulate  # noqa: E402


@pytest.fixture(scope="module")
def all_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("strict")
    built = {(name, 3): build(name, out, fmi_headers_dir(), 3) for name in MODELS}
    built.update({(name, 2): build(name, out, fmi_headers_dir(), 2) for name in MODELS2})
    return built


@pytest.fixture
def fmus(all_fmus):
    """The FMI 3 test FMUs by name."""
    return {name: path for (name, fmi), path in all_fmus.items() if fmi == 3}


def _diagram(tmp_path, text: str, name="d.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return load_diagram(p)


def test_the_test_fmus_are_valid(all_fmus):
    for (name, fmi), path in all_fmus.items():
        assert validate_fmu(str(path)) == [], (name, fmi)


# ------------------------------------------------------------------ state events


def ball_truth(t, h0=1.0, g=9.81, e=0.7, v_min=0.1):
    """h(t), v(t) of the ball dropped from h0 at rest: free fall between impacts, where
    v -> -e v, at rest once the rebound speed is below v_min (as the FMU's event update)."""
    flights = [(0.0, h0, 0.0)]  # (start time, height, upward speed) of each flight
    t_imp = math.sqrt(2 * h0 / g)
    v_imp = g * t_imp
    while e * v_imp >= v_min:
        flights.append((t_imp, 0.0, e * v_imp))
        v_imp = e * v_imp
        t_imp += 2 * v_imp / g
    h, v = np.zeros_like(t), np.zeros_like(t)
    for i, ti in enumerate(t):
        if ti < t_imp:
            t0, y0, v0 = [f for f in flights if f[0] <= ti][-1]
            dt = ti - t0
            h[i], v[i] = y0 + v0 * dt - g * dt * dt / 2, v0 - g * dt
    return h, v


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("method", ["cvode", "rk4", "dopri5"])
def test_bouncing_ball_bounces_at_located_state_events(all_fmus, tmp_path, method, fmi):
    opt = "me_substeps: 4" if method == "rk4" else "me_tolerance: 1e-10"
    d = _diagram(tmp_path, f"""\
experiment: {{stop: 3 s, step: 10 ms}}
nodes:
  ball: {{fmu: {all_fmus['ball', fmi]}, interface: model_exchange, me_method: {method}, {opt}}}
record: [ball.h, ball.v]
""")
    r = simulate(d)
    assert r.meta["status"] == "ok" and r.meta["steps"] == 300
    h, v = ball_truth(r.time)
    # 11 impacts before the ball comes to rest at t = 2.47 s; h is a quadratic in t between
    # impacts, which both methods integrate exactly up to rounding, so the error comes from
    # the impact times, located by bisection to 1e-12 (1 + t) s: |dh| <= |v| dt ~ 1e-11 m,
    # accumulated over the bounces. Measured: 2e-13 m (rk4), 2e-13 m (dopri5). CVode finds the
    # crossing on its interpolating polynomial, to its tolerance: impact times within ~6e-9 s,
    # so v within g · 6e-9 s (measured 5.5e-8 m/s, h 1e-10 m)
    assert np.max(np.abs(r["ball.h"] - h)) < 1e-9
    assert np.max(np.abs(r["ball.v"] - v)) < (1e-7 if method == "cvode" else 1e-8)
    assert np.min(r["ball.h"]) >= 0.0  # never below the floor (h(3 s) = -43 m without events)
    assert d.nodes["ball"].block.stepping.me.events == 11


@pytest.mark.parametrize("fmi", [2, 3])
def test_bouncing_ball_in_co_simulation_uses_the_fmus_own_events(all_fmus, tmp_path, fmi):
    d = _diagram(tmp_path, f"""\
experiment: {{stop: 3 s, step: 10 ms}}
nodes:
  ball: {{fmu: {all_fmus['ball', fmi]}}}
record: [ball.h, ball.v]
""")
    r = simulate(d)
    h, v = ball_truth(r.time)
    # the FMU's own explicit Euler at 1 ms with step-accurate impacts: O(1e-3) errors in the
    # impact times and heights (measured 0.011 m); the ball bounces and comes to rest
    assert np.max(np.abs(r["ball.h"] - h)) < 0.03 and np.min(r["ball.h"]) > -0.01
    assert r["ball.h"][-1] == pytest.approx(0.0, abs=1e-12)


# ------------------------------------------------------------------ time and step events


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
def test_time_events_are_hit_exactly_and_step_events_taken(all_fmus, tmp_path, interface, fmi):
    d = _diagram(tmp_path, f"""\
experiment: {{stop: 1 s, step: 10 ms}}
nodes:
  tick: {{fmu: {all_fmus['ticker', fmi]}, interface: {interface}, parameters: {{T: 0.25, X: 0.3}}}}
record: [tick.x, tick.t_time, tick.n_time, tick.t_step, tick.n_step]
""")
    r = simulate(d)
    n_time, t_time = r["tick.n_time"], r["tick.t_time"]
    # time events at k T: counted at the communication point they fall on, their time exact
    # (rounding of k * 0.25 only)
    for k, t in enumerate(r.time):
        assert n_time[k] == math.floor(t / 0.25 + 1e-9)
    assert t_time[-1] == pytest.approx(1.0, abs=1e-12) and n_time[-1] == 4
    # step events when x = t passes 0.3, 0.6, 0.9: taken at the end of the integrator step
    # that passes it (rk4 steps of 1 ms; the FMU's own Euler steps of 1 ms in CS)
    assert r["tick.n_step"][-1] == 3
    assert 0.9 - 1e-12 <= r["tick.t_step"][-1] <= 0.9 + 1e-3 + 1e-12
    assert np.max(np.abs(r["tick.x"] - r.time)) < 1e-12


# ------------------------------------------------------------------ terminate request


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
@pytest.mark.parametrize("step, steps, rows", [(0.5, 8, 9), (0.3, 13, 14)])
def test_terminate_request_ends_the_run_cleanly(all_fmus, tmp_path, interface, step, steps, rows, fmi):
    """The stair asks to terminate at t = 4 s. With 0.5 s steps the request comes at the end
    of a step (kept, run ends at 4 s); with 0.3 s steps inside the step from 3.9 s (the run
    ends at 3.9 s, the last completed step)."""
    d = _diagram(tmp_path, f"""\
experiment: {{stop: 9 s, step: {step} s}}
nodes:
  stair: {{fmu: {all_fmus['stair', fmi]}, interface: {interface}}}
record: [stair.counter, stair.y]
""")
    r = simulate(d)
    assert r.meta["status"] == "stopped" and r.meta["steps"] == steps and len(r.time) == rows
    assert r.meta["stop"] == pytest.approx(steps * step)
    assert "stair" in r.meta["reason"] and "terminate the simulation at t = 4 s" in r.meta["reason"]
    np.testing.assert_array_equal(r["stair.counter"], np.minimum(1 + np.floor(r.time + 1e-9), 5))


def test_cli_reports_a_terminate_request_and_exits_0(fmus, tmp_path):
    (tmp_path / "d.yaml").write_text(f"""\
experiment: {{stop: 10 s, step: 0.5 s}}
nodes:
  stair: {{fmu: {fmus['stair']}}}
record: [stair.counter]
""")
    env = dict(os.environ, TMPDIR=str(tmp_path))
    proc = subprocess.run([sys.executable, "-m", "crawlerfeed.cli", "run", "d.yaml", "--json", "--quiet",
                           "--out", "o.csv"], capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "stopped" and summary["steps"] == 8 and summary["stop"] == 4.0
    assert "terminate the simulation at t = 4 s" in proc.stderr and "Traceback" not in proc.stderr
    assert len((tmp_path / "o.csv").read_text().splitlines()) == 1 + 9
    assert not [p for p in tmp_path.iterdir() if p.name.startswith("crawlerfeed-fmu-")]


# ------------------------------------------------------------------ every variable type

FEED = """\
experiment: {{stop: 0.5 s, step: 0.1 s}}
nodes:
  ramp: {{type: ramp, parameters: {{slope: 1.37}}}}
  steps: {{type: step, parameters: {{t_step: 0.25, before: 0, after: 3}}}}
  ft:
    fmu: {fmu}
    interface: {interface}
    parameters: {{k: 3, label: hello}}
    inputs: {{e_in: {enum}}}
connections: [ramp.y -> ft.u, ramp.y -> ft.f_in, ramp.y -> ft.d_in, steps.y -> ft.i_in, steps.y -> ft.b_in]
record: [ramp.y, steps.y, ft.y, ft.f_out, ft.d_out, ft.i_out, ft.b_out, ft.e_out]
"""


@pytest.mark.parametrize("interface", ["model_exchange", "co_simulation"])
def test_every_numeric_type_passes_through_with_its_own_calls(fmus, tmp_path, interface):
    d = _diagram(tmp_path, FEED.format(fmu=fmus["feedthrough"], interface=interface, enum=3))
    ft = d.nodes["ft"].block
    assert [v.name for v in ft.inputs] == ["u", "d_in", "f_in", "i_in", "e_in", "b_in"]
    assert ft.not_ports == {"s_in": pytest.approx(ft.not_ports["s_in"]), "label_out": ft.not_ports["label_out"]}
    assert "String variable" in ft.not_ports["label_out"]
    r = simulate(d)
    u, s = r["ramp.y"], r["steps.y"]
    assert r.meta["status"] == "ok" and np.any(s == 3) and np.any(s == 0)
    np.testing.assert_array_equal(r["ft.y"], 3 * u)                          # Float64, parameter k = 3
    np.testing.assert_array_equal(r["ft.d_out"], u)                          # discrete Float64
    np.testing.assert_array_equal(r["ft.f_out"], u.astype(np.float32))       # Float32: single precision
    assert np.any(r["ft.f_out"] != u)
    np.testing.assert_array_equal(r["ft.i_out"], s)                          # Int32
    np.testing.assert_array_equal(r["ft.b_out"], (s != 0).astype(float))     # Boolean as 1.0/0.0
    np.testing.assert_array_equal(r["ft.e_out"], 3.0)                        # Enumeration (Int64)


def test_string_variables_are_reported_not_dropped(fmus, tmp_path):
    text = FEED.format(fmu=fmus["feedthrough"], interface="co_simulation", enum=1).replace(
        "ramp.y -> ft.u,", "ramp.y -> ft.u, ramp.y -> ft.s_in,")
    with pytest.raises(DiagramError, match=r"node 'ft' \(fmu\) has no input 's_in': 's_in' is a String variable; "
                       r"the diagram's signals are real numbers, so it has no port meaning"):
        _diagram(tmp_path, text)


@pytest.mark.parametrize("bad, words", [
    ("ramp.y -> ft.i_in", r"input 'i_in' \(Int32\) must be a whole number, got 0\.137 at t = 0 s"),
    ("enum", r"input 'e_in' must be one of the enumeration's values \[1, 2, 3\], got 7 at t = 0 s"),
])
def test_a_value_that_does_not_fit_the_type_is_a_clear_error(fmus, tmp_path, bad, words):
    text = FEED.format(fmu=fmus["feedthrough"], interface="co_simulation", enum=7 if bad == "enum" else 1)
    if bad != "enum":
        text = text.replace("steps.y -> ft.i_in", bad)
    d = _diagram(tmp_path, text)
    with pytest.raises(UserError, match=words):
        simulate(d)


# ------------------------------------------------------------------ call sequence


def test_the_strict_fmus_refuse_illegal_calls(fmus):
    """The conformance the tests above rely on: calls in the wrong state are refused."""
    b = FMUBlock("ft", fmus["feedthrough"], options={"interface": "co_simulation"})
    b.initialize(0.0)
    inst = b._inst
    with pytest.raises(FMICallError, match=r"fmi3EnterStepMode failed \(status 3\).*Illegal call sequence"):
        inst._call("fmi3EnterStepMode")  # eventModeUsed = false: already in Step Mode
    with pytest.raises(FMICallError, match=r"Expected currentCommunicationPoint = 0 but was 0\.5"):
        inst.do_step(0.5, 0.1, True)
    b.terminate()
    m = FMUBlock("ft", fmus["feedthrough"], options={"interface": "model_exchange"})
    m.initialize(0.0)
    vr, val = (ctypes.c_uint32 * 1)(200), (ctypes.c_int32 * 1)(1)
    with pytest.raises(FMICallError, match=r"discrete input 200 cannot be set in Continuous-Time Mode"):
        m._inst.set("Int32", vr, 1, val)
    with pytest.raises(FMICallError, match=r"parameter 2 can only be set in Instantiated and Initialization Mode"):
        m._inst.set("Float64", (ctypes.c_uint32 * 1)(2), 1, (ctypes.c_double * 1)(1.0))
    m.terminate()


def test_the_strict_fmi2_fmus_refuse_illegal_calls(all_fmus):
    b = FMUBlock("b", all_fmus["ball", 2], options={"interface": "co_simulation"})
    b.initialize(0.0)
    with pytest.raises(FMICallError, match=r"fmi2EnterEventMode failed \(status 3\).*Illegal call sequence"):
        b._inst._call("fmi2EnterEventMode")  # a co-simulation instance has no Event Mode
    flag = ctypes.c_int()
    with pytest.raises(FMICallError, match=r"fmi2GetBooleanStatus.*Illegal call sequence"):
        b._inst._call("fmi2GetBooleanStatus", 3, ctypes.byref(flag))  # only after fmi2Discard
    with pytest.raises(FMICallError, match=r"Expected currentCommunicationPoint = 0 but was 1"):
        b._inst.do_step(1.0, 0.1, True)
    b.terminate()


# ------------------------------------------------------------------ node options


@pytest.mark.parametrize("keys, words, col", [
    ("interface: model_exchang", r"interface 'model_exchang': expected one of co_simulation, model_exchange, "
     r"scheduled_execution", 16),
    ("me_substeps: 4", r"'me_substeps' applies to model exchange only", 16),
    ("interface: model_exchange, me_substeps: 0", r"me_substeps must be a whole number from 1 to 10000, got 0", 43),
    ("interface: model_exchange, me_substeps: 5", r"me_substeps applies to me_method rk4 \(cvode chooses", 43),
    ("interface: model_exchange, me_method: euler", r"me_method 'euler': expected one of cvode, rk4, dopri5", 43),
    ("interface: model_exchange, me_max_step: 0", r"me_max_step must be a positive time \(e.g. 0.1 s\), got 0", 43),
    ("interface: model_exchange, me_max_step: 2 m", r"me_max_step: ", 43),
    ("interface: model_exchange, me_method: rk4, me_max_step: 1 ms", r"me_max_step applies to me_method cvode", 43),
])
def test_bad_node_options_are_located_errors(fmus, tmp_path, keys, words, col):
    path = tmp_path / "d.yaml"
    path.write_text(f"""\
experiment: {{stop: 1 s, step: 0.1 s}}
nodes:
  b: {{fmu: {fmus['ball']}, {keys}}}
""")
    with pytest.raises(DiagramError, match=words) as exc:
        load_diagram(path)
    assert f"{path}:3:" in str(exc.value)


def test_fmu_options_on_a_native_node_are_refused(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("experiment: {stop: 1 s, step: 0.1 s}\nnodes:\n  g: {type: gain, interface: model_exchange}\n")
    with pytest.raises(DiagramError, match=r"3:19: error: node 'g': 'interface' applies to FMU nodes"):
        load_diagram(path)
