"""The compiled CSV writer: c/cf_csv.c formats a result table's cells in C, byte for byte the
text of crawlerfeed.floatfmt ("%+.16e", 17 significant digits, read back bit for bit), at
≈ 10 ns a value instead of ≈ 100. It is offered to crawlerfeed.results through the compiled
engine's entry (``write_table``); without a C compiler the library is absent and results
write with floatfmt, the same bytes.

The rows go out in the chunks floatfmt uses (about 8192 values), so that a chunk's choice of
two or three exponent digits is the same; a chunk holding a value beyond 1e±280 goes through
floatfmt (Python's repr for those values).
"""

from __future__ import annotations

import ctypes

import numpy as np

from crawlerfeed import floatfmt
from crawlerfeed.errors import UserError

_LIB: dict = {}
CHUNK_CELLS = 1 << 13          # floatfmt.write_table's default
CELL = 25                      # the widest cell and its separator


def library():
    """cf_csv.c as a loaded library, or None (no compiler, or it cannot be loaded)."""
    if "lib" not in _LIB:
        lib = None
        try:
            from .build import cached_shared_library
            from .c_models import C_DIR

            lib = ctypes.CDLL(str(cached_shared_library(C_DIR / "cf_csv.c")))
            fn = lib.cf_csv_chunk
            fn.restype = ctypes.c_long
            fn.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_long, ctypes.c_long, ctypes.c_void_p,
                           ctypes.c_void_p]
            fn = lib.cf_csv_rows
            fn.restype = ctypes.c_long
            fn.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
        except (UserError, OSError, AttributeError):
            lib = None
        _LIB["lib"] = lib
    return _LIB["lib"]


_TABLES = [np.ascontiguousarray(t, dtype=np.float64) for t in
           (floatfmt._POW_HI, floatfmt._POW_LO, floatfmt._POW_HH, floatfmt._POW_HL)]
_TABLE_PTRS = (ctypes.c_void_p * 4)(*(t.ctypes.data for t in _TABLES))


def write_table(f, columns: list[np.ndarray], chunk_cells: int = CHUNK_CELLS) -> bool:
    """Write the rows of `columns` (equal-length 1-D float64 arrays) as CSV to the binary file
    f; False, having written nothing, when the C library is not there."""
    lib = library()
    if lib is None:
        return False
    cols = [np.ascontiguousarray(c, dtype=np.float64) for c in columns]
    ncols = len(cols)
    rows = len(cols[0]) if cols else 0
    if ncols == 0:
        f.write(b"\n" * rows)
        return True
    ptrs = (ctypes.c_void_p * ncols)(*(c.ctypes.data for c in cols))
    chunk_rows = max(1, chunk_cells // ncols)
    cells = chunk_rows * ncols
    out = np.empty(cells * CELL, np.uint8)
    view, buf = memoryview(out), out.ctypes.data
    fn = lib.cf_csv_chunk
    for r0 in range(0, rows, chunk_rows):
        n = min(chunk_rows, rows - r0)
        size = fn(ptrs, ncols, r0, n, _TABLE_PTRS, buf)
        if size < 0:   # a value beyond 1e±280: floatfmt's text for this chunk
            f.write(floatfmt.format_table(np.column_stack([c[r0:r0 + n] for c in cols])))
        else:
            f.write(view[:size])
    return True


class RowFormatter:
    """The CSV text of row-major blocks of rows (n × columns float64, as a run hands them
    over), one call per chunk of rows: the bytes write_table writes for those rows when the
    chunk is one of its chunks (the caller cuts the rows where write_table does). The text
    is in a buffer of this object's, valid until the next call; no library: None."""

    def __init__(self, ncols: int, chunk_rows: int):
        self.lib = library()
        self.ncols = ncols
        self.out = np.empty(max(chunk_rows, 1) * ncols * CELL, np.uint8)
        self.view = memoryview(self.out)

    def __call__(self, rows: np.ndarray):
        if self.lib is None:
            return None
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        if rows.size * CELL > len(self.out):
            raise ValueError("more rows than the formatter's chunk")
        size = self.lib.cf_csv_rows(rows.ctypes.data, self.ncols, len(rows), _TABLE_PTRS, self.out.ctypes.data)
        if size < 0:   # a value beyond 1e±280: floatfmt's text for this chunk
            return floatfmt.format_table(rows)
        return self.view[:size]
