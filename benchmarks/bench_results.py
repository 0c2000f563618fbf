"""Cost of writing a result table beside the run that produced it (targets: .npz and .mat at
most 10 % of a compiled run, CSV at most 50 %).

The single drive (scenarios/single_drive.yaml: LuGre friction on the table, 8 recorded
signals) for 20 s at h = 1e-4 s, recorded every step: 200,001 rows of 9 columns. Each round
runs it once with the compiled engine (--engine; the whole run, planning and recording
included) and writes the table as CSV with the compiled writer (fmus/c/cf_csv.c, what
Result.write uses when the compiled engine is installed), as CSV with crawlerfeed.floatfmt
(the numpy writer, the fallback: the same bytes), as CSV with pyarrow.csv when pyarrow is
installed (its own number format, for comparison), as .npz and as .mat; the sides interleave
(benchmarks/_paired.py) and each ratio is the median over rounds of write / run. The load
average is printed: the machine may be shared.

    python benchmarks/bench_results.py [--rounds R] [--stop S] [--engine compiled|python]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from _paired import paired  # benchmarks/ is on the path of a script run from it

from crawlerfeed.compiled import simulate
from crawlerfeed.diagram import load_spec
from crawlerfeed.floatfmt import write_table
from crawlerfeed.tablefmt import result_header

DIAGRAM = Path(__file__).parents[1] / "scenarios" / "single_drive.yaml"


def numpy_csv(result, path: Path) -> None:
    """The CSV of Result.to_csv by crawlerfeed.floatfmt (the writer without a C compiler)."""
    with open(path, "wb") as f:
        f.write((",".join(result_header(result.signals, result.units)) + "\n").encode())
        write_table(f, result._columns())


def pyarrow_csv(result, path: Path) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    names = result_header(result.signals, result.units)
    table = pa.table(dict(zip(names, [result.time] + [result.signals[k] for k in result.signals])))
    pacsv.write_csv(table, str(path))


def timed(fn):
    def run():
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--stop", type=float, default=20.0, help="simulated seconds (default 20)")
    ap.add_argument("--engine", default="compiled", choices=("compiled", "python"))
    ap.add_argument("--diagram", default=str(DIAGRAM))
    args = ap.parse_args()
    spec = load_spec(args.diagram, experiment={"stop": args.stop})
    h = spec.experiment.step
    result = simulate(spec, engine=args.engine, output_interval=h)
    rows, cols = len(result.time), len(result.names) + 1
    try:
        import pyarrow.csv  # noqa: F401
        has_arrow = True
    except ImportError:
        has_arrow = False
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        files = {"csv": "r.csv", "csv (floatfmt)": "numpy.csv", "npz": "r.npz", "mat": "r.mat"}
        sides = {
            "run": lambda: simulate(spec, engine=args.engine, output_interval=h) and None,  # timed whole
            "csv": timed(lambda: result.write(tmp / "r.csv")),
            "csv (floatfmt)": timed(lambda: numpy_csv(result, tmp / "numpy.csv")),
            "npz": timed(lambda: result.write(tmp / "r.npz")),
            "mat": timed(lambda: result.write(tmp / "r.mat")),
        }
        if has_arrow:
            files["csv (pyarrow)"] = "arrow.csv"
            sides["csv (pyarrow)"] = timed(lambda: pyarrow_csv(result, tmp / "arrow.csv"))
        load0 = os.getloadavg()
        res = paired(sides, rounds=args.rounds)
        load1 = os.getloadavg()
        sizes = {k: (tmp / f).stat().st_size / 1e6 for k, f in files.items()}
        same = (tmp / "r.csv").read_bytes() == (tmp / "numpy.csv").read_bytes()
    print(f"{Path(args.diagram).name}: {args.stop:g} s at h = {h:g} s recorded every step, {rows} rows x {cols} "
          f"columns, {args.engine} engine ({res.rounds} interleaved rounds, medians); load average "
          f"{load0[0]:.2f} before, {load1[0]:.2f} after")
    print(f"  run ({args.engine})     {res.median('run'):7.3f} s")
    for side in files:
        print(f"  write {side:16s}{res.median(side):7.3f} s  {sizes[side]:6.1f} MB   "
              + res.line(side, "run", "write / run"))
    print("  " + res.line("csv (floatfmt)", "csv", "floatfmt / compiled CSV writer")
          + f"; the two CSV files are {'identical' if same else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
