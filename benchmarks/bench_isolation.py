"""The cost of FMU isolation: an FMU node stepped in a worker process (fmus/isolated.py)
against fmpy.simulate_fmu on the same FMU and steps in this process, and against the same
node in the master's process, per communication step.

Two FMUs: the exported LuGre block (FMI 2, C; a cheap doStep, so the worst case for the
ratio) and a pythonfmu Lag (Python inside the FMU, a costly doStep). For each, the diagram
[constant -> FMU node] is run by the master with `isolate: false` and `isolate: true`, and
fmpy.simulate_fmu runs the FMU with its input held at the same value: the three sides
interleaved round after round (benchmarks/_paired.py), the ratios the medians of the
per-round ratios with their spread. The load average is printed before and after.

``--profile`` adds where an isolated step's time goes: the channel's bare round trip (no
FMU) with the waiting side spinning only, sleeping on the futex only, and as shipped
(brief adaptive spin, then the futex); how the master's waits ended (answered during the
spin, or after sleeping); and the CPU time per step of the master and of the worker, user
and kernel, beside the wall time (the rest is time spent waiting for a processor), and the
part of the master's CPU spent by its other threads. One of those can take the worker's
processor: OpenBLAS's pool, which a fork shuts down and the next change of its thread count
(the loader's one-thread section, crawlerfeed/blas.py) starts again, spins some 0.1 s of CPU
before it sleeps; `OPENBLAS_NUM_THREADS=1` runs without it.

    python benchmarks/bench_isolation.py [--steps N] [--pairs P] [--profile]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fmpy  # noqa: E402
from _paired import paired  # noqa: E402  (benchmarks/ is on the path)

from crawlerfeed.diagram import load_diagram  # noqa: E402
from crawlerfeed.fmus.export import export_block, make_block  # noqa: E402
from crawlerfeed.master import simulate  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
H = 1e-4

DIAGRAM = """\
experiment: {{stop: {stop} s, step: {h} s}}
nodes:
  src: {{type: constant, parameters: {{value: {u}}}}}
  f: {{fmu: {fmu}, isolate: {isolate}{params}}}
