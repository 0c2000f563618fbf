"""FMU export: every block type and the dual-drive diagram as FMI 2.0 and 3.0 co-simulation
FMUs, validated by fmpy and run against the native Python blocks and master.

Tolerances, and what was measured (this machine, OpenBLAS Haswell kernels).

Block FMUs: 1e-9 relative to the largest |output| of the native run, 200 steps of 1e-4 s.
The C models repeat the Python operations in the same order (no fused multiply-add), and the
models with exact discretisations (lti: state_space, transfer_function, screw_beam;
motor_loop; crawler_belt) carry the Python block's own scipy ZOH tables for the exported
step. fmpy passes t_{k+1} - t_k as the step, a few ulps off 1e-4 at almost every step; the C
models take such a step as the known one (cf_step_size), otherwise they would recompute with
the C expm every step (screw_beam then drifted 6e-9). Measured: screw_beam 8.2e-13 (numpy's
BLAS matvec sums in another order than the C loop: 2.5e-14 on theta_m, 8e-13 on F_nut),
feed_profile, transfer_function, lugre, pid ~1e-15, motor_loop and crawler_belt 0.0, the rest
<= 1e-15.

Diagrams: the dual drive is a stick-slip system that amplifies a rounding difference (the
screw's summation order above): measured over 0.3 s, exported dual drive in fmpy vs the
native master 3.5e-11 (motorA.torque; positions 4e-14), every node replaced by its FMU
3.9e-11; over 2 s this grows to 2e-9 (friction.F). So the 1e-9 comparison covers every
recorded signal over 0.3 s; the LuGre node alone as an FMU gives the native result exactly.
"""

from __future__ import annotations

import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

from crawlerfeed.diagram import load_diagram  # noqa: E402
from crawlerfeed.fmus.export import export_block, make_block  # noqa: E402
from crawlerfeed.fmus.diagram_export import export_diagram  # noqa: E402
from crawlerfeed.master import simulate  # noqa: E402
from crawlerfeed.registry import block_types  # noqa: E402

SCEN = Path(__file__).resolve().parents[1] / "scenarios"
H = 1e-4
PARAMS = {
    "crawler_belt": {"J_wheel": 1e-4, "r_B": 7.96e-4, "k_cr": 1e8, "c_cr": 1e3},
    "feed_profile": {"speed": 2.5e-3, "r_A": 7.96e-4, "r_B": 7.96e-4, "ramp_time": 0.01, "shape": "sine",
                     "period": 0.02, "split": 1.0},
    "mass": {"m": 2.0}, "table_mass": {"m": 3.0}, "spring_damper": {"k": 100.0, "c": 1.0},
    "state_space": {"A": [[0, 1], [-4e4, -40]], "B": [0, 1], "C": [[1, 0], [0, 1]]},
    "transfer_function": {"num": [1, 2, 3], "den": [1, 50, 400, 3000]},
    "sum": {"signs": "+-+"}, "pid": {"kd": 0.1, "ki": 2.0, "u_max": 1.0}, "pi": {"ki": 30.0, "u_min": -0.5},
    "product": {"n": 3}, "recorder": {"signals": "a, b"}, "screw_beam": {"n_elements": 4},
    "lugre": {"sigma1": 2000.0}, "gain": {"k": -3.0}, "sine": {"frequency": 30.0, "amplitude": 2.0},
    "step": {"t_step": 0.01}, "ramp": {"t_start": 0.005, "slope": 3.0},
    "table": {"path": None},
    "dahl": {}, "elastoplastic": {}, "gms": {"n_elements": 4}, "stribeck": {},
}
INPUT_SCALE = {"lugre": 3e-3, "dahl": 3e-3, "elastoplastic": 3e-3, "gms": 3e-3, "stribeck": 3e-3, "motor_loop": 1.0, "screw_beam": 0.5, "crawler_belt": 0.5}


