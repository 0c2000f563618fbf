"""Cost of writing a result table beside the run that produced it (targets: .npz and .mat at
most 10 % of a compiled run, CSV at most 50 %), after the run and while it runs.

The single drive (scenarios/single_drive.yaml: LuGre friction on the table, 8 recorded
signals) for 20 s at h = 1e-4 s, recorded every step: 200,001 rows of 9 columns. Each round
runs it once with the compiled engine (--engine; the whole run, planning and recording
included) and writes the table as CSV with the compiled writer (fmus/c/cf_csv.c, what
Result.write uses when the compiled engine is installed), as CSV with crawlerfeed.floatfmt
(the numpy writer, the fallback: the same bytes), as CSV with pyarrow.csv when pyarrow is
installed (its own number format, for comparison), as .npz and as .mat; the sides interleave
(benchmarks/_paired.py) and each ratio is the median over rounds of write / run. The load
average is printed: the machine may be shared.

Streamed (what ``run --out`` does, crawlerfeed.result_stream): the same run with its table
written as the rows come, the file complete when it returns; its cost is
(run with the streamed file − run alone) / run alone, the median over rounds of the paired
ratio minus one. The streamed files are checked byte-identical to Result.write's (.mat
but for the creation time in its header).

Every side writes a new file (the previous one is removed before the timing); with
--replace each replaces the file of the round before, which on ext4 also flushes the new
file to disk at the rename (auto_da_alloc, a safety the writers keep).

    python benchmarks/bench_results.py [--rounds R] [--stop S] [--engine compiled|python] [--replace]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from _paired import paired  # benchmarks/ is on the path of a script run from it

from crawlerfeed.compiled import simulate
from crawlerfeed.diagram import load_spec
from crawlerfeed.floatfmt import write_table
from crawlerfeed.result_stream import ResultStream, streaming, write_result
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


REPLACE = [False]


def streamed(spec, engine, h, path: Path):
    """One run whose table streams to `path` (the side is timed whole: run and file)."""
    def run():
        if not REPLACE[0]:
            path.unlink(missing_ok=True)   # a new file (see the module's docstring)
        t0 = time.perf_counter()
        with streaming(ResultStream(path)) as stream:
            result = simulate(spec, engine=engine, output_interval=h)
            write_result(result, path, stream)
        elapsed = time.perf_counter() - t0
        assert stream.streamed
        return elapsed
    return run


def timed(fn, path: Path):
    def run():
        if not REPLACE[0]:
            path.unlink(missing_ok=True)   # a new file (see the module's docstring)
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
    ap.add_argument("--replace", action="store_true", help="each write replaces the file of the round before")
    args = ap.parse_args()
    REPLACE[0] = args.replace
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
            "csv": timed(lambda: result.write(tmp / "r.csv"), tmp / "r.csv"),
            "csv (floatfmt)": timed(lambda: numpy_csv(result, tmp / "numpy.csv"), tmp / "numpy.csv"),
            "npz": timed(lambda: result.write(tmp / "r.npz"), tmp / "r.npz"),
            "mat": timed(lambda: result.write(tmp / "r.mat"), tmp / "r.mat"),
        }
        if has_arrow:
            files["csv (pyarrow)"] = "arrow.csv"
            sides["csv (pyarrow)"] = timed(lambda: pyarrow_csv(result, tmp / "arrow.csv"), tmp / "arrow.csv")
        for ext in ("csv", "npz", "mat"):
            sides[f"run + streamed {ext}"] = streamed(spec, args.engine, h, tmp / f"streamed.{ext}")
        load0 = os.getloadavg()
        res = paired(sides, rounds=args.rounds)
        load1 = os.getloadavg()
        sizes = {k: (tmp / f).stat().st_size / 1e6 for k, f in files.items()}
        same = (tmp / "r.csv").read_bytes() == (tmp / "numpy.csv").read_bytes()
        skip = {"csv": 0, "npz": 0, "mat": 116}   # the .mat header's creation time
        identical = {ext: (tmp / f"streamed.{ext}").read_bytes()[skip[ext]:] == (tmp / f"r.{ext}").read_bytes()[skip[ext]:]
                     for ext in skip}
    print(f"{Path(args.diagram).name}: {args.stop:g} s at h = {h:g} s recorded every step, {rows} rows x {cols} "
          f"columns, {args.engine} engine ({res.rounds} interleaved rounds, medians); load average "
          f"{load0[0]:.2f} before, {load1[0]:.2f} after")
    print(f"  run ({args.engine})     {res.median('run'):7.3f} s")
    for side in files:
        print(f"  write {side:16s}{res.median(side):7.3f} s  {sizes[side]:6.1f} MB   "
              + res.line(side, "run", "write / run"))
    print("  " + res.line("csv (floatfmt)", "csv", "floatfmt / compiled CSV writer")
          + f"; the two CSV files are {'identical' if same else 'DIFFERENT'}")
    print("  streamed while the run goes (run --out), (run with the file - run) / run:")
    for ext in ("csv", "npz", "mat"):
        r = [x - 1.0 for x in res.ratios(f"run + streamed {ext}", "run")]
        print(f"    {ext}: {statistics.median(r):6.3f} (median of {len(r)} paired rounds; min {min(r):.3f}, "
              f"max {max(r):.3f}); run + file {res.median(f'run + streamed {ext}'):.3f} s; the file "
              f"{'identical to' if identical[ext] else 'DIFFERENT from'} Result.write's")


if __name__ == "__main__":
    main()