connections: [src.y -> f.{inp}]
record: [f.{out}]
"""


def load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def run_diagram(path: Path, steps: int, probe=None) -> float:
    """Wall seconds per step of one run (the master's own measure, without loading)."""
    d = load_diagram(path)
    if probe is not None:
        probe(d, "before")
    r = simulate(d)
    if probe is not None:
        probe(d, "after")
    for node in d.nodes.values():
        getattr(node.block, "close", lambda: None)()
    return r.meta["wall_s"] / steps


def fmpy_per_step(fmu: Path, inp: str, out: str, u: float, params: str, steps: int) -> float:
    """fmpy.simulate_fmu over the same steps, its input held at u (a start value)."""
    start = {inp: u}
    if "T: 0.05" in params:
        start["T"] = 0.05
    t0 = time.perf_counter()
    fmpy.simulate_fmu(str(fmu), stop_time=steps * H, step_size=H, output_interval=H, start_values=start,
                      output=[out])
    return (time.perf_counter() - t0) / steps


def measure(tmp: Path, label: str, fmu: Path, inp: str, out: str, u: float, params: str,
            steps: int, pairs: int) -> dict[str, Path]:
    paths = {}
    for isolate in ("false", "true"):
        paths[isolate] = tmp / f"{label.split()[0]}-{isolate}.yaml"
        paths[isolate].write_text(DIAGRAM.format(stop=steps * H, h=H, u=u, fmu=fmu, isolate=isolate,
                                                 params=params, inp=inp, out=out))
    res = paired({"fmpy": lambda: fmpy_per_step(fmu, inp, out, u, params, steps),
                  "in-process": lambda: run_diagram(paths["false"], steps),
                  "isolated": lambda: run_diagram(paths["true"], steps)}, rounds=pairs, warmup=1)
    med = res.median
    added = statistics.median(b - a for a, b in zip(res.times["in-process"], res.times["isolated"]))
    print(f"{label}: per step fmpy {med('fmpy') * 1e6:.2f} us, in-process {med('in-process') * 1e6:.2f} us, "
          f"isolated {med('isolated') * 1e6:.2f} us (isolation adds {added * 1e6:.2f} us)")
    print("   " + res.line("isolated", "fmpy"))
    print("   " + res.line("in-process", "fmpy"))
    return paths


# ------------------------------------------------------------------ the profile
def _null_round_trips(n: int, spin_ns: int | None) -> tuple[float, float, list[int]]:
    """The channel with a worker that only answers: (median, mean) µs per round trip and the
    master's waits. spin_ns None: as shipped; else a fixed spin of spin_ns on every wait."""
    from crawlerfeed.fmus import shm_channel as sc

    saved = sc.SPIN_MAX_NS, sc.SPARE_SPIN_NS, sc.SPIN_MIN_NS, sc.PROBE_NS, sc.Channel.peer_aware
    if spin_ns is not None:
        sc.SPIN_MAX_NS = sc.SPARE_SPIN_NS = sc.SPIN_MIN_NS = sc.PROBE_NS = spin_ns
        sc.Channel.peer_aware = False
    try:
        ch = sc.Channel()
        ch.ports(1, 1)
        if spin_ns is not None:
            ch.spin = spin_ns
        pid = os.fork()
        if pid == 0:  # the worker: answer y = u + 1 until op 0
            last = 0
            while True:
                seq = ch.next_request(last, 1.0)
                if seq is None:
                    continue
                last = seq
                ch.y[0] = ch.u[0] + 1.0
                ch.reply(seq, 0)
                if ch.op.value == 0:
                    os._exit(0)
        times, u = [], [1.0]
        t_all = time.perf_counter_ns()
        for _ in range(n):
            t0 = time.perf_counter_ns()
            seq = ch.post(1, 0.0, 0.0, u)
            while not ch.answered(seq, 0.05):
                pass
            times.append(time.perf_counter_ns() - t0)
        mean = (time.perf_counter_ns() - t_all) / n / 1e3
        seq = ch.post(0, 0.0, 0.0, u)
        ch.answered(seq, 1.0)
        os.waitpid(pid, 0)
        return statistics.median(times) / 1e3, mean, list(ch.waits)
    finally:
        sc.SPIN_MAX_NS, sc.SPARE_SPIN_NS, sc.SPIN_MIN_NS, sc.PROBE_NS, sc.Channel.peer_aware = saved


def _waits(w: list[int]) -> str:
    return f"{w[0]} answered at once, {w[1]} during the spin, {w[2]} slept after a spin, {w[3]} slept at once"


def _proc_cpu(pid: int) -> tuple[float, float]:
    """(user, kernel) CPU seconds of process pid (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    tick = os.sysconf("SC_CLK_TCK")
    return int(fields[11]) / tick, int(fields[12]) / tick


def _other_threads_cpu() -> float:
    """CPU seconds of this process's threads but the calling one (BLAS pools, the output drains)."""
    me, total = str(threading.get_native_id()), 0.0
    tick = os.sysconf("SC_CLK_TCK")
    for tid in os.listdir("/proc/self/task"):
        if tid != me:
            try:
                fields = Path(f"/proc/self/task/{tid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


def profile(path: Path, steps: int) -> None:
    print(f"profile ({load()}):")
    n = min(steps, 20000)
    for label, spin in (("always spin (1 ms budget)", 1_000_000), ("futex only (no spin)", 0), ("as shipped", None)):
        med, mean, waits = _null_round_trips(n, spin)
        print(f"  bare round trip, {label:24}: median {med:6.2f} us, mean {mean:6.2f} us; master's waits: "
              f"{_waits(waits)}")
    seen = {}

    def probe(d, when):
        block = d.nodes["f"].block
        pid = block._proc.pid
        me = resource.getrusage(resource.RUSAGE_SELF)
        seen[when] = (time.perf_counter(), me.ru_utime, me.ru_stime, *_proc_cpu(pid), _other_threads_cpu(),
                      list(block._chan.waits))

    wall_step = run_diagram(path, steps, probe)
    b, a = seen["before"], seen["after"]
    per = [(a[i] - b[i]) / steps * 1e6 for i in range(6)]
    waits = _waits([x - y for x, y in zip(a[6], b[6])])
    print(f"  isolated FMU step: wall {wall_step * 1e6:.2f} us; CPU per step: master {per[1]:.2f} user + "
          f"{per[2]:.2f} kernel (of which its other threads {per[5]:.2f}), worker {per[3]:.2f} user + {per[4]:.2f} kernel (clock ticks: +-{1e6 / steps / 100:.2f}); "
          f"master's waits: {waits}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--profile", action="store_true", help="where an isolated step's time goes")
    args = ap.parse_args()
    print(f"{os.cpu_count()} processors, {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        lugre = export_block(make_block("lugre", {}), tmp / "lugre.fmu", 2, H)
        paths = measure(tmp, "lugre (C)", lugre, "v", "F", 1e-3, "", args.steps, args.pairs)
        if args.profile:
            profile(paths["true"], args.steps)
        proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f",
                               str(ROOT / "tests" / "data" / "pythonfmu" / "Lag.py"), "-d", str(tmp)],
                              capture_output=True, text=True)
        if proc.returncode == 0:
            measure(tmp, "Lag (Python)", tmp / "Lag.fmu", "u", "y", 1.0, ", parameters: {T: 0.05}",
                    args.steps // 4, args.pairs)
        else:
            print("pythonfmu build failed; only the C FMU measured:", proc.stderr.strip()[-300:])
    print(load())


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)  # past PythonFMU's binary, unsafe at a normal exit (see fmu_block.loaded_unsafe_at_exit)
