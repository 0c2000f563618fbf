"""A result file written while the run computes it: the run kernel's rows (crawlerfeed.run.
kernel.Rows) hand every block of rows, as they are recorded, to a writer thread, so that when
the run ends only the last block and the file's closing bytes remain to be written.

The file is byte for byte the one ``Result.write`` writes for the result the run returns:

- ``.csv``: the header, then the rows cut into the chunks the post-run writer uses (about
  8192 cells, from the first row), each formatted by the compiled engine's C writer from the
  row-major block (crawlerfeed.floatfmt without it: the same bytes);
- ``.npz`` and ``.mat``: the number of rows N is known from the experiment, so the file's
  layout is too: it is laid out once by the post-run writer itself (zipfile, scipy.io.savemat)
  with every float column left as a hole of 8·N bytes, and each block's columns are written
  into their holes (os.pwrite). The .npz members' CRC-32 are summed as the blocks come and
  put in at the end. The .mat header's text carries the time the file was begun.

The writing overlaps the run where the run does not hold the GIL (the compiled engine's C
loop; the C formatter, os.pwrite and zlib.crc32 release it too).

A result that is not the one streamed (a run that stopped early with fewer rows than the
.npz/.mat layout holds, renamed signals, another table) is written after the run as before:
the stream is dropped. A write error (disk full, a quota) is a UserError naming the file,
and the partial file is removed: a result file is complete or absent (crawlerfeed.atomic).
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import queue
import tempfile
import threading
import zlib
from pathlib import Path
from typing import Iterator

import numpy as np

from .errors import UserError

STEPS = 4096                  # base steps a run hands over at a time while a stream is open
MIN_ROWS = 256                # fewer rows: .npz and .mat are written after the run (cheap)
_CURRENT: contextvars.ContextVar = contextvars.ContextVar("crawlerfeed_result_stream", default=None)


@contextlib.contextmanager
def streaming(stream: "ResultStream | None") -> Iterator["ResultStream | None"]:
    """The next run (its Rows) feeds `stream`; whatever is not finished is dropped at exit."""
    token = _CURRENT.set(stream)
    try:
        yield stream
    finally:
        _CURRENT.reset(token)
        if stream is not None:
            stream.abort()


def take() -> "ResultStream | None":
    """The stream the run about to start feeds (once: a later run in the same stretch gets none)."""
    stream = _CURRENT.get()
    if stream is not None:
        _CURRENT.set(None)
    return stream


def write_result(result, path, stream: "ResultStream | None" = None) -> Path:
    """`result` in `path`: the streamed file when `stream` wrote exactly this result, else by
    Result.write after the run."""
    if stream is not None:
        return stream.finish(result)
    return result.write(path)


class ResultStream:
    """The file `path` (.csv, .npz, .mat) fed by one run's rows. `units`: the units the
    result will carry where the run gives none (crawlerfeed.labels.fill_units)."""

    def __init__(self, path, units: dict | None = None):
        from .results import check_out_path

        self.path = check_out_path(path, "result file")
        self.fmt = self.path.suffix.lower()
        self._fill = dict(units or {})
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._tmp: Path | None = None
        self._error: BaseException | None = None
        self._usable = True          # False: the file cannot be this result's (dropped at finish)
        self._made = None            # the Result the fed Rows made (checked by identity)
        self.rows = 0                # rows written so far
        self.done = False
        self.streamed = False        # the file is the one written as the run went

    # -- the run's side (main thread) --------------------------------------------------------
    def open(self, names: list[str], units: dict, rows: int) -> None:
        """Begin the file for columns time + `names` and the `rows` rows the run will record."""
        self.names = list(names)
        self.units = {n: units.get(n) if units.get(n) is not None else self._fill.get(n) for n in self.names}
        self.expected = int(rows)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=self.path.name + ".", suffix=".part" + self.path.suffix,
                                       dir=self.path.parent)
        except OSError as exc:     # the folder went away or filled up since it was checked
            from .results import write_error

            raise write_error(self.path, exc) from None
        os.close(fd)
        self._tmp = Path(tmp)
        self._thread = threading.Thread(target=self._work, name="crawlerfeed-result-writer", daemon=True)
        self._thread.start()

    def push(self, block: np.ndarray) -> None:
        """The next rows (n × (1 + len(names)), time first; not changed afterwards)."""
        self._queue.put(block)

    def made(self, result) -> None:
        """The Result the run made of the rows it fed."""
        self._made = result

    # -- the caller's side --------------------------------------------------------------------
    def finish(self, result) -> Path:
        """The file of `result`, complete under its name: the streamed one when it holds
        exactly `result`'s rows and header, else written now by Result.write."""
        if self._thread is None:             # no run fed it (the reference solver)
            self.done = True
            return result.write(self.path)
        self._queue.put(None)
        self._thread.join()
        self._thread = None
        self.done = True
        if self._error is not None:
            self._remove()
            error, self._error = self._error, None
            if isinstance(error, OSError):
                from .results import write_error

                raise write_error(self.path, error)
            raise error
        if not (self._usable and self._holds(result)):
            self._remove()
            return result.write(self.path)
        from .atomic import umask

        os.chmod(self._tmp, 0o666 & ~umask())
        os.replace(self._tmp, self.path)
        self._tmp = None
        self.streamed = True
        return self.path

    def abort(self) -> None:
        """Stop the writer and remove the partial file (nothing of it is kept)."""
        if self._thread is not None:
            self._usable = False
            self._queue.put(None)
            self._thread.join()
            self._thread = None
        self._remove()
        self.done = True

    def _holds(self, result) -> bool:
        made = self._made
        return (made is not None and result.time is made.time and list(result.signals) == self.names
                and all(result.signals[n] is made.signals[n] for n in self.names)
                and {n: result.units.get(n) for n in self.names} == self.units and self.rows == len(result.time)
                and (self.fmt == ".csv" or self.rows == self.expected))

    def _remove(self) -> None:
        if self._tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(self._tmp)
            self._tmp = None

    # -- the writer thread ---------------------------------------------------------------------
    def _work(self) -> None:
        writer = None
        try:
            writer = {".csv": _Csv, ".npz": _Npz, ".mat": _Mat}[self.fmt](self)
            while True:
                block = self._queue.get()
                if block is None:
                    break
                if self._usable and self._error is None:
                    if self.fmt != ".csv" and self.rows + len(block) > self.expected:
                        self._usable = False       # more rows than laid out: written after the run
                        continue
                    writer.feed(block)
                    self.rows += len(block)
            if self._usable:
                writer.end()
        except _NotHere:
            self._usable = False
            self._drain()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller at finish
            self._error = exc
            self._drain()
        finally:
            if writer is not None:
                with contextlib.suppress(OSError):
                    writer.close()

    def _drain(self) -> None:
        while self._queue.get() is not None:
            pass


