"""Result files written while the run computes them (crawlerfeed.result_stream) are the files
Result.write writes after the run, byte for byte: CSV, .npz, and .mat except the creation
time in its 116-byte header text (scipy writes the time the file is begun). Also for a run
that stops early, and for blocks that cut the CSV writer's chunks anywhere; a write error is
a located UserError with no file left; fmpy and pandas read the streamed CSV."""

from __future__ import annotations

import resource
import signal
from pathlib import Path

import numpy as np
import pytest

from crawlerfeed import result_stream
from crawlerfeed.cli import main
from crawlerfeed.compiled import default_engine, simulate
from crawlerfeed.diagram import load_spec
from crawlerfeed.errors import UserError
from crawlerfeed.floatfmt import write_table
from crawlerfeed.master import SimulationError
from crawlerfeed.result_stream import ResultStream, streaming, write_result
from crawlerfeed.results import Result

RIG = Path(__file__).parent / "data" / "stick_slip.yaml"
FORMATS = (".csv", ".npz", ".mat")
MAT_TEXT = 116   # "MATLAB 5.0 MAT-file Platform: posix, Created on: <time>", padded


def _bytes(path: Path) -> bytes:
    data = path.read_bytes()
    return data[MAT_TEXT:] if path.suffix == ".mat" else data


def _streamed_run(spec, path, engine, **kw):
    """(result, stream) of a run of `spec` whose table streams to `path`; the SimulationError's
    rows for a run that stops early."""
    with streaming(ResultStream(path)) as stream:
        try:
            result = simulate(spec, engine=engine, **kw)
        except SimulationError as exc:
            result = exc.result
        write_result(result, path, stream)
    return result, stream


@pytest.mark.parametrize("engine", sorted({"python", default_engine()}))
@pytest.mark.parametrize("ext", FORMATS)
def test_the_streamed_file_is_the_one_written_after_the_run(tmp_path, ext, engine):
    spec = load_spec(RIG, experiment={"stop": 0.6, "output_interval": 1e-3})   # 601 rows
    result, stream = _streamed_run(spec, tmp_path / f"s{ext}", engine)
    assert stream.streamed and len(result.time) == 601
    assert _bytes(tmp_path / f"s{ext}") == _bytes(result.write(tmp_path / f"after{ext}"))
    assert not list(tmp_path.glob("*.part*"))
    # the run that streams (its rows handed over in shorter chunks) is the run that does not
    plain = simulate(spec, engine=engine).write(tmp_path / f"plain{ext}")
    assert _bytes(plain) == _bytes(tmp_path / f"s{ext}")


BLOWUP = """
experiment: {stop: 1 s, step: 1e-3 s}
nodes:
  x: {type: integrator, parameters: {x0: 1}}
  k: {type: gain, parameters: {k: 2000}}
connections: [x.y -> k.u, k.y -> x.u]
record: [x.y, k.y]
"""


@pytest.mark.parametrize("ext", FORMATS)
def test_a_run_that_stops_early_leaves_the_file_of_its_rows(tmp_path, ext):
    # y' = 2000 y stepped forward triples y each step: k.y overflows at step 640 of 1000;
    # the rows before it are the result (CSV streamed; .npz and .mat were laid out for
    # 1001 rows, so they are written after the run, the same file either way)
    (tmp_path / "blowup.yaml").write_text(BLOWUP)
    result, stream = _streamed_run(load_spec(tmp_path / "blowup.yaml"), tmp_path / f"s{ext}", default_engine())
    assert result.meta["status"] == "non-finite" and len(result.time) == 640
    assert stream.streamed == (ext == ".csv")
    assert _bytes(tmp_path / f"s{ext}") == _bytes(result.write(tmp_path / f"after{ext}"))
    assert not list(tmp_path.glob("*.part*"))


