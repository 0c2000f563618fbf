"""The Modelica Association's Reference FMUs as diagram nodes, against fmpy.simulate_fmu.

Optional: runs when CRAWLERFEED_REFERENCE_FMUS names a folder holding Reference FMUs (built
from github.com/modelica/Reference-FMUs for FMI 2.0 and 3.0; any layout, found recursively).
Every FMU runs under each interface it offers, in a YAML diagram, with its inputs held at
fixed values; the outputs are compared with fmpy:

- co-simulation at the same communication step: the FMU does the same arithmetic under both
  masters, so the outputs agree to rounding (tolerance 1e-12 of the output's scale);
- model exchange at crawlerfeed's defaults (CVode at the FMU's tolerance, at most 1e-10)
  against fmpy's CVode at relative tolerance 1e-10: ME_TOL of the scale, each FMU's measured
  error in the table printed.

Arrays: StateSpace's array variables as vector ports, wired whole and by element, against
its closed-form solution. Clocks (scheduled execution; fmpy does not simulate it) against the
output of the Reference FMUs' own scheduled-execution example importer. ``pytest -s`` prints
the table FMU x FMI version x interface -> result, error vs fmpy.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from crawlerfeed.diagram import load_diagram  # noqa: E402
from crawlerfeed.errors import DiagramError  # noqa: E402
from crawlerfeed.fmus.fmu_archive import describe_fmu  # noqa: E402
from crawlerfeed.master import simulate  # noqa: E402

FOLDER = os.environ.get("CRAWLERFEED_REFERENCE_FMUS")
pytestmark = pytest.mark.skipif(not FOLDER, reason="CRAWLERFEED_REFERENCE_FMUS names no folder of Reference FMUs")
CS_TOL, ME_TOL = 1e-12, 1e-8
# co-simulation: both masters pass h_k = t_k+1 - t_k (fmu_block.FMUBlock._step_size), so
# Roberts' internal Euler steps of 1e-6 s are the same in number and the outputs agree exactly
CS_TOL_OF: dict[str, float] = {}
# model exchange: CVode's step is bounded by a fiftieth of the run, fmpy's bound, so both
# take the same steps and agree to rounding; at rtol 1e-10 each is itself up to 5e-8 of an
# output's scale from the truth (VanDerPol over 20 s; Roberts 2.0e-8), so the comparison
# shows the same integration, test_roberts_model_exchange_against_radau the accuracy
ME_TOL_OF: dict[str, float] = {}
# held input values by FMI type (Feedthrough passes them through)
HELD = {"Float64": 1.5, "Real": 1.5, "Float32": 1.25, "Boolean": 1, "Enumeration": 2}
STOP = {"Roberts": 1.0, "Feedthrough": 1.0}  # shorter windows (Roberts' own runs to 1e8 s)
TABLE: list[tuple] = []


def _cases():
    if not FOLDER:
        return []
    out = []
    for path in sorted(Path(FOLDER).rglob("*.fmu")):
        try:
            d = describe_fmu(path)
        except Exception:  # noqa: BLE001 - refused FMUs are a case of their own
            out.append((path, "?", "none"))
            continue
        out += [(path, d.major, i) for i in ("co_simulation", "model_exchange") if i in d.interfaces]
    return out


def _held(d) -> dict:
    """Held input values by port; an array's elements differ (1.5, 1.75, ...) so that a mixed-up
    element order shows."""
    return {p.name: HELD.get(p.fmi_type, 3) + (0.25 * p.element if p.element else 0.0) for p in d.inputs}


def _by_variable(ports: dict) -> dict:
    """fmpy's start values: an array variable gets the list of its elements' values."""
    out: dict = {}
    for k, v in ports.items():
        base = k.split("[", 1)[0]
        if "[" in k:
            out.setdefault(base, []).append(v)
        else:
            out[base] = v
    return out


def _column(ref, port: str) -> np.ndarray:
    """fmpy's values of a port (an array element: its column of the array output)."""
    if "[" not in port:
        return np.asarray(ref[port], dtype=float)
    base, i = port[:-1].split("[")
    return np.asarray(ref[base], dtype=float).reshape(len(ref), -1)[:, int(i)]


def _experiment(d, name):
    de = d.md.defaultExperiment
    stop = STOP.get(name, float(de.stopTime) if de is not None and de.stopTime else 1.0)
    step = float(de.stepSize) if de is not None and de.stepSize else 0.01
    return stop, step


