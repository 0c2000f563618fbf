"""The compiled engine against the Python engine: scenarios/dual_drive.yaml, --stop 10 s at
h = 1e-4 s (100,000 steps), recorded every millisecond as the scenario says.

Paired rounds: in each of --rounds rounds both engines run the same spec back to back (the
order alternating), and the medians of the wall times and of the per-round ratios are
reported, so that load on the machine moves both sides of a ratio alike; the Python
engine's CPU time is printed beside its wall time (on a loaded machine the process gets
part of a core: the CPU time is its cost) with the load average. The compiled side
is reported as a whole run (plan, packing, loading the cached library, stepping) and as the
time inside the C loop alone (meta loop_s); its library is built once before the rounds.

    python benchmarks/bench_engines.py [--stop 10] [--rounds 3] [--diagram FILE]

For where the time of the C loop goes: `--profile-steps N` runs N steps of the compiled
engine only, for callgrind (instruction counts, reproducible under load):

    valgrind --tool=callgrind --callgrind-out-file=cg.out python benchmarks/bench_engines.py \
        --profile-steps 2000 && callgrind_annotate cg.out | head -40
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from crawlerfeed.compiled import simulate
from crawlerfeed.diagram import load_spec

ROOT = Path(__file__).resolve().parents[1]


def timed(spec, engine: str) -> tuple[float, dict]:
    c0, t0 = time.process_time(), time.perf_counter()
    res = simulate(spec, engine=engine)
    wall = time.perf_counter() - t0
    return wall, dict(res.meta, cpu_s=time.process_time() - c0)


def rounds(spec, n: int) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {"python": [], "compiled": [], "loop": [], "ratio": [], "ratio_loop": [],
                                   "python_cpu": []}
    for k in range(n):
        order = ("python", "compiled") if k % 2 == 0 else ("compiled", "python")
        got = {e: timed(spec, e) for e in order}
        (py, py_meta), (c, meta) = got["python"], got["compiled"]
        out["python"].append(py)
        out["python_cpu"].append(py_meta["cpu_s"])
        out["compiled"].append(c)
        out["loop"].append(meta["loop_s"])
        out["ratio"].append(py / c)
        out["ratio_loop"].append(py / meta["loop_s"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diagram", default=str(ROOT / "scenarios" / "dual_drive.yaml"))
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--profile-steps", type=int, default=0)
    args = ap.parse_args()
    if args.profile_steps:
        spec = load_spec(args.diagram, experiment={"stop": args.profile_steps * 1e-4})
        simulate(spec, engine="compiled")
        return
    spec = load_spec(args.diagram, experiment={"stop": args.stop})
    steps, sim = spec.experiment.steps, spec.experiment.stop - spec.experiment.start
    t_first, _ = timed(spec, "compiled")   # builds (or finds) the library
    load0 = os.getloadavg()
    r = rounds(spec, args.rounds)
    load1 = os.getloadavg()
    med = {k: statistics.median(v) for k, v in r.items()}
    us = 1e6 / steps
    print(f"{Path(args.diagram).name}: {sim:g} s at h = {spec.experiment.step:g} s ({steps} steps), "
          f"{args.rounds} paired rounds, medians; load average {load0[0]:.2f} before, {load1[0]:.2f} after")
    print(f"  python engine    {med['python']:8.3f} s  {med['python'] * us:7.2f} us/step  "
          f"{sim / med['python']:7.1f}x real time (CPU {med['python_cpu']:.3f} s: {sim / med['python_cpu']:.1f}x)")
    print(f"  compiled (run)   {med['compiled']:8.3f} s  {med['compiled'] * us:7.2f} us/step  "
          f"{sim / med['compiled']:7.1f}x real time")
    print(f"  compiled (loop)  {med['loop']:8.3f} s  {med['loop'] * us:7.2f} us/step  "
          f"{sim / med['loop']:7.1f}x real time")
    print(f"  ratio python/compiled: {med['ratio']:.1f} (whole run), {med['ratio_loop']:.1f} (C loop alone)")
    print(f"  first compiled run (library build or cache look-up included): {t_first:.3f} s")


if __name__ == "__main__":
    main()
