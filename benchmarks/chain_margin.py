"""Chain-mode margin over the ranges of the damping mechanisms (docs/identification-damping.md).

Run:  python benchmarks/chain_margin.py [--jobs 2]

For each corner of (pre-sliding stiffness sigma0 of both LuGre contacts, the screw's modal
damping zeta) and each drive setting (the first identified set; a stiff-servo, large-stiction
candidate of the kind T1 + T3 need; the identified set of identification 4), the growth rate [1/s] of the least-damped eigenvalue above
50 Hz over 16 feeds from 0.1 to 10 mm/s, single and dual drive (crawlerfeed.paper.axis_params.margin).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SINGLE, DUAL = str(ROOT / "scenarios" / "single_drive.yaml"), str(ROOT / "scenarios" / "dual_drive.yaml")
SETTINGS = {
    "first identified set (f_v 1.25 Hz, Fs_A 35 N, vs_A 1.8, Fs_B 25 N, vs_B 0.8 mm/s)":
        dict(f_v=1.25, Fs_A=35.0, vs_A=1.8e-3, Fs_B=25.0, vs_B=0.8e-3, K_pp=2.0),
    "stiff candidate (f_v 4 Hz, Fs_A 80 N, vs_A 1.5, Fs_B 50 N, vs_B 1.0 mm/s)":
        dict(f_v=4.0, Fs_A=80.0, vs_A=1.5e-3, Fs_B=50.0, vs_B=1.0e-3, K_pp=2.0),
    "identified set (identification 4: f_v 4.67 Hz, K_pp 4.17 1/s, Fs_A 88.8 N, vs_A 1.94, Fs_B 69.9 N, vs_B 1.12 mm/s)":
        dict(f_v=4.670291, K_pp=4.173063, Fs_A=88.77753, vs_A=1.936778e-3, Fs_B=69.88702, vs_B=1.124670e-3),
}
SIGMA0 = (1e6, 3.16e6, 1e7)  # N/m
ZETA = (0.01, 0.022, 0.05)


def one(path, changes):
    from crawlerfeed.paper.axis_params import margin, overrides

    return margin(path, overrides(path, changes))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    tasks = []
    for (name, s), s0, z in itertools.product(SETTINGS.items(), SIGMA0, ZETA):
        ch = dict(s, sigma0_A=s0, sigma0_B=s0, zeta=z)
        for drive, path in (("single", SINGLE), ("dual", DUAL)):
            tasks.append((name, s0, z, drive, path, ch if drive == "dual" else
                          {k: v for k, v in ch.items() if not k.endswith("_B")}))
    with ProcessPoolExecutor(args.jobs) as ex:
        res = list(ex.map(one, [t[4] for t in tasks], [t[5] for t in tasks]))
    print("| setting | sigma0 [N/m] | zeta | drive | worst chain growth [1/s] | at [mm/s] | f [Hz] | unstable at [mm/s] |")
    print("|---|---|---|---|---|---|---|---|")
    for (name, s0, z, drive, _, _), r in zip(tasks, res):
        print(f"| {name} | {s0:.3g} | {z:g} | {drive} | {r['growth']:+.2f} | {r['speed'] * 1e3:.3g} | "
              f"{r['frequency_hz']:.1f} | {', '.join(f'{v:g}' for v in r['unstable_mm_s']) or '-'} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
