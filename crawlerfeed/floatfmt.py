"""Vectorised decimal text of float64 tables: every value in 17 significant digits, so that it
reads back bit for bit (17 digits always suffice for a double), without a Python call per value.

A finite non-zero x is written ``±d.dddddddddddddddde±XX`` (three exponent digits where the
chunk needs them); 0 as ``+0.0000000000000000e+00`` (−0 with its sign), and nan/inf/-inf as
such. The 17-digit integer mantissa D = round(|x|·10^(16−e)) is computed exactly enough with
a double-double product (Dekker's two-product with 10^k held as hi + lo), which makes D the
correctly rounded mantissa except within 1e-15 of a tie, where either neighbour still reads
back to x (its distance stays below half an ulp). Values beyond 1e±280, where the splitting
would overflow, go through Python's repr.
"""

from __future__ import annotations

import sys
from fractions import Fraction

import numpy as np

_K = np.arange(-300, 301)
_POW_HI = np.array([float(Fraction(10) ** int(k)) for k in _K])
_POW_LO = np.array([float(Fraction(10) ** int(k) - Fraction(h)) for k, h in zip(_K, _POW_HI)])
_QUADS = np.frombuffer("".join(f"{i:04d}" for i in range(10000)).encode(), dtype=np.uint32)
_PAIRS = np.frombuffer("".join(f"{i:02d}" for i in range(100)).encode(), dtype=np.uint16)
_LITTLE = sys.byteorder == "little"
_SAFE = 1e280
_SPLIT = 134217729.0  # 2**27 + 1


def _split(x):
    c = _SPLIT * x
    h = c - (c - x)
    return h, x - h


with np.errstate(over="ignore", invalid="ignore"):  # 10^k > 1e300 overflow: never used (|x| < 1e280)
    _POW_HH, _POW_HL = _split(_POW_HI)


def _mantissa(a: np.ndarray, e: np.ndarray) -> np.ndarray:
    """round(a·10^(16−e)) as int64, for 1e-280 < a < 1e280."""
    idx = 16 - e + 300
    hi, lo, bh, bl = _POW_HI[idx], _POW_LO[idx], _POW_HH[idx], _POW_HL[idx]
    p = a * hi
    ah, al = _split(a)
    err = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p.astype(np.int64) + np.rint(err + a * lo).astype(np.int64)


def _digits(a: np.ndarray):
    """(D, e) with a = D·10^(e−16), 10^16 <= D < 10^17."""
    e = np.floor(np.log10(a)).astype(np.int64)
    d = _mantissa(a, e)
    for _ in range(2):  # log10 may be off by one near powers of ten
        off = np.flatnonzero((d >= 10**17) | (d < 10**16))
        if len(off) == 0:
            break
        e[off] += np.where(d[off] >= 10**17, 1, -1)
        d[off] = _mantissa(a[off], e[off])
    return d, e