@pytest.mark.parametrize("path, fmi, interface", _cases(), ids=lambda v: getattr(v, "stem", str(v)))
def test_reference_fmu_matches_fmpy(path, fmi, interface, tmp_path):
    name = path.stem
    if interface == "none":
        pytest.fail(f"{path} is refused: {describe_fmu(path)}")
    d = describe_fmu(path)
    stop, step = _experiment(d, name)
    held = _held(d)
    me = ""  # crawlerfeed's defaults (CVode)
    pairs = ", ".join(f"'{k}': {v}" for k, v in held.items())
    inputs = f", inputs: {{{pairs}}}" if held else ""
    yaml = tmp_path / "d.yaml"
    yaml.write_text(f"experiment: {{stop: {stop} s, step: {step} s}}\n"
                    f"nodes:\n  m: {{fmu: {path}, interface: {interface}{me}{inputs}}}\n")
    diagram = load_diagram(yaml)
    outs = [v.name for v in diagram.nodes["m"].block.outputs]
    if not outs:
        TABLE.append((name, fmi, interface, "loads; no ports: " + "; ".join(d.not_ports.values())[:90], ""))
        assert d.not_ports
        return
    r = simulate(diagram)
    ref = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation" if interface == "co_simulation" else "ModelExchange",
                            start_time=0.0, stop_time=stop, output_interval=step, start_values=_by_variable(held),
                            output=sorted({o.split("[")[0] for o in outs}),
                            relative_tolerance=1e-10)
    # fmpy's model exchange records no row after a terminating event (Stair at 9 s reads 9
    # there, its co-simulation and this import 10, the value after the event): that instant
    # is compared with fmpy's co-simulation instead
    last_event = interface == "model_exchange" and r.meta["status"] == "stopped"
    err = _error(r, ref, outs, drop_last=last_event)
    if last_event:
        cs = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=stop, output_interval=step,
                               output=sorted({o.split("[")[0] for o in outs}))
        assert all(r[f"m.{o}"][-1] == _column(cs, o)[-1] for o in outs)
    tol = CS_TOL_OF.get(name, CS_TOL) if interface == "co_simulation" else ME_TOL_OF.get(name, ME_TOL)
    TABLE.append((name, fmi, interface, f"{r.meta['status']}, {r.meta['steps']} steps to {r.meta['stop']:g} s "
                  f"(fmpy to {ref['time'][-1]:g} s)", f"{err:.1e}"))
    assert err < tol, (name, fmi, interface, err)


def _error(r, ref, outs, drop_last=False) -> float:
    """max |ours - fmpy| / max |fmpy| over the outputs, at our communication points
    up to fmpy's last time; fmpy (ME) records an event instant twice, before and after: the
    row after it is the one a communication point sees."""
    t_ref = np.asarray(ref["time"], dtype=float)
    ours = r.time <= t_ref[-1] + 1e-9
    if drop_last:
        ours[-1] = False
    idx = np.searchsorted(t_ref, r.time[ours] + 1e-9 * (1 + np.abs(r.time[ours])), side="right") - 1
    assert np.allclose(t_ref[idx], r.time[ours], atol=1e-9), "fmpy's rows are not at our communication points"
    worst = 0.0
    for o in outs:
        a, b = r[f"m.{o}"][ours], _column(ref, o)[idx]
        scale = float(np.max(np.abs(b))) or 1.0  # the output's own scale (1 for an output that stays 0)
        worst = max(worst, float(np.max(np.abs(a - b))) / scale)
    return worst


# Clocks' documented behaviour: the table in its modelDescription.xml and the output of the
# Reference FMUs' own scheduled-execution importer (examples/scs_synchronous.c): inClock1 every
# second, inClock2 triggered at 0, 1, 8 and 9 s, inClock3 a countdown clock set by partition 1
# at 4 s (interval 0: at once), outClock ticking when the total of ticks is a multiple of 5
SCS_SYNCHRONOUS_OUT = """\
time,inClock1Ticks,inClock2Ticks,inClock3Ticks,totalInClockTicks
0,1,1,0,2
1,2,2,0,4
2,3,2,0,5
3,4,2,0,6
4,5,2,1,8
5,6,2,1,9
6,7,2,1,10
7,8,2,1,11
8,9,3,1,13
9,10,4,1,15
"""


def test_clocks_in_scheduled_execution_match_the_reference_importer(tmp_path):
    path = _one("Clocks")
    yaml = tmp_path / "c.yaml"
    yaml.write_text(f"experiment: {{stop: 9 s, step: 1 s}}\nnodes:\n"
                    f"  c: {{fmu: {path}, clock_ticks: {{inClock2: [0 s, 1 s, 8 s, 9 s]}}, inputs: {{input2: 3}}}}\n")
    assert set(describe_fmu(path).interfaces) == {"scheduled_execution"}
    r = simulate(load_diagram(yaml))
    lines = SCS_SYNCHRONOUS_OUT.splitlines()
    names = lines[0].split(",")[1:]
    want = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert np.array_equal(r.time, want[:, 0])
    for k, name in enumerate(names, start=1):
        assert np.array_equal(r[f"c.{name}"], want[:, k]), name
    # outClock ticks in the steps where the total reaches a multiple of 5 (2, 6 and 9 s)
    assert list(r.time[r["c.outClock"] == 1.0]) == [2.0, 6.0, 9.0]
    # partition 2 adds input2 (held at 3, the FMU clears it after use) at each of its 4 ticks
    assert r["c.result2"][-1] == 12 and r["c.output3"][-1] == 1000
    TABLE.append(("Clocks", 3, "scheduled_execution", f"{r.meta['status']}, {r.meta['steps']} steps, "
                  "the reference importer's output exactly", "0"))