def _params(t, tmp):
    p = dict(PARAMS.get(t, {}))
    if t == "table":
        f = tmp / "table.csv"
        f.write_text("time,value\n0,0\n0.01,1\n0.01,2\n0.02,-1\n")
        p["path"] = str(f)
    return p


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fmus")
    out = {}
    for t in sorted(block_types()):
        if t not in PARAMS and t not in ("constant", "dead_zone", "integrator", "saturation", "motor_loop"):
            continue
        for fmi in (2, 3):
            out[(t, fmi)] = export_block(make_block(t, _params(t, tmp)), tmp / f"{t}{fmi}.fmu", fmi, H)
    return tmp, out


def _signal(t, i, scale):
    return scale * (math.sin(300 * t + i) + 0.3 * math.sin(1700 * t + 2 * i))


def test_every_block_type_has_a_c_model_and_exports(built):
    _, out = built
    assert {t for t, _ in out} == set(block_types())


def test_block_fmus_validate(built):
    _, out = built
    for key, path in out.items():
        assert validate_fmu(str(path)) == [], key


def test_block_fmus_match_native_blocks(built):
    tmp, out = built
    n_steps = 200
    times = np.arange(n_steps + 1) * H
    for (t, fmi), path in out.items():
        native = make_block(t, _params(t, tmp), "n")
        scale = INPUT_SCALE.get(t, 1.0)
        names = [v.name for v in native.inputs]
        native.initialize(0.0)
        ref = [list(native.y)]
        for k in range(n_steps):
            for i in range(len(names)):
                native.u[i] = _signal(k * H, i, scale)
            native.do_step(k * H, H)
            ref.append(list(native.y))
        ref = np.array(ref)
        kw = {}
        if names:
            sig = np.zeros(len(times), dtype=[("time", float)] + [(n, float) for n in names])
            sig["time"] = times
            for i, n in enumerate(names):
                sig[n] = [_signal(tt, i, scale) for tt in times]
            kw["input"] = sig
        res = fmpy.simulate_fmu(str(path), stop_time=n_steps * H, output_interval=H, **kw)
        for j, v in enumerate(native.outputs):
            got = res[v.name]
            scale_y = max(np.max(np.abs(ref[:, j])), 1e-300)
            # fmpy records the inputs' effect from the first step on: rows 1.. are step results
            err = np.max(np.abs(got[1:] - ref[1:, j])) / scale_y
            assert err < 1e-9, (t, fmi, v.name, err)


