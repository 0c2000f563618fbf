"""Start-up and whole-process overhead against a bare `python -c "import numpy"`.

    python benchmarks/bench_startup.py [--rounds 7] [--diagram scenarios/dual_drive.yaml]
                                       [--what check|run|both] [--stop 10] [--memo warm|cold|arrays-cold]

Whole processes, paired (benchmarks/_paired.py): in each round `crawlerfeed check DIAGRAM`
(and/or `crawlerfeed run DIAGRAM --stop 10 --engine compiled -o out.npz`) and a bare
interpreter importing numpy run back to back, order alternating. Printed: the median of
the per-round ratios (targets: check <= 3, run <= simulation + 3 x numpy), their spread and
the load average, so that a noisy run shows as such. Bytecode is cached as in an installed
package (see ENV below), unless --no-bytecode. For `run` the simulation time is that
of the same run inside one process (crawlerfeed.compiled.simulate on a planned spec, the
library built beforehand), measured in the same round: the overhead is (process -
simulation) / numpy.

--memo: what the command finds remembered (crawlerfeed/memo.py). warm (the default): the
user's store as the warm-up round left it, what a user's second command finds. cold: an empty
store for every process (units through pint, derived sets, the stability verdict and the
linear algebra all computed: a first command). arrays-cold: a store with everything but the
linear algebra (crawlerfeed/linalg_cache.py), as after an upgrade of scipy.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _paired import paired  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "crawlerfeed.cli"]


# Bytecode as an installed package has it: written once (the warm-up round) under a prefix
# outside the checkout, read after. PYTHONDONTWRITEBYTECODE=1 in the environment would make
# every process compile the project's ~60 modules again (0.2-0.5 s on a loaded machine);
# --no-bytecode measures that case.
ENV = dict(os.environ)
MEMO_TEMPLATE = Path()


def _process(cmd: list[str], memo: str = "warm"):
    def side():
        env = ENV
        if memo != "warm":
            where = Path(tempfile.mkdtemp(prefix="crawlerfeed-bench-memo-"))
            if memo == "arrays-cold":   # every store the warm-up left, but the linear algebra's
                shutil.copytree(MEMO_TEMPLATE, where, dirs_exist_ok=True, ignore=shutil.ignore_patterns("arrays"))
            env = {**ENV, "CRAWLERFEED_MEMO": str(where)}
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
        elapsed = time.perf_counter() - t0
        if memo != "warm":
            shutil.rmtree(where, ignore_errors=True)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
        return elapsed
    return side


def _simulation(diagram: str, stop: float):
    from crawlerfeed.compiled import simulate
    from crawlerfeed.diagram import load_spec

    spec = load_spec(ROOT / diagram, experiment={"stop": stop})
    simulate(spec, engine="compiled")  # the library built once, as a cached run finds it

    def side():
        t0 = time.perf_counter()
        simulate(spec, engine="compiled")
        return time.perf_counter() - t0
    return side


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--diagram", default="scenarios/dual_drive.yaml")
    ap.add_argument("--what", choices=("check", "run", "both"), default="both")
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--no-bytecode", action="store_true", help="keep PYTHONDONTWRITEBYTECODE as it is set")
    ap.add_argument("--memo", choices=("warm", "cold", "arrays-cold"), default="warm",
                    help="what each command finds remembered (see the module's docstring)")
    a = ap.parse_args()
    global MEMO_TEMPLATE
    if a.memo == "arrays-cold":   # the stores of one check and one run, without the linear algebra
        MEMO_TEMPLATE = Path(tempfile.mkdtemp(prefix="crawlerfeed-bench-memo-template-"))
        for cmd in (["check", a.diagram], ["run", a.diagram, "--stop", "0.01", "--engine", "compiled", "--quiet"]):
            subprocess.run(CLI + cmd, cwd=ROOT, capture_output=True, env={**ENV, "CRAWLERFEED_MEMO": str(MEMO_TEMPLATE)},
                           check=True)
    if not a.no_bytecode:
        ENV.pop("PYTHONDONTWRITEBYTECODE", None)
        ENV["PYTHONPYCACHEPREFIX"] = str(Path(tempfile.gettempdir()) / f"crawlerfeed-bench-pycache-{os.getuid()}")
    print(f"bytecode: {'as the environment says' if a.no_bytecode else 'cached under ' + ENV['PYTHONPYCACHEPREFIX']}"
          f" (PYTHONDONTWRITEBYTECODE={os.environ.get('PYTHONDONTWRITEBYTECODE', 'unset')} here)")
    numpy = _process([sys.executable, "-c", "import numpy"])
    load0 = os.getloadavg()[0]
    if a.what in ("check", "both"):
        res = paired({"check": _process(CLI + ["check", a.diagram], a.memo), "numpy": numpy}, rounds=a.rounds)
        print(res.line("check", "numpy", f"crawlerfeed check {a.diagram} / python -c 'import numpy'"))
        print(f"  medians: check {res.median('check'):.3f} s, numpy {res.median('numpy'):.3f} s")
    if a.what in ("run", "both"):
        with tempfile.TemporaryDirectory() as tmp:
            out = str(Path(tmp) / "run.npz")
            run = _process(CLI + ["run", a.diagram, "--stop", repr(a.stop), "--engine", "compiled", "-o", out], a.memo)
            res = paired({"run": run, "numpy": numpy, "sim": _simulation(a.diagram, a.stop)}, rounds=a.rounds)
        over = [(r - s) / n for r, s, n in zip(res.times["run"], res.times["sim"], res.times["numpy"])]
        print(f"(crawlerfeed run --stop {a.stop:g} --engine compiled - simulation) / numpy = "
              f"{statistics.median(over):.3f} (median of {len(over)} paired rounds; min {min(over):.3f}, "
              f"max {max(over):.3f})")
        print(f"  medians: run {res.median('run'):.3f} s, simulation in-process {res.median('sim'):.3f} s, "
              f"numpy {res.median('numpy'):.3f} s")
    if a.memo == "arrays-cold":
        shutil.rmtree(MEMO_TEMPLATE, ignore_errors=True)
    print(f"memo: {a.memo}")
    print(f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