def test_clocks_options_are_checked(tmp_path):
    path = _one("Clocks")
    for keys, words in (("clock_ticks: {inClock1: [1]}", r"'inClock1' is no triggered input clock of the FMU; "
                         r"its triggered input clocks are: inClock2"),
                        ("interface: co_simulation", r"interface 'co_simulation': the FMU offers only "
                         r"scheduled_execution")):
        yaml = tmp_path / "c.yaml"
        yaml.write_text(f"experiment: {{stop: 1 s, step: 0.1 s}}\nnodes:\n  c: {{fmu: {path}, {keys}, "
                        "inputs: {input2: 0}}\n")
        with pytest.raises(DiagramError, match=words):
            load_diagram(yaml)


def test_zz_print_table():
    print("\nFMU | FMI | interface | result | error vs fmpy")
    for row in TABLE:
        print(" | ".join(str(x) for x in row))


def test_roberts_in_dae_mode_is_refused_and_bouncingball_units_are_read(tmp_path):
    roberts = [p for p in Path(FOLDER).rglob("Roberts.fmu")]
    for path in roberts:
        yaml = tmp_path / "r.yaml"
        yaml.write_text(f"experiment: {{stop: 0.1 s, step: 0.01 s}}\nnodes:\n  r: {{fmu: {path}, parameters: {{dae: true}}}}\n")
        with pytest.raises(DiagramError, match=r"parameter 'dae' = true switches the FMU to DAE mode \(the FMI "
                           r"layered standard fmi-ls-dae\), which this importer does not support"):
            load_diagram(yaml)
    for path in Path(FOLDER).rglob("BouncingBall.fmu"):
        # g is in 'm/s2', which pint cannot read; its BaseUnit (m=1, s=-2) defines it
        yaml = tmp_path / "b.yaml"
        yaml.write_text(f"experiment: {{stop: 1 s, step: 0.01 s}}\nnodes:\n"
                        f"  b: {{fmu: {path}, parameters: {{g: 981 cm/s^2}}}}\nrecord: [b.h]\n")
        r = simulate(load_diagram(yaml))
        yaml.write_text(yaml.read_text().replace("981 cm/s^2", "9.81"))
        assert np.array_equal(r["b.h"], simulate(load_diagram(yaml))["b.h"])


def _one(name: str, fmi: int = 3) -> Path:
    found = [p for p in Path(FOLDER).rglob(f"{name}.fmu") if describe_fmu(p).major == fmi]
    if not found:
        pytest.skip(f"no FMI {fmi} {name}.fmu in the folder")
    return found[0]


def test_statespace_arrays_are_vector_ports_wired_whole_and_by_element(tmp_path):
    path = _one("StateSpace")
    yaml = tmp_path / "ss.yaml"
    yaml.write_text(f"""\
experiment: {{stop: 2 s, step: 0.01 s}}
nodes:
  a:
    fmu: {path}
    interface: model_exchange
    parameters: {{A: [[-1, 0, 0], [0, -2, 0], [0, 0, -3]]}}
    inputs: {{u: [1.0, 2.0, 3.0]}}   # a vector input held whole (or by element: 'u[0]': 1.0)
  b: {{fmu: {path}, parameters: {{A: [[0, 0, 0], [0, 0, 0], [0, 0, 0]], B: [0, 0, 0, 0, 0, 0, 0, 0, 0],
      C: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]}}}}
  c: {{fmu: {path}, parameters: {{A: [[0, 0, 0], [0, 0, 0], [0, 0, 0]], B: [0, 0, 0, 0, 0, 0, 0, 0, 0],
      C: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]}}}}
connections: [a.y -> b.u, 'a.y[0] -> c.u[2]', 'a.y[1] -> c.u[1]', 'a.y[2] -> c.u[0]']
record: [a.y, b.y, 'c.y[0]', 'c.y[2]']
""")
    diagram = load_diagram(yaml)
    assert [v.name for v in diagram.nodes["a"].block.outputs] == ["y[0]", "y[1]", "y[2]"]
    r = simulate(diagram)
    assert [c for c in r.names if c != "time"] == ["a.y[0]", "a.y[1]", "a.y[2]", "b.y[0]", "b.y[1]", "b.y[2]",
                                                      "c.y[0]", "c.y[2]"]
    # a: x' = A x + u, y = x + u with A = diag(-1, -2, -3) from x = 0: y_i = u_i/k_i (1 - e^-k_i t) + u_i;
    # CVode at rtol 1e-10 on |y| ~ 4: measured 4e-10
    t = r.time
    for i, (k, u) in enumerate(((1, 1.0), (2, 2.0), (3, 3.0))):
        exact = u / k * (1 - np.exp(-k * t)) + u
        assert np.max(np.abs(r[f"a.y[{i}]"] - exact)) < 1e-8
    # b, c: y = D u = u (A, B, C zero): the wiring is visible exactly, element order included
    assert all(np.array_equal(r[f"b.y[{i}]"], r[f"a.y[{i}]"]) for i in range(3))
    assert np.array_equal(r["c.y[0]"], r["a.y[2]"]) and np.array_equal(r["c.y[2]"], r["a.y[0]"])


