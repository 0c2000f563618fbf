"""The compiled CSV writer (fmus/c/cf_csv.c) against crawlerfeed.floatfmt, the numpy writer it
stands in for: the same bytes (exact equality: both compute the same correctly rounded
17-digit mantissa by the same double-double product), and Python's float() reads every cell
back to the value it came from. The .npz writer against np.load."""

from __future__ import annotations

import io

import numpy as np
import pytest

from crawlerfeed import floatfmt
from crawlerfeed.fmus import compiled_csv
from crawlerfeed.results import Result

pytestmark = pytest.mark.skipif(compiled_csv.library() is None, reason="no C compiler")

EDGES = [0.0, -0.0, np.nan, np.inf, -np.inf, 2.2250738585072014e-308 * 1e40, 1e-279, 9.999999999999999e279,
         1e16, 1e17 - 8, 9.999999999999999e-5, 1e-4, 0.1, 0.3, 1 / 3, 123456789012345678.0, 1e22, 1e23,
         5e-5, 0.5, 1.0, -1.0, 2.0**52 + 1, 9.9999999999999999e99, 1e100, -1e-100, 9.5, 0.95]


def _compiled(table: np.ndarray, chunk_cells: int = compiled_csv.CHUNK_CELLS) -> bytes:
    buf = io.BytesIO()
    assert compiled_csv.write_table(buf, list(table.T), chunk_cells)
    return buf.getvalue()


def _random(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    bits = rng.integers(0, 2**64 - 1, size=n, dtype=np.uint64, endpoint=True).view(np.float64)
    bits = bits[np.isfinite(bits) & (np.abs(bits) > 1e-280) & (np.abs(bits) < 1e280)]
    scaled = rng.standard_normal(n) * 10.0 ** rng.integers(-60, 60, n)
    return np.concatenate([bits, scaled, EDGES])


@pytest.mark.parametrize("cols", [1, 4, 9])
def test_same_bytes_as_floatfmt_and_read_back_bit_for_bit(cols):
    v = _random(40000, cols)
    v = v[: len(v) // cols * cols].reshape(-1, cols)
    text = _compiled(v)
    assert text == floatfmt.format_table(v)
    back = np.array([[float(c) for c in r.split(",")] for r in text.decode().splitlines()])
    same = (back.view(np.uint64) == v.view(np.uint64)) | (np.isnan(back) & np.isnan(v))
    assert same.all()


def test_chunks_with_three_digit_exponents_and_extremes_match_floatfmt():
    """A chunk with an exponent beyond ±99 widens all its exponents; a chunk with a value
    beyond 1e±280 (Python's repr) is written by floatfmt: both as floatfmt's chunks do."""
    rng = np.random.default_rng(3)
    v = rng.standard_normal((5000, 3))
    v[1234, 1] = 3e-150
    v[4000, 2] = 5e-324
    v[4001, 0] = -1.7976931348623157e308
    assert _compiled(v) == floatfmt.format_table(v)
    assert b"e-150" in _compiled(v) and b"5e-324" in _compiled(v)


def test_small_tables():
    assert _compiled(np.empty((0, 3))) == b""
    cells = b"+0.0000000000000000e+00,-0.0000000000000000e+00,nan,-inf\n"
    assert _compiled(np.array([[0.0, -0.0, np.nan, -np.inf]])) == cells
    buf = io.BytesIO()
    compiled_csv.write_table(buf, [])
    assert buf.getvalue() == b""


def _result(n=3001) -> Result:
    t = np.arange(n) * 1e-4
    rng = np.random.default_rng(5)
    return Result(t, {"screw.v_table": rng.standard_normal(n) * 1e-3, "motor.i": rng.standard_normal(n)},
                  {"screw.v_table": "m/s", "motor.i": "A"})


def test_result_csv_is_the_same_without_the_compiled_writer(tmp_path, monkeypatch):
    r = _result()
    r.write(tmp_path / "c.csv")
    monkeypatch.setitem(compiled_csv._LIB, "lib", None)   # as without a C compiler
    r.write(tmp_path / "n.csv")
    assert (tmp_path / "c.csv").read_bytes() == (tmp_path / "n.csv").read_bytes()
    assert (tmp_path / "c.csv").read_bytes().startswith(b"time,screw.v_table [m/s],motor.i [A]\n")
    back = Result.read(tmp_path / "c.csv")
    assert np.array_equal(back.time, r.time) and np.array_equal(back["motor.i"], r["motor.i"])


def test_npz_reads_with_np_load_as_np_savez_wrote_it(tmp_path):
    r = _result()
    r.write(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz", allow_pickle=False) as z:
        assert list(z["__signals__"]) == ["screw.v_table", "motor.i"]
        assert np.array_equal(z["time"], r.time) and np.array_equal(z["screw.v_table"], r["screw.v_table"])
        assert z["time"].dtype == np.float64
    np.savez(tmp_path / "ref.npz", time=r.time, **r.signals)
    with np.load(tmp_path / "ref.npz") as ref, np.load(tmp_path / "r.npz") as z:
        assert all(np.array_equal(ref[k], z[k]) for k in ref.files)