@pytest.mark.parametrize("ext", FORMATS)
def test_blocks_of_any_size_give_the_writers_chunks(tmp_path, ext):
    # values whose chunk needs three exponent digits, extremes beyond 1e280 (Python's repr),
    # nan and inf: each decides how its whole chunk is written, so the stream must cut the
    # rows where Result.write's writer cuts them, whatever blocks the run hands over
    rng = np.random.default_rng(7)
    n = 3001
    data = rng.standard_normal((n, 4)) * 10.0 ** rng.integers(-20, 20, (n, 4))
    data[:, 0] = np.arange(n) * 1e-3
    data[700, 2], data[1500, 1], data[2100, 3], data[2200, 1] = 1e-150, 3e299, np.nan, -np.inf
    names = ["a.x", "b.y", "a.z"]
    units = {"a.x": "m", "b.y": None, "a.z": "m/s"}
    stream = ResultStream(tmp_path / f"s{ext}")
    stream.open(names, units, n)
    at = 0
    for size in (1, 2047, 3, 900, 50):
        stream.push(data[at:at + size])
        at += size
    result = Result(data[:, 0].copy(), {k: data[:, j + 1].copy() for j, k in enumerate(names)}, units)
    stream.made(result)
    stream.finish(result)
    assert stream.streamed
    assert _bytes(tmp_path / f"s{ext}") == _bytes(result.write(tmp_path / f"after{ext}"))


def test_a_result_that_is_not_the_streamed_one_is_written_after_the_run(tmp_path):
    spec = load_spec(RIG, experiment={"stop": 0.3, "output_interval": 1e-3})
    path = tmp_path / "s.npz"
    with streaming(ResultStream(path)) as stream:
        result = simulate(spec, engine=default_engine()).window(0.1, 0.2)   # other arrays
        write_result(result, path, stream)
    assert not stream.streamed and np.array_equal(Result.read(path).time, result.time)


def test_the_chunk_is_the_post_run_writers():
    import inspect

    from crawlerfeed import floatfmt

    assert inspect.signature(floatfmt.write_table).parameters["chunk_cells"].default == result_stream.CHUNK_CELLS
    assert write_table is floatfmt.write_table


@pytest.fixture
def small_file_limit():
    """Files of this process may grow to 64 kB only (writes beyond: EFBIG, 'File too large')."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    old = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 << 10, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, old)


@pytest.mark.parametrize("ext", FORMATS)
def test_a_write_error_is_a_located_user_error_and_leaves_no_file(tmp_path, capsys, ext, request):
    args = ["run", str(RIG), "--stop", "5", "--output-interval", "1e-3", "--quiet", "--out"]
    assert main(args + [str(tmp_path / "warm" / f"r{ext}")]) == 0   # whatever is built, built before the limit
    out = tmp_path / "new" / f"r{ext}"
    out.parent.mkdir()
    capsys.readouterr()
    request.getfixturevalue("small_file_limit")
    rc = main(args + [str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and f"{out}: cannot write the result table (File too large)" in err, err
    assert "Traceback" not in err and "internal error" not in err
    assert list(out.parent.iterdir()) == []


def test_a_folder_gone_before_the_run_starts_is_a_located_error(tmp_path):
    out = tmp_path / "gone" / "r.csv"
    out.parent.mkdir()
    stream = ResultStream(out)
    out.parent.rmdir()
    (tmp_path / "gone").write_text("now a file")      # the folder cannot be made again
    with pytest.raises(UserError, match=r"r\.csv: cannot write the result table"):
        stream.open(["a.x"], {}, 10)


def test_the_post_run_writer_reports_a_write_error_the_same_way(tmp_path, small_file_limit):
    r = Result(np.arange(20000.0), {"a.x": np.ones(20000)}, {"a.x": "m"})
    with pytest.raises(UserError, match=r"r\.csv: cannot write the result table \(File too large\)"):
        r.write(tmp_path / "r.csv")
    assert list(tmp_path.iterdir()) == []


def test_fmpy_and_pandas_read_the_streamed_csv(tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    fmpy_util = pytest.importorskip("fmpy.util")
    out = tmp_path / "r.csv"
    finished = []
    real = ResultStream.finish

    def finish(self, result):
        path = real(self, result)
        finished.append(self.streamed)
        return path

    ResultStream.finish = finish
    try:
        assert main(["run", str(RIG), "--stop", "0.5", "--output-interval", "1e-3", "--out", str(out), "--quiet"]) == 0
    finally:
        ResultStream.finish = real
    assert finished == [True]             # run --out streamed it
    ours = Result.read(out)
    df = pd.read_csv(out)
    rec = fmpy_util.read_csv(str(out))
    assert list(df.columns) == ["time", "body.v [m/s]", "command.y [m]"]
    np.testing.assert_array_equal(df["time"].to_numpy(), ours.time)             # 17 digits: bit for bit
    np.testing.assert_array_equal(df["body.v [m/s]"].to_numpy(), ours["body.v"])
    np.testing.assert_array_equal(rec["time"], ours.time)
    np.testing.assert_array_equal(rec[rec.dtype.names[1]], ours["body.v"])
    assert len(ours.time) == 501
