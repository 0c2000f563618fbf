"""Wall time of 10 s of the single and dual drives at the default step, beside the reference.

The issue's target: the dual drive at least 10x faster than real time on one core (10 s
simulated in <= 1 s). For each shipped diagram (scenarios/single_drive.yaml,
scenarios/dual_drive.yaml) this runs crawlerfeed.master.simulate over --stop seconds at the
diagram's own step, best of --repeat, and reports wall time, CPU time of this process,
microseconds per step and the real-time factor (simulated s / wall s). Beside it, in the same
run, the monolithic stiff reference (crawlerfeed.reference.simulate_reference, Radau, its
default rtol 1e-8 / atol 1e-12) over --ref-window seconds (default: the same --stop). Radau
spends nearly all its work on the first second (break-away and start-up; the settled feed
lets it take long steps), so 10 s cost about what 1 s does. When the window is shorter than
--stop, its rate per simulated second and the linear extrapolation to --stop are printed,
labelled as such (an upper estimate, for the reason above). The co-simulation's gap to the
reference over the window is printed too.

The machine is shared: other jobs on its 2 cores inflate wall times, so every co-simulation
figure is the best of --repeat runs, and CPU time is shown as well.

    python benchmarks/bench_drives.py [--stop 10] [--repeat 3] [--ref-window S] [--profile]

--profile: cProfile of one --stop run of the dual drive, top functions by own time.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time
from pathlib import Path

import numpy as np

from crawlerfeed.diagram import load_diagram
from crawlerfeed.master import simulate
from crawlerfeed.reference import simulate_reference

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
DRIVES = ("single_drive", "dual_drive")
TARGET_S = 1.0          # dual drive, 10 s simulated


def time_cosim(path: Path, stop: float, repeat: int):
    best_wall, best_cpu, res = float("inf"), float("inf"), None
    for _ in range(repeat):
        d = load_diagram(path)                  # a fresh diagram: block setup is not timed
        c0, w0 = time.process_time(), time.perf_counter()
        res = simulate(d, stop=stop)
        best_wall = min(best_wall, time.perf_counter() - w0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best_wall, best_cpu, res


def time_reference(path: Path, window: float):
    d = load_diagram(path)
    c0, w0 = time.process_time(), time.perf_counter()
    ref = simulate_reference(d, stop=window)
    return time.perf_counter() - w0, time.process_time() - c0, ref


def gap(res, ref, window: float) -> str:
    n = len(ref.time)
    out = []
    for s in ref.signals:
        if not (s.endswith(".v_table") or s.endswith(".v_rail")):
            continue
        a = np.asarray(res[s][:n])
        assert np.allclose(res.time[:n], ref.time, atol=1e-12)
        out.append(f"{s} max |error| {np.max(np.abs(a - ref[s])):.2e} m/s "
                   f"(range {np.ptp(ref[s]):.2e} m/s)")
    return f"co-sim vs reference over {window:g} s: " + "; ".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=10.0, help="simulated seconds of the co-simulation")
    ap.add_argument("--repeat", type=int, default=3, help="co-simulation runs, best taken")
    ap.add_argument("--ref-window", type=float, default=None,
                    help="simulated seconds of the reference (default --stop; extrapolated if shorter)")
    ap.add_argument("--profile", action="store_true", help="cProfile the dual drive run")
    args = ap.parse_args()
    if args.ref_window is None:
        args.ref_window = args.stop

    print(f"co-simulation: crawlerfeed.master.simulate, {args.stop:g} s simulated, best of {args.repeat} "
          "(shared 2-core machine: wall times include other jobs; CPU = this process)")
    rows = {}
    for name in DRIVES:
        path = SCENARIOS / f"{name}.yaml"
        h = load_diagram(path).experiment.step
        wall, cpu, res = time_cosim(path, args.stop, args.repeat)
        steps = int(round(args.stop / h))
        rows[name] = (wall, res)
        print(f"  {name:12s} h = {h:g} s, {steps} steps: wall {wall:.3f} s, CPU {cpu:.3f} s, "
              f"{wall / steps * 1e6:.1f} us/step, real-time factor {args.stop / wall:.1f}x")

    print(f"reference: crawlerfeed.reference.simulate_reference (Radau, rtol 1e-8, atol 1e-12), "
          f"{args.ref_window:g} s simulated")
    for name in DRIVES:
        path = SCENARIOS / f"{name}.yaml"
        wall, cpu, ref = time_reference(path, args.ref_window)
        meta = ref.meta
        line = (f"  {name:12s} wall {wall:.2f} s, CPU {cpu:.2f} s ({meta.get('nfev')} evaluations, "
                f"{meta.get('njev')} Jacobians, {meta.get('nlu')} LU)")
        if args.ref_window < args.stop:
            rate = wall / args.ref_window
            est = rate * args.stop
            line += (f"; rate {rate:.2f} wall s per simulated s -> EXTRAPOLATED to {args.stop:g} s: "
                     f"~{est:.0f} s, ~{est / rows[name][0]:.0f}x the co-simulation")
        else:
            line += f"; {wall / rows[name][0]:.0f}x the co-simulation"
        print(line)
        print(f"    {gap(rows[name][1], ref, args.ref_window)}")

    dual = rows["dual_drive"][0] * 10.0 / args.stop
    verdict = "met" if dual <= TARGET_S else "NOT met"
    print(f"target: dual drive 10 s simulated in <= {TARGET_S:g} s wall: {dual:.3f} s -> {verdict}")

    if args.profile:
        d = load_diagram(SCENARIOS / "dual_drive.yaml")
        pr = cProfile.Profile()
        pr.enable()
        simulate(d, stop=args.stop)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(12)
        print(f"cProfile, dual drive {args.stop:g} s (profiling overhead included):")
        print("\n".join(line for line in s.getvalue().splitlines() if line.strip())[:4000])


if __name__ == "__main__":
    main()
