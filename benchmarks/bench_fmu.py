"""FMU costs: (a) an FMU node's cost per communication step, (b) the exported dual drive run by
fmpy against the native master, all in the same run.

(a) The exported LuGre FMU (FMI 2, C) as a node: per communication step it sets its input,
    calls doStep and gets its outputs (FMUBlock.do_step: one foreign call to
    c/cf_fmu_step.c, which makes the three FMI calls and the non-finite check in C; or,
    without a C compiler, three ctypes calls). Measured, best of --repeat:
      - FMUBlock.do_step in a loop (the node alone), and the same with three ctypes calls;
      - inside our master: a diagram [constant -> FMU node] minus the same diagram without
        the node, per step (the node's step plus the master's gathering of its input);
      - fmpy's high-level FMU2Slave calls on the same FMU (setReal, doStep, getReal);
    and for contrast the raw ctypes floor (fmi2DoStep alone) and a pythonfmu FMU (Python
    inside the FMU) through FMUBlock. Target: <= 5 us per FMU step in the master.
(b) scenarios/dual_drive.yaml exported as one FMU (export_diagram), run by fmpy.simulate_fmu
    (communication step = output interval = 1e-4 s, recording every step) and by the native
    master (same step, recording every step too, and at the scenario's 1 ms) over the same
    simulated time; prints wall times, their ratio, and the largest difference.

    python benchmarks/bench_fmu.py [--steps N] [--repeat R] [--stop T]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from crawlerfeed.diagram import load_diagram
from crawlerfeed.fmus.diagram_export import export_diagram
from crawlerfeed.fmus.export import export_block, make_block
from crawlerfeed.fmus import fmu_block
from crawlerfeed.fmus.fmu_block import FMUBlock
from crawlerfeed.master import simulate

ROOT = Path(__file__).resolve().parents[1]
H = 1e-4

def best(fn, repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def node_loop(block: FMUBlock, steps: int) -> float:
    block.initialize(0.0)
    u = block.u
    step = block.do_step
    t0 = time.perf_counter()
    for k in range(steps):
        u[0] = 1e-3
        step(k * H, H)
    dt = time.perf_counter() - t0
    block.terminate()
    return dt


def fmpy_loop(path: Path, steps: int) -> float:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vin, vout = [vr["v"]], [vr["F"], vr["z"]]
    t0 = time.perf_counter()
    for k in range(steps):
        fmu.setReal(vin, [1e-3])
        fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        fmu.getReal(vout)
    dt = time.perf_counter() - t0
    fmu.terminate()
    fmu.freeInstance()
    return dt


def raw_dostep_loop(block: FMUBlock, steps: int) -> float:
    block.initialize(0.0)
    f, comp = block._step, block._comp
    t0 = time.perf_counter()
    for k in range(steps):
        f(comp, k * H, H, 1)
    dt = time.perf_counter() - t0
    block.terminate()
    return dt


def master_per_step(tmp: Path, fmu: Path | None, steps: int, repeat: int) -> float:
    node = f"  friction: {{fmu: {fmu}}}\nconnections: [v.y -> friction.v]\n" if fmu else ""
    text = (f"experiment: {{stop: {steps * H} s, step: {H} s, output_interval: {1000 * H} s}}\n"
            f"nodes:\n  v: {{type: constant, parameters: {{value: 0.001}}}}\n{node}record: [v.y]\n")
    path = tmp / ("with_fmu.yaml" if fmu else "without.yaml")
    path.write_text(text)
    d = load_diagram(path)
    return best(lambda: simulate(d).meta["wall_s"], repeat) / steps


def part_a(tmp: Path, steps: int, repeat: int) -> None:
    lugre = make_block("lugre", {})
    path = export_block(lugre, tmp / "lugre.fmu", 2, H)
    block = FMUBlock("friction", path)
    us = 1e6 / steps
    node = best(lambda: node_loop(block, steps), repeat) * us
    helper, fmu_block.step_helper = fmu_block.step_helper, lambda: None
    try:  # the same node without the one-call helper: set, doStep, get as three ctypes calls
        three = best(lambda: node_loop(FMUBlock("friction3", path), steps), repeat) * us
    finally:
        fmu_block.step_helper = helper
    raw = best(lambda: raw_dostep_loop(block, steps), repeat) * us
    in_master = (master_per_step(tmp, path, steps, repeat) - master_per_step(tmp, None, steps, repeat)) * 1e6
    high = best(lambda: fmpy_loop(path, steps), repeat) * us
    # the native Python LuGre block for comparison
    lugre.initialize(0.0)
    t0 = time.perf_counter()
    for k in range(steps):
        lugre.u[0] = 1e-3
        lugre.do_step(k * H, H)
    native = (time.perf_counter() - t0) * us
    print(f"(a) cost per communication step, exported LuGre FMU (FMI 2, C), {steps} steps, best of {repeat}:")
    print(f"    FMU node in our master (set input, doStep, get outputs, gathering): {in_master:6.2f} us"
          f"   target <= 5 us: {'met' if in_master <= 5 else 'NOT met'}")
    print(f"    FMUBlock.do_step alone (set input, doStep, get 2 outputs, check):   {node:6.2f} us")
    print(f"    FMUBlock.do_step as three ctypes calls (no C compiler for the helper): {three:6.2f} us")
    print(f"    fmpy FMU2Slave setReal + doStep + getReal (same FMU, same run):      {high:6.2f} us"
          f"   ({high / node:.1f}x the node)")
    print(f"    raw ctypes fmi2DoStep alone (floor):                                 {raw:6.2f} us")
    print(f"    native Python lugre block do_step (for comparison):                  {native:6.2f} us")
    try:
        import pythonfmu  # noqa: F401
    except ImportError:
        print("    pythonfmu not installed: no Python-inside FMU for contrast")
        return
    script = ROOT / "tests" / "data" / "pythonfmu" / "Lag.py"
    proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        print(f"    pythonfmu build failed: {proc.stderr.strip()[:200]}")
        return
    lag = FMUBlock("lag", tmp / "Lag.fmu")
    n = max(1000, steps // 10)
    py = best(lambda: node_loop(lag, n), repeat) * 1e6 / n
    print(f"    pythonfmu FMU (Python inside) through FMUBlock.do_step:             {py:6.2f} us")


def part_b(tmp: Path, stop: float, repeat: int) -> None:
    import fmpy

    scen = ROOT / "scenarios" / "dual_drive.yaml"
    path = export_diagram(scen, tmp / "dual.fmu", 2)
    d = load_diagram(scen)
    fm_s, res = None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = fmpy.simulate_fmu(str(path), stop_time=stop, output_interval=H)
        dt = time.perf_counter() - t0
        if fm_s is None or dt < fm_s:
            fm_s, res = dt, r
    nat_s, ref = None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = simulate(d, stop=stop, output_interval=H)
        dt = time.perf_counter() - t0
        if nat_s is None or dt < nat_s:
            nat_s, ref = dt, r
    nat_ms = best(lambda: _timed(lambda: simulate(d, stop=stop)), repeat)
    err = max(float(np.max(np.abs(res[s] - ref[s])) / max(np.max(np.abs(ref[s])), 1e-300)) for s in d.record)
    steps = int(round(stop / H))
    print(f"(b) dual drive, {stop:g} s simulated ({steps} steps of {H:g} s), best of {repeat}:")
    print(f"    exported dual-drive FMU in fmpy.simulate_fmu (records every step): {fm_s:7.3f} s"
          f"  ({fm_s / steps * 1e6:.1f} us/step)")
    print(f"    native master, recording every step:                               {nat_s:7.3f} s"
          f"  ({nat_s / steps * 1e6:.1f} us/step)")
    print(f"    native master, recording every 1 ms (the scenario's interval):     {nat_ms:7.3f} s")
    print(f"    ratio fmpy FMU / native (same recording) = {fm_s / nat_s:.2f};"
          f" largest difference of the {len(d.record)} recorded signals = {err:.2g} (relative)")


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000, help="steps for (a)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--stop", type=float, default=2.0, help="simulated seconds for (b)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        part_a(Path(tmp), args.steps, args.repeat)
        part_b(Path(tmp), args.stop, args.repeat)


if __name__ == "__main__":
    main()
