"""The compiled engine (C models and C master in-process) against the Python engine.

Tolerances, and why:
- diagrams whose C models do the Python blocks' arithmetic in the same order (the stick-slip
  rig: ramp, spring, LuGre, sum, mass; the blow-up loop): bit-identical, asserted exactly.
- diagrams with a dense matrix-vector product (the screw chain's ZOH update, 94 x 91 in the
  drives): the step tables are the same numbers (scipy expm, packed from the blocks), but
  numpy's BLAS sums the products in another order than the C loop, so every step differs by
  rounding, which the closed loops and LuGre contacts carry on. Measured over 0.2 s of every
  shipped diagram: at most 2.8e-11 of the signal's largest magnitude; asserted 1e-9 for the
  0.1 s runs here (a run that changed the physics, e.g. a wrong master order or a missed
  input, differs by 1e-3 or more).
The time column is the same grid t0 + k h computed the same way: identical.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from crawlerfeed.cli import main
from crawlerfeed.compiled import default_engine, engine_problem, simulate
from crawlerfeed.diagram import load_diagram, load_spec
from crawlerfeed.errors import UserError
from crawlerfeed.master import SimulationError

SCEN = Path(__file__).resolve().parents[1] / "scenarios"
DATA = Path(__file__).resolve().parent / "data"
ROUNDING = 1e-9   # relative to the signal's largest magnitude, see above

pytestmark = pytest.mark.skipif(engine_problem("compiled") is not None, reason="no C compiler")

SHIPPED = sorted(SCEN.glob("*.yaml")) + sorted(SCEN.glob("paper/*.yaml"))[::3]


def _rel(a, b) -> dict[str, float]:
    return {s: float(np.max(np.abs(a[s] - b[s])) / max(np.max(np.abs(a[s])), 1e-300)) for s in a.names}


def _both(model, **kw):
    return simulate(model, engine="python", **kw), simulate(model, engine="compiled", **kw)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_diagram_agrees_to_rounding(path):
    spec = load_spec(path, experiment={"stop": 0.1})
    c = spec.coupling
    if c.algorithm != "plain" or c.step_control != "none" or c.bonds:   # iterative, adaptive, bonds: python only
        with pytest.raises(UserError, match="; use the python engine"):
            simulate(spec, engine="compiled")
        return
    py, c = _both(spec)   # plain, or explicit (extrapolation, node steps: tests/test_compiled_coupling.py)
    assert c.meta["engine"] == "compiled" and py.meta["engine"] == "python"
    np.testing.assert_array_equal(c.time, py.time)
    assert c.names == py.names and c.units == py.units
    worst = _rel(py, c)
    assert max(worst.values()) < ROUNDING, worst


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_both_masters_on_the_dual_drive(master):
    py, c = _both(load_spec(SCEN / "dual_drive.yaml", experiment={"stop": 0.1}), master=master)
    assert c.meta["master"] == master
    assert max(_rel(py, c).values()) < ROUNDING


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_same_arithmetic_gives_the_same_bits(master):
    py, c = _both(load_spec(DATA / "stick_slip.yaml", experiment={"stop": 3.0}), master=master)
    for s in py.names:
        np.testing.assert_array_equal(c[s], py[s])
    assert np.ptp(c["body.v"]) > 0


def test_a_diagram_already_run_by_python_packs_the_same():
    d = load_diagram(DATA / "stick_slip.yaml", experiment={"stop": 0.5})
    first = simulate(d, engine="python")
    again = simulate(d, engine="compiled")
    np.testing.assert_array_equal(again["body.v"], first["body.v"])


def test_one_library_serves_every_parameter_value(monkeypatch):
    from crawlerfeed.fmus import build

    built = []

    orig = build.compile_shared
    monkeypatch.setattr(build, "compile_shared", lambda *a: (built.append(a), orig(*a))[1])
    spec = load_spec(DATA / "stick_slip.yaml", experiment={"stop": 1.0})
    simulate(spec, engine="compiled")
    built.clear()
    for speed in ("0.05 m/s", "0.2 m/s"):
        other = load_spec(DATA / "stick_slip.yaml", {"command.slope": speed}, {"stop": 1.0})
        py, c = _both(other)
        np.testing.assert_array_equal(c["body.v"], py["body.v"])
    assert built == []   # the same structure: no compilation


def test_a_layout_the_library_does_not_fit_builds_its_own(monkeypatch, tmp_path):
    from crawlerfeed.fmus import compiled_engine as ce

    monkeypatch.setattr(ce, "_structure", lambda spec: "one key for all")  # force a mismatch
    results = []
    for order in (1, 2):
        f = tmp_path / f"tf{order}.yaml"
        den = [1.0] + [0.3] * order
        f.write_text(f"experiment: {{stop: 0.2 s, step: 1e-3 s}}\nnodes:\n  src: {{type: sine, parameters: "
                     f"{{amplitude: 1, frequency: 3 Hz}}}}\n  tf: {{type: transfer_function, parameters: "
                     f"{{num: [1.0], den: {den}}}}}\nconnections: [src.y -> tf.u]\nrecord: [tf.y]\n")
        py, c = _both(load_spec(f))
        results.append(max(_rel(py, c).values()))
    assert max(results) < ROUNDING


BLOWUP = """
experiment: {stop: 1 s, step: 1e-3 s, output_interval: 4e-3 s}
nodes:
  x: {type: integrator, parameters: {x0: 1}}
  k: {type: gain, parameters: {k: 2000}}
