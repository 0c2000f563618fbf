"""Whole `crawlerfeed critical-speed` and `crawlerfeed reproduce` processes: the seeded search
(the default, --search auto) against the full quadrisection of 0.5-5 mm/s (--search full).

    python benchmarks/bench_critical.py [--rounds 3] [--what critical|reproduce|both]

Each round runs the sides back to back in alternating order (benchmarks/_paired.py) as whole
processes, with the Hopf cross-check (the default): the critical speed of each drive seeded
and full, and `reproduce` into a fresh folder. Printed: the median wall time of each side with
its spread, the paired ratio seeded / full, the brackets each found (the seeded must hold the
boundary the full search brackets: the two intervals overlap), and the load average before and
after (targets: critical-speed <= 3 s, reproduce <= 10 s, on the idle 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _paired import paired  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "crawlerfeed.cli"]


def critical(drive: str, search: str, found: dict):
    def side():
        cmd = CLI + ["critical-speed", f"scenarios/{drive}_drive.yaml", "--json", "--quiet", "--search", search]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if proc.returncode:
            raise SystemExit(f"{' '.join(cmd)} failed: {proc.stderr[-2000:]}")
        out = json.loads(proc.stdout)
        found[(drive, search)] = out["bracket_mm_s"], len(out["runs"]), out["search"]["kind"]
        return None
    return side


def reproduce():
    def side():
        with tempfile.TemporaryDirectory(prefix="crawlerfeed-bench-repro-") as tmp:
            proc = subprocess.run(CLI + ["reproduce", "-o", tmp, "--quiet"], cwd=ROOT, capture_output=True, text=True)
            if proc.returncode:
                raise SystemExit(f"reproduce failed: {proc.stderr[-2000:]}")
        return None
    return side


def spread(ts: list[float]) -> str:
    return f"{statistics.median(ts):.2f} s (min {min(ts):.2f}, max {max(ts):.2f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--what", choices=("critical", "reproduce", "both"), default="both")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()}")
    found: dict = {}
    if args.what in ("critical", "both"):
        for drive in ("single", "dual"):
            res = paired({"seeded": critical(drive, "auto", found), "full": critical(drive, "full", found)},
                         rounds=args.rounds)
            print(f"{drive}: seeded {spread(res.times['seeded'])}, full {spread(res.times['full'])}; "
                  + res.line("seeded", "full"))
            for s in ("auto", "full"):
                (a, b), n, kind = found[(drive, s)]
                print(f"  {kind:6s} bracket {a:.4f}-{b:.4f} mm/s, {n} runs at the final length")
            (a1, b1), (a2, b2) = found[(drive, "auto")][0], found[(drive, "full")][0]
            print(f"  the two brackets {'overlap' if max(a1, a2) < min(b1, b2) else 'DO NOT OVERLAP'}")
    if args.what in ("reproduce", "both"):
        res = paired({"reproduce": reproduce()}, rounds=args.rounds)
        print(f"reproduce: {spread(res.times['reproduce'])}")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