def _sixteen_digits(m: np.ndarray) -> np.ndarray:
    """The 16 decimal digits of m < 10^16 (int64) as ASCII, an (n, 16) uint8 array."""
    hi, lo = (m // 10**8).astype(np.uint32), (m % 10**8).astype(np.uint32)
    quads = np.empty((len(m), 4), dtype=np.uint32)
    quads[:, 0], quads[:, 1] = _QUADS[hi // 10000], _QUADS[hi % 10000]
    quads[:, 2], quads[:, 3] = _QUADS[lo // 10000], _QUADS[lo % 10000]
    return quads.view(np.uint8)


def _split8(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d // 10^8, d % 10^8) of int64 d < 2^62 as uint32, without int64 division (slow: no
    vector instruction): the quotient from float64, off by at most one, then corrected."""
    q = np.floor(d.astype(np.float64) * 1e-8).astype(np.int64)
    r = d - q * 10**8
    low, high = r < 0, r >= 10**8
    q += high.astype(np.int64) - low
    r += (low.astype(np.int64) - high) * 10**8
    return q.astype(np.uint32), r.astype(np.uint32)


_QUADS64 = _QUADS.astype(np.uint64)
# bytes 4..7 of a cell's third word for exponents -99..99: exponent sign, two digits, and ',';
# a row's last cell gets '\n' instead (ord('\n') - ord(',') is added to that byte)
_EXP64 = np.array([(ord("-" if k < 0 else "+") | (ord(f"{abs(k):02d}"[0]) << 8) | (ord(f"{abs(k):02d}"[1]) << 16)
                    | (ord(",") << 24)) << 32 for k in range(-99, 100)], dtype=np.uint64)
_THIRD = np.uint64(ord("e") << 24)
_FIRST = np.uint64(ord("+") | (ord("0") << 8) | (ord(".") << 16))


def _words(x: np.ndarray, d: np.ndarray, e: np.ndarray) -> np.ndarray:
    """The 24-byte cells ``±d.dddddddddddddddde±XX,`` (|e| < 100) as three little-endian
    uint64 words each, built with shifts and ors (no byte-by-byte writes)."""
    b = np.uint64
    top, lo = _split8(d)  # top = the lead digit and 8 digits
    lead, hi = top // np.uint32(10**8), top % np.uint32(10**8)
    q1, q3 = _QUADS64[hi % 10000], _QUADS64[lo % 10000]
    w = np.empty((len(x), 3), dtype=np.uint64)
    sign = np.signbit(x).view(np.uint8).astype(np.uint64) * b(2)  # '-' = '+' + 2
    w[:, 0] = (_FIRST + sign + (lead.astype(np.uint64) << b(8))) | (_QUADS64[hi // 10000] << b(24)) \
        | ((q1 & b(0xFF)) << b(56))
    w[:, 1] = (q1 >> b(8)) | (_QUADS64[lo // 10000] << b(24)) | ((q3 & b(0xFF)) << b(56))
    w[:, 2] = (q3 >> b(8)) | _THIRD | _EXP64[e + 99]
    return w.view(np.uint8)


def format_cells(x: np.ndarray, sep: int | None = None) -> np.ndarray:
    """Text of the values x (1-D float64), one fixed-width row of ASCII bytes per value (a
    uint8 array), followed by the byte `sep` when given."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    a = np.abs(x)
    regular = np.isfinite(x) & (a > 1e-280) & (a < _SAFE)
    zero = a == 0.0
    d = np.full(x.shape, 10**16, dtype=np.int64)  # zero: shown as 1.000…, its first digit set to 0
    e = np.zeros(x.shape, dtype=np.int64)
    if regular.all():
        d, e = _digits(a)
    elif regular.any():
        d[regular], e[regular] = _digits(a[regular])
    special = np.flatnonzero(~regular & ~zero)
    # three exponent digits also when a special value's repr needs 24 bytes (-1.79...e+308)
    wide = bool((np.abs(e) >= 100).any()) or any(len(repr(float(x[i]))) > 23 for i in special)
    width = 23 + wide
    if not wide and sep == ord(",") and _LITTLE:
        out = _words(x, np.where(zero, 0, d), e)
        for i in special:  # nan, inf and the extremes, padded by spaces
            out[i, :width] = np.frombuffer(repr(float(x[i])).encode().rjust(width), dtype=np.uint8)
        return out
    out = np.empty((len(x), width + (sep is not None)), dtype=np.uint8)
    out[:, 0] = np.where(np.signbit(x), ord("-"), ord("+"))
    out[:, 1] = (d // 10**16).astype(np.uint8) + ord("0")
    out[:, 2] = ord(".")
    out[:, 3:19] = _sixteen_digits(d % 10**16)
    out[zero, 1] = ord("0")
    out[:, 19] = ord("e")
    out[:, 20] = np.where(e < 0, ord("-"), ord("+"))
    ea = np.abs(e)
    if wide:
        out[:, 21] = (ea // 100).astype(np.uint8) + ord("0")
    out[:, 21 + wide:23 + wide] = _PAIRS[ea % 100].view(np.uint8).reshape(-1, 2)
    if sep is not None:
        out[:, width] = sep
    for i in special:  # nan, inf and the extremes, padded by spaces
        out[i, :width] = np.frombuffer(repr(float(x[i])).encode().rjust(width), dtype=np.uint8)
    return out


def write_table(f, data: np.ndarray, chunk_cells: int = 1 << 13) -> None:
    """Write a 2-D float64 table as CSV rows (',' between cells, '\n' after each row) to the
    binary file f, a chunk of about `chunk_cells` values at a time (they stay in cache)."""
    data = np.asarray(data, dtype=np.float64)
    if data.ndim != 2:
        raise ValueError("write_table needs a 2-D array")
    rows, cols = data.shape
    if cols == 0:
        f.write(b"\n" * rows)
        return
    chunk_rows = max(1, chunk_cells // cols)
    for r0 in range(0, rows, chunk_rows):
        f.write(csv_chunk(data[r0:r0 + chunk_rows]))


def csv_chunk(block: np.ndarray) -> bytes:
    cells = format_cells(block.reshape(-1), sep=ord(","))
    cells.reshape(block.shape[0], -1)[:, -1] = ord("\n")
    if _padded(block):
        cells = cells[cells != ord(" ")]
    return cells.tobytes()


def _padded(block: np.ndarray) -> bool:
    a = np.abs(block)
    return not bool((np.isfinite(block) & ((a > 1e-280) & (a < _SAFE) | (a == 0.0))).all())


def format_table(data: np.ndarray) -> bytes:
    """The CSV rows of write_table as bytes."""
    import io

    buf = io.BytesIO()
    write_table(buf, data)
    return buf.getvalue()
