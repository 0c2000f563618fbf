"""Accuracy per cost on the LuGre stick-slip rig (tests/data/stick_slip.yaml, 20 s): the
compiled engine with second-order extrapolation against scipy's LSODA at rtol 1e-6, side by
side in paired rounds (benchmarks/_paired.py), with plain compiled runs for context.

Every side is one whole call that a user makes: ``simulate(spec, ...)`` for the compiled
engine (planning, packing, the C loop and the Result; the shared library already built by
the untimed warm-up round and found again), ``simulate_reference(spec, method="LSODA")`` for
the solver (assembling the ODE, the solve and the Result), both on the same output grid
(1 ms, 20001 rows) from the same loaded Spec. Errors are against Radau at rtol 1e-11 (atol
1e-14) on that grid: of the peak velocity max|body.v| (the rig's figure of merit) and of
the whole trajectory, both relative to the true peak.

    python benchmarks/bench_accuracy.py [--rounds 7] [--stop 20]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from crawlerfeed.diagram import load_spec
from crawlerfeed.reference import simulate_reference
from crawlerfeed.run import simulate

try:
    from _paired import paired
except ImportError:   # run as a module from the repository root
    from benchmarks._paired import paired

RIG = Path(__file__).resolve().parents[1] / "tests" / "data" / "stick_slip.yaml"
GRID = 1e-3   # s: the output interval of every side


def sides(spec) -> dict:
    """name -> callable returning (seconds, result) of one whole run."""
    def compiled(h, order):
        def run():
            res = simulate(spec, engine="compiled", step=h, output_interval=GRID, coupling={"extrapolation": order})
            return None, res
        return run

    def lsoda():
        return None, simulate_reference(spec, method="LSODA", rtol=1e-6, atol=1e-9, output_interval=GRID)

    return {"LSODA rtol 1e-6": lsoda,
            "compiled, extrapolation 2, h 2e-4": compiled(2e-4, 2),
            "compiled, extrapolation 2, h 1e-4": compiled(1e-4, 2),
            "compiled, plain, h 1e-4": compiled(1e-4, 0),
            "compiled, plain, h 1e-5": compiled(1e-5, 0)}


def errors(res, truth) -> tuple[float, float]:
    """(peak error, trajectory error) of body.v relative to the true peak."""
    v, ref = res["body.v"], truth["body.v"]
    peak = np.max(np.abs(ref))
    return abs(np.max(np.abs(v)) - peak) / peak, float(np.max(np.abs(v - ref)) / peak)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--stop", type=float, default=20.0, help="s (default: the rig's 20 s)")
    args = ap.parse_args()
    spec = load_spec(RIG, experiment={"stop": args.stop})
    truth = simulate_reference(spec, method="Radau", rtol=1e-11, atol=1e-14, output_interval=GRID)
    load0 = os.getloadavg()
    res = paired(sides(spec), rounds=args.rounds)
    load1 = os.getloadavg()
    base = "LSODA rtol 1e-6"
    print(f"stick-slip rig, {args.stop:g} s, output every {GRID:g} s; errors of body.v against Radau rtol 1e-11, "
          "relative to the true peak")
    print(f"{'side':36s} {'peak err':>9s} {'traj err':>9s} {'median s':>9s} {'/ LSODA (min-max)':>22s}")
    for name in res.times:
        r = res.ratios(name, base)
        pe, te = errors(res.extra[name][-1], truth)
        print(f"{name:36s} {pe:9.2e} {te:9.2e} {res.median(name):9.4f} "
              f"{res.ratio(name, base):8.3f} ({min(r):.3f}-{max(r):.3f})")
    print(res.line("compiled, extrapolation 2, h 2e-4", base, "compiled order 2 (h 2e-4) / LSODA 1e-6"))
    print(f"load average (1 min) {load0[0]:.2f} before, {load1[0]:.2f} after; {os.cpu_count()} processors")


if __name__ == "__main__":
    main()