@pytest.mark.parametrize("wiring, words", [
    ("a.y -> b.u[0]", r"a.y is a vector of 3 but b.u\[0\] is a single value"),
    ("a.y[3] -> b.u[0]", r"node 'a' \(.*\) has no output 'y\[3\]'"),
])
def test_vector_wiring_mistakes_are_located_errors(tmp_path, wiring, words):
    path = _one("StateSpace")
    yaml = tmp_path / "bad.yaml"
    yaml.write_text(f"experiment: {{stop: 1 s, step: 0.1 s}}\nnodes:\n  a: {{fmu: {path}}}\n  b: {{fmu: {path}}}\n"
                    f"connections: ['{wiring}']\n")
    with pytest.raises(DiagramError, match=words) as exc:
        load_diagram(yaml)
    assert f"{yaml}:5:" in str(exc.value)


def test_a_vector_input_held_whole_needs_its_length(tmp_path):
    path = _one("StateSpace")
    yaml = tmp_path / "h.yaml"
    yaml.write_text(f"experiment: {{stop: 1 s, step: 0.1 s}}\nnodes:\n  a: {{fmu: {path}, inputs: {{u: [1, 2]}}}}\n")
    with pytest.raises(DiagramError, match=r"3:\d+: error: node 'a', input 'u': a vector of 3; give a list of 3 values"):
        load_diagram(yaml)


def test_array_parameters_of_the_wrong_shape_and_structural_parameters_are_refused(tmp_path):
    path = _one("StateSpace")
    for params, words in (("{A: [1, 2]}", r"parameter 'A' is an array of shape 3x3: give a list of 9 values"),
                          ("{n: 2}", r"'n' is a structural parameter that sizes the FMU's arrays .* keeps its start value 3")):
        yaml = tmp_path / "p.yaml"
        yaml.write_text(f"experiment: {{stop: 1 s, step: 0.1 s}}\nnodes:\n  a: {{fmu: {path}, parameters: {params}, "
                        "inputs: {'u[0]': 0, 'u[1]': 0, 'u[2]': 0}}\n")
        with pytest.raises(DiagramError, match=words):
            load_diagram(yaml)


@pytest.mark.parametrize("tol, bound", [(None, 5e-8), (1e-12, 2e-9)])
def test_roberts_model_exchange_against_radau(tmp_path, tol, bound):
    """The stiff Roberts problem (y1' = -0.04 y1 + 1e4 y2 y3, y3' = 3e7 y2^2, y1 + y2 + y3 = 1)
    at crawlerfeed's defaults and at me_tolerance 1e-12, against scipy's Radau at rtol 1e-13:
    measured 3.8e-10 / 2.0e-8 / 1.1e-8 of each output's scale at the default (rtol 1e-10, steps
    bounded by 0.02 s), 1.4e-11 / 7.4e-10 / 4.1e-10 at 1e-12 (the old default, rk4 x 10, was
    7.8e-5 off with status ok)."""
    from scipy.integrate import solve_ivp

    path = _one("Roberts")
    yaml = tmp_path / "r.yaml"
    extra = f", me_tolerance: {tol}" if tol else ""
    yaml.write_text(f"experiment: {{stop: 1 s, step: 0.01 s}}\nnodes:\n  m: {{fmu: {path}, interface: model_exchange"
                    f"{extra}}}\n")
    r = simulate(load_diagram(yaml))

    def f(t, y):
        return [-0.04 * y[0] + 1e4 * y[1] * y[2], 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2, 3e7 * y[1] ** 2]

    truth = solve_ivp(f, (0.0, 1.0), [1.0, 0.0, 0.0], method="Radau", rtol=1e-13, atol=1e-22, dense_output=True)
    want = truth.sol(r.time)
    for i, n in enumerate(("y1", "y2", "y3")):
        assert np.max(np.abs(r[f"m.{n}"] - want[i])) / np.max(np.abs(want[i])) < bound, n