class _NotHere(Exception):
    """This result is not streamed in this format (too few rows, a name MATLAB cannot hold):
    it is written after the run, which says why if it cannot."""


class _Csv:
    """The header, then chunks of chunk_rows rows from the first, as the post-run writer cuts
    them (a chunk's exponents have two digits, or three in every cell when one needs three)."""

    def __init__(self, s: ResultStream):
        from .results import compiled_row_formatter
        from .tablefmt import result_header

        width = len(s.names) + 1
        self.chunk_rows = max(1, CHUNK_CELLS // width)
        self.c = compiled_row_formatter(width, self.chunk_rows)
        self.stage = np.empty((self.chunk_rows, width))
        self.fill = 0
        self.f = open(s._tmp, "r+b", buffering=0)   # not "wb" (crawlerfeed.results)
        self.f.write((",".join(result_header(s.names, s.units)) + "\n").encode("utf-8"))

    def _emit(self, rows: np.ndarray) -> None:
        text = self.c(rows) if self.c is not None else None
        if text is None:
            from .floatfmt import csv_chunk

            text = csv_chunk(rows)
        view = memoryview(text)
        while len(view):                 # a raw file may take less than asked
            view = view[self.f.write(view):]

    def feed(self, block: np.ndarray) -> None:
        n, i, size = len(block), 0, self.chunk_rows
        if self.fill:
            i = min(size - self.fill, n)
            self.stage[self.fill:self.fill + i] = block[:i]
            self.fill += i
            if self.fill < size:
                return
            self._emit(self.stage)
            self.fill = 0
        while n - i >= size:
            self._emit(block[i:i + size])
            i += size
        self.stage[:n - i] = block[i:]
        self.fill = n - i

    def end(self) -> None:
        if self.fill:
            self._emit(self.stage[:self.fill])
            self.fill = 0

    def close(self) -> None:
        self.f.close()


class _Holes:
    """A binary file for a post-run writer that lays a file out: the writes `hole` names are
    skipped (their bytes come later) and their offsets noted."""

    def __init__(self, f, hole):
        self.f, self.hole, self.offsets = f, hole, []

    def write(self, data) -> int:
        n = memoryview(data).nbytes
        if self.hole(n):
            self.offsets.append(self.f.tell())
            self.f.seek(n, os.SEEK_CUR)
            return n
        return self.f.write(data)

    def tell(self) -> int:
        return self.f.tell()

    def seek(self, *args) -> int:
        return self.f.seek(*args)

    def flush(self) -> None:
        self.f.flush()


class _Columns:
    """Each block's columns written into their holes; `order`: the block's column of each hole."""

    def begin(self, s: ResultStream, offsets: list[int], order: list[int]) -> None:
        if len(offsets) != len(order):
            raise _NotHere()
        self.fd = os.open(s._tmp, os.O_WRONLY)
        self.at = list(zip(order, offsets))
        self.row = 0

    def column(self, k: int, values: np.ndarray) -> None:
        pass

    def feed(self, block: np.ndarray) -> None:
        cols = np.ascontiguousarray(block.T)   # one copy: each column's rows contiguous
        for k, (j, offset) in enumerate(self.at):
            col = cols[j]
            view, at = memoryview(col).cast("B"), offset + 8 * self.row
            while len(view):
                n = os.pwrite(self.fd, view, at)
                view, at = view[n:], at + n
            self.column(k, col)
        self.row += len(block)

    def close(self) -> None:
        if getattr(self, "fd", None) is not None:
            os.close(self.fd)
            self.fd = None


class _Npz(_Columns):
    """The zip of Result.to_npz laid out with its float members' data as holes; each member's
    CRC-32 (of its .npy header and data) summed as the rows come, put in at the end."""

    def __init__(self, s: ResultStream):
        from numpy.lib import format as npy

        from .results import savez, npz_arrays

        n = s.expected
        if n < MIN_ROWS:
            raise _NotHere()
        zeros = np.zeros(n)
        arrays = npz_arrays(s.names, s.units, zeros, {k: zeros for k in s.names})
        floats = ["time", *s.names]
        self.crc, skip = [], [False]

        def data(member, name, a):
            skip[0] = a is zeros             # a float column: its bytes come from the run
            try:
                member.write(a.data)
            finally:
                skip[0] = False

        with open(s._tmp, "r+b") as f:
            holes = _Holes(f, lambda size: skip[0])
            savez(holes, arrays, data)
        import io

        head = io.BytesIO()
        npy.write_array_header_1_0(head, npy.header_data_from_array_1_0(zeros))
        self.crc = [zlib.crc32(head.getvalue()) for _ in floats]
        self.names = [k + ".npy" for k in floats]
        self.begin(s, holes.offsets, list(range(len(floats))))
        self.fd_path = s._tmp

    def column(self, k: int, values: np.ndarray) -> None:
        self.crc[k] = zlib.crc32(values, self.crc[k])

    def end(self) -> None:
        """The CRC-32 of every float member, in its local header and its central directory entry."""
        import struct
        import zipfile

        with zipfile.ZipFile(self.fd_path) as zf:
            infos = {i.filename: i for i in zf.infolist()}
            with open(self.fd_path, "rb") as f:
                end = f.seek(0, os.SEEK_END)
                f.seek(zf.start_dir)
                central = f.read(end - zf.start_dir)
        entries, at = {}, 0
        while central[at:at + 4] == b"PK":
            name_len, extra_len, comment_len = struct.unpack_from("<HHH", central, at + 28)
            entries[central[at + 46:at + 46 + name_len].decode()] = zf.start_dir + at
            at += 46 + name_len + extra_len + comment_len
        for name, crc in zip(self.names, self.crc):
            word = struct.pack("<I", crc & 0xFFFFFFFF)
            os.pwrite(self.fd, word, infos[name].header_offset + 14)
            os.pwrite(self.fd, word, entries[name] + 16)


class _Mat(_Columns):
    """The file of Result.to_mat laid out with its float columns (time, then each node's fields)
    as holes of 8·N bytes (scipy writes each as one piece)."""

    def __init__(self, s: ResultStream):
        from scipy.io import savemat

        from .results import mat_content

        n = s.expected
        if n < MIN_ROWS:
            raise _NotHere()
        zeros = np.zeros(n)
        try:
            content = mat_content(s.path, s.units, zeros, {k: zeros for k in s.names})
        except UserError:
            raise _NotHere() from None       # said by the post-run writer
        index = {k: j + 1 for j, k in enumerate(s.names)}
        order = [0] + [index[f"{node}.{port}"] for node, fields in content.items()
                       if node not in ("time", "units", "signals") for port in fields]
        with open(s._tmp, "r+b") as f:
            holes = _Holes(f, lambda size: size == 8 * n)
            savemat(holes, content, oned_as="column", long_field_names=True)
        self.begin(s, holes.offsets, order)

    def end(self) -> None:
        pass


CHUNK_CELLS = 1 << 13   # the cells of a chunk of floatfmt.write_table and the C writer (compiled_csv)