@pytest.fixture(scope="module")
def dual(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dual")
    return {fmi: export_diagram(SCEN / "dual_drive.yaml", tmp / f"dual{fmi}.fmu", fmi) for fmi in (2, 3)}


def test_dual_drive_fmu_validates_and_matches_native_master(dual):
    d = load_diagram(SCEN / "dual_drive.yaml")
    ref = simulate(d, stop=0.3, output_interval=H)
    for fmi, path in dual.items():
        assert validate_fmu(str(path)) == []
        res = fmpy.simulate_fmu(str(path), stop_time=0.3, output_interval=H)  # CS step = output interval
        assert np.allclose(res["time"], ref.time)
        for s in d.record:
            a, b = ref[s], res[s]
            err = np.max(np.abs(a - b)) / max(np.max(np.abs(a)), 1e-300)
            assert err < 1e-9, (fmi, s, err)                       # measured <= 3.5e-11


def _diagram_with_fmus(tmp: Path, replace: dict[str, Path]) -> Path:
    doc = yaml.safe_load((SCEN / "dual_drive.yaml").read_text())
    doc["parameter_files"] = [str((SCEN / p).resolve()) for p in doc["parameter_files"]]
    for node, path in replace.items():
        spec = doc["nodes"][node]
        doc["nodes"][node] = {"fmu": str(path), **({"inputs": spec["inputs"]} if "inputs" in spec else {})}
    f = tmp / "dual_fmus.yaml"
    f.write_text(yaml.safe_dump(doc, sort_keys=False))
    return f


@pytest.mark.parametrize("which", ["lugre", "all"])
def test_diagram_with_nodes_replaced_by_their_fmus(tmp_path, which):
    d = load_diagram(SCEN / "dual_drive.yaml")
    nodes = ["friction"] if which == "lugre" else list(d.nodes)
    fmus = {n: export_block(d.nodes[n].block, tmp_path / f"{n}.fmu", 2, d.experiment.step) for n in nodes}
    d2 = load_diagram(_diagram_with_fmus(tmp_path, fmus))
    assert all(d2.nodes[n].type == "fmu" for n in nodes)
    a = simulate(d, stop=0.3, output_interval=H)
    b = simulate(d2, stop=0.3, output_interval=H)
    for s in d.record:
        err = np.max(np.abs(a[s] - b[s])) / max(np.max(np.abs(a[s])), 1e-300)
        assert err < 1e-9, (s, err)                                # measured: 0.0 (lugre), <= 3.9e-11 (all)


def test_fmu_contains_no_python_and_runs_without_python_packages(built, tmp_path):
    _, out = built
    path = out[("lugre", 2)]
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        zf.extractall(tmp_path / "x")
    assert not [n for n in names if n.endswith((".py", ".pyc"))]
    assert "binaries/linux64/lugre2.so" in names and "sources/cf_config.c" in names
    so = tmp_path / "x" / "binaries" / "linux64" / "lugre2.so"
    md = (tmp_path / "x" / "modelDescription.xml").read_text()
    guid = md.split('guid="')[1].split('"')[0]
    # isolated interpreter (-I -S: no site-packages, so neither fmpy, numpy nor this project):
    # plain ctypes against the FMI 2 C API
    script = f"""
import ctypes, sys
assert 'crawlerfeed' not in sys.modules
lib = ctypes.CDLL({str(so)!r})
LOG = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
class CB(ctypes.Structure):
    _fields_ = [("logger", LOG), ("alloc", ctypes.c_void_p), ("free", ctypes.c_void_p),
                ("step", ctypes.c_void_p), ("env", ctypes.c_void_p)]
cb = CB(LOG(lambda *a: None), None, None, None, None)
lib.fmi2Instantiate.restype = ctypes.c_void_p
c = ctypes.c_void_p(lib.fmi2Instantiate(b"x", 1, {guid.encode()!r}, b"", ctypes.byref(cb), 0, 0))
assert c.value
lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_double]
assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
assert lib.fmi2EnterInitializationMode(c) == 0 and lib.fmi2ExitInitializationMode(c) == 0
vr_v, vr_F = (ctypes.c_uint * 1)(9), (ctypes.c_uint * 1)(10)
val = (ctypes.c_double * 1)(1e-3)
for k in range(1000):
    assert lib.fmi2SetReal(c, vr_v, 1, val) == 0
    assert lib.fmi2DoStep(c, k * 1e-4, 1e-4, 1) == 0
assert lib.fmi2GetReal(c, vr_F, 1, val) == 0
print(repr(val[0]))
"""
    proc = subprocess.run([sys.executable, "-I", "-S", "-c", script], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    # sliding at 1 mm/s for 0.1 s: steady state F = g(v) + sigma2 v (sigma1 = 2000 was exported)
    Fc, Fs, vs, s2, v = 15.0, 35.0, 1.4e-3, 200.0, 1e-3
    assert float(proc.stdout) == pytest.approx(Fc + (Fs - Fc) * math.exp(-(v / vs) ** 2) + s2 * v, rel=1e-9)


def test_export_refuses_fmu_nodes_and_missing_c_models(tmp_path):
    from crawlerfeed.fmus.c_models import ExportError

    d = load_diagram(SCEN / "dual_drive.yaml")
    f = export_block(d.nodes["friction"].block, tmp_path / "fr.fmu", 2)
    with pytest.raises(ExportError, match="FMU nodes.*friction"):
        export_diagram(_diagram_with_fmus(tmp_path, {"friction": f}), tmp_path / "x.fmu")



def _screw_native(block, h, n_steps, scales):
    block.initialize(0.0)
    out = [list(block.y)]
    for k in range(n_steps):
        for i in range(3):
            block.u[i] = _signal(k * h, i, scales[i])
        block.do_step(k * h, h)
        out.append(list(block.y))
    return np.array(out)


def test_screw_fmu_rediscretised_at_another_step_is_near_the_exact_map(tmp_path, monkeypatch):
    """The dual drive's screw chain exported for 1e-4 s and run at 2e-4 s, where the C model
    computes its own expm, against the native block stepped with the 45-digit ZOH map at 2e-4 s
    (tests/data/golden). Measured over 200 steps, relative to each output's largest value:
    C FMU <= 2.0e-11 (v_table; 1.3e-12 theta_m), the Python block with scipy's map <= 4.0e-10
    (theta_m 2.5e-10); the earlier double-precision C expm was at 2.6e-8 (v_table)."""
    import crawlerfeed.blocks.screw_beam as sb

    DENSE = {"screw.stepping": "dense"}         # the dense ZOH map is what the golden file holds

    g = np.load(Path(__file__).parent / "data" / "golden" / "screw_expm_truth.npz")
    d = load_diagram(SCEN / "dual_drive_id1.yaml", DENSE)
    A, B, _ = d.nodes["screw"].block.state_space()
    # A depends on the BLAS kernels in its last bits (1.3e-16 of max|A|, tests/test_screw_beam.py):
    # far below what moves the exact map by the 1e-9 this test allows
    assert np.allclose(A, g["A"], rtol=0.0, atol=1e-14 * np.abs(g["A"]).max()) and np.array_equal(B, g["B"]), \
        "regenerate the golden map"
    h, n_steps, scales = float(g["h"]), 200, (0.5, 20.0, 5.0)   # N*m, N, N
    path = export_block(d.nodes["screw"].block, tmp_path / "screw.fmu", 2, 1e-4)
    n = A.shape[0]
    monkeypatch.setattr(sb, "zoh", lambda A_, B_, h_: (g["E"][:, :n].copy(), g["E"][:, n:].copy()))
    truth = _screw_native(load_diagram(SCEN / "dual_drive_id1.yaml", DENSE).nodes["screw"].block, h, n_steps, scales)
    monkeypatch.undo()
    scipy_run = _screw_native(load_diagram(SCEN / "dual_drive_id1.yaml", DENSE).nodes["screw"].block, h, n_steps, scales)
    native = d.nodes["screw"].block
    times = np.arange(n_steps + 1) * h
    sig = np.zeros(len(times), dtype=[("time", float)] + [(v.name, float) for v in native.inputs])
    sig["time"] = times
    for i, v in enumerate(native.inputs):
        sig[v.name] = [_signal(t, i, scales[i]) for t in times]
    res = fmpy.simulate_fmu(str(path), stop_time=n_steps * h, output_interval=h, input=sig)
    for j, v in enumerate(native.outputs):
        scale = np.max(np.abs(truth[:, j]))
        err_c = np.max(np.abs(res[v.name][1:] - truth[1:, j])) / scale
        err_py = np.max(np.abs(scipy_run[1:, j] - truth[1:, j])) / scale
        assert err_c < 1e-10, (v.name, err_c)
        assert err_c < err_py, (v.name, err_c, err_py)


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_off_grid_communication_step_warns_through_the_importers_logger(dual, fmi, capfd):
    """1.5e-4 s against the internal step 1e-4 s: the FMU returns fmiWarning once and calls
    the importer's logger with it (logging off: warnings are not debug output). fmpy's own
    logger prints it (a logger of the test's own is not passed: fmpy's logger proxy keeps a
    dangling pointer to it after the run, which the next FMI 2 run would call)."""
    fmpy.simulate_fmu(str(dual[fmi]), stop_time=1.5e-3, output_interval=1.5e-4)
    out = capfd.readouterr().out
    warned = [line for line in out.splitlines() if "not on the internal grid" in line]
    assert len(warned) == 1 and warned[0].startswith("[WARNING] communication point 0.00014999999999999999 s")


def test_the_off_grid_warning_reaches_a_crawlerfeed_run(dual, tmp_path):
    from crawlerfeed.fmus.fmu_errors import FMUWarning

    path = tmp_path / "d.yaml"
    path.write_text(f"experiment: {{stop: 1.5 ms, step: 0.15 ms}}\nnodes:\n  rig: {{fmu: {dual[2]}, isolate: false}}\n")
    with pytest.warns(FMUWarning, match=r"FMU node 'rig' \(dual2.fmu\): the FMU warns: communication point .* is not "
                      r"on the internal grid"):
        r = simulate(load_diagram(path))
    assert r.meta["status"] == "ok"


def test_lugre_fmu_output_timing_feedthrough_f_is_read_after_the_inputs_of_its_time(tmp_path):
    """F = sigma0 z + sigma1 dz/dt + sigma2 v depends on v directly (ModelStructure says so).
    fmpy reads F right after doStep(t, h), before it sets v(t+h): it records F(z(t+h), v(t)),
    which differs from F(z(t+h), v(t+h)) by dF/dv dv, proportional to the step; z agrees. A
    master honouring the declared feedthrough (this one) sets v(t+h) first: the native
    block's value. Both are the FMU's correct answers to the calls made; the second is F at t+h."""
    fmu = export_block(make_block("lugre", {}), tmp_path / "lugre.fmu", 2, 1e-4)
    diffs = []
    for h in (1e-4, 2e-4):
        n = int(round(0.02 / h))
        t = np.arange(n + 1) * h
        v = 2e-3 * np.sin(2 * math.pi * 20 * t)
        held = np.array(list(zip(np.repeat(t, 2)[1:], np.repeat(v, 2)[:-1])), dtype=[("time", float), ("v", float)])
        res = fmpy.simulate_fmu(str(fmu), stop_time=t[-1], output_interval=h, input=held, output=["F", "z"])
        b = make_block("lugre", {}, "n")
        b.initialize(0.0)
        stale, now, z = [], [], []
        for k in range(n):
            b.u[0] = v[k]
            b.do_step(k * h, h)
            stale.append(b.y[0])
            z.append(b.y[1])
            b.u[0] = v[k + 1]
            b.compute_outputs((k + 1) * h)
            now.append(b.y[0])
        m = min(len(res) - 1, n)
        assert np.max(np.abs(res["F"][1:m + 1] - np.array(stale[:m]))) < 1e-12 * 30  # |F| < 30 N: rounding
        assert np.max(np.abs(res["z"][1:m + 1] - np.array(z[:m]))) < 1e-18
        diffs.append(np.max(np.abs(np.array(now[:m]) - np.array(stale[:m]))))
    assert diffs[1] == pytest.approx(2 * diffs[0], rel=0.05)  # proportional to the step (measured 0.139 N at 1e-4 s)
    # this importer: the FMU node reads F after setting v(t+h), as the native block
    path = tmp_path / "d.yaml"
    path.write_text(f"""experiment: {{stop: 20 ms, step: 0.1 ms}}
nodes:
  v: {{type: sine, parameters: {{amplitude: 0.002, frequency: 20 Hz}}}}
  n: {{type: lugre}}
  f: {{fmu: {fmu}, isolate: false}}
connections: [v.y -> n.v, v.y -> f.v]
""")
    r = simulate(load_diagram(path))
    assert np.max(np.abs(r["f.F"] - r["n.F"])) < 1e-12 * 30 and np.max(np.abs(r["f.z"] - r["n.z"])) < 1e-18