connections: [x.y -> k.u, k.y -> x.u]
record: [x.y]
"""


def test_non_finite_stops_at_the_step_names_the_signal_and_keeps_the_same_rows(tmp_path):
    # y' = 2000 y stepped forward triples y each 1 ms step: k.y = 2000 * 3**k overflows at k = 640
    path = tmp_path / "blowup.yaml"
    path.write_text(BLOWUP)
    runs = {}
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as info:
            simulate(load_spec(path), engine=engine)
        runs[engine] = info.value
    c, py = runs["compiled"], runs["python"]
    assert "non-finite value k.y = inf" in str(c) and c.result.meta["status"] == "non-finite"
    assert c.result.meta["engine"] == "compiled"
    assert float(str(c).split("at t = ")[1].split(" s")[0]) == pytest.approx(0.640, abs=1e-9)
    assert c.result.meta["steps"] == 640          # the step that went non-finite
    np.testing.assert_array_equal(c.result.time, py.result.time)
    np.testing.assert_array_equal(c.result["x.y"], py.result["x.y"])
    assert len(c.result.time) == 160 and np.all(np.isfinite(c.result["x.y"]))


@pytest.fixture(scope="module")
def block_fmus(tmp_path_factory):
    from crawlerfeed.fmus.export import export_block

    tmp = tmp_path_factory.mktemp("block_fmus")
    d = load_diagram(SCEN / "dual_drive.yaml")
    return {n: export_block(d.nodes[n].block, tmp / f"{n}.fmu", 2, d.experiment.step)
            for n in ("friction", "relative", "screw")}


def _with_fmus(tmp: Path, names: list[str], block_fmus: dict) -> Path:
    doc = yaml.safe_load((SCEN / "dual_drive.yaml").read_text())
    doc["parameter_files"] = [str((SCEN / p).resolve()) for p in doc["parameter_files"]]
    for n in names:
        fmu = block_fmus[n]
        doc["nodes"][n] = {"fmu": str(fmu), **({"inputs": doc["nodes"][n]["inputs"]} if "inputs" in doc["nodes"][n]
                                                else {})}
    doc["experiment"]["stop"] = "0.1 s"
    f = tmp / "dual_fmus.yaml"
    f.write_text(yaml.safe_dump(doc, sort_keys=False))
    return f


@pytest.mark.parametrize("fmus,parts", [(["friction"], 1), (["relative"], 2), (["screw", "relative"], 3)])
@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_fmu_nodes_step_beside_the_compiled_parts(tmp_path, block_fmus, fmus, parts, master):
    from crawlerfeed.fmus.compiled_parts import split

    spec = load_spec(_with_fmus(tmp_path, fmus, block_fmus), experiment={"master": master})
    groups = split(load_diagram(spec.path), spec.experiment.step)
    assert sum(1 for _, c in groups if c is not None) == parts   # split at each FMU in the order
    py, c = _both(spec)
    assert c.meta["engine"] == "compiled" and c.names == py.names
    assert c.meta["compiled_parts"] == [names for names, cn in groups if cn is not None]
    assert not set(fmus) & {n for part in c.meta["compiled_parts"] for n in part}
    assert max(_rel(py, c).values()) < ROUNDING
    ref = simulate(load_spec(SCEN / "dual_drive.yaml", experiment={"stop": 0.1, "master": master}))
    assert max(_rel(ref, c).values()) < ROUNDING   # the FMUs are the same models


def test_cli_engine_option_and_json(tmp_path, capsys):
    import json

    assert main(["run", str(DATA / "stick_slip.yaml"), "--stop", "0.5", "--engine", "compiled", "--json",
                 "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["engine"] == "compiled" and out["steps"] == 500
    assert main(["run", str(DATA / "stick_slip.yaml"), "--stop", "0.5", "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["engine"] == "python"     # run's default: the reference


def test_experiment_engine_key(tmp_path, capsys):
    import json

    doc = (DATA / "stick_slip.yaml").read_text().replace("output_interval: 1e-2 s}",
                                                          "output_interval: 1e-2 s, engine: compiled}")
    f = tmp_path / "rig.yaml"
    f.write_text(doc)
    assert main(["run", str(f), "--stop", "0.2", "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["engine"] == "compiled"
    assert main(["run", str(f), "--stop", "0.2", "--json", "--quiet", "--engine", "python"]) == 0
    assert json.loads(capsys.readouterr().out)["engine"] == "python"     # the command line wins
    f.write_text(doc.replace("engine: compiled", "engine: fortran"))
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:6:" in err and "experiment engine 'fortran'" in err and "python, compiled" in err


def test_default_engine_follows_the_compiler(monkeypatch, tmp_path):
    assert default_engine() == "compiled"
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setenv("PATH", str(tmp_path))
    default_engine.cache_clear()
    try:
        assert default_engine() == "python"
        assert "no C compiler" in engine_problem("compiled")
        with pytest.raises(UserError, match="engine compiled: no C compiler"):
            simulate(load_spec(DATA / "stick_slip.yaml"), engine="compiled")
    finally:
        default_engine.cache_clear()


def test_ctrl_c_stops_a_compiled_run_between_chunks(tmp_path):
    f = tmp_path / "long.yaml"
    f.write_text((DATA / "stick_slip.yaml").read_text().replace("stop: 20 s", "stop: 100000 s")
                 .replace("output_interval: 1e-2 s", "output_interval: 1 s"))
    main(["run", str(f), "--stop", "0.01", "--engine", "compiled", "--quiet"])   # built before timing
    script = "import sys; from crawlerfeed.cli import entry_point; sys.argv[0] = 'crawlerfeed'; entry_point()"
    proc = subprocess.Popen([sys.executable, "-c", script, "run", str(f), "--engine", "compiled"],
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"},
                            cwd=tmp_path)   # outside the checkout, whose crawlerfeed/ would shadow the install
    # SIGINT once the C loop runs (its progress bar has drawn), not after a fixed sleep: on a
    # loaded machine the start-up alone can outlast any sleep, and a signal during the imports
    # tests Python's KeyboardInterrupt, not the run's handler
    seen = ""
    while not ("simulating" in seen and "%" in seen.split("simulating", 1)[1]):
        c = proc.stderr.read(1)
        assert c, f"the run ended before it was interrupted: {seen}"
        seen += c
    time.sleep(0.5)
    assert proc.poll() is None, seen + proc.stderr.read()
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 130 and "interrupted" in err
    assert time.perf_counter() - sent < 5.0
