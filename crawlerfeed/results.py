"""The result table: time and recorded signals, values in SI, written and read back as

- ``.csv``: header ``time,screw.v_table [m/s],...`` (crawlerfeed.tablefmt: ``time`` in s
  first, so that fmpy.util.read_csv and pandas.read_csv take it, each signal with its unit),
  every value in 17 significant digits (it reads back bit for bit), formatted without a
  Python call per value (crawlerfeed.floatfmt);
- ``.npz`` (numpy's np.savez layout, read by np.load): arrays ``time`` and one per signal under
  its name, the names in order in ``__signals__`` and the units as JSON in ``__units__``;
- ``.mat`` (MATLAB/Simulink, scipy.io.savemat, column vectors): ``time``, one struct per node
  with a field per signal (``r.screw.v_table``), ``units`` shaped the same, and ``signals``,
  the names in order.

Files are written to a temporary name and renamed, so a result file is complete or absent,
never half-written. The temporary file, created empty, is opened without truncating it
("r+b", not "wb"): on ext4 a file truncated and then written is flushed to disk when it is
closed (auto_da_alloc), which cost 6-9 ms for a 43 MB CSV. (Renaming it over an existing
result flushes it the same way: that safety is kept.) crawlerfeed.result_stream writes the
same files while the run computes them.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import atomic_path
from .errors import UserError

FORMATS = (".csv", ".npz", ".mat")
_MAT_NAME = re.compile(r"^[A-Za-z]\w{0,62}$")
_MAT_RESERVED = ("time", "units", "signals")


def check_out_path(path: str | Path, what: str = "--out") -> Path:
    """The result format from the extension, and a folder that takes files, checked before
    a run: a located error else."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise UserError(f"{what} {path}: write results as {', '.join(FORMATS)} (by the extension)")
    check_writable(path, what)
    return path


def check_writable(path: Path, what: str) -> None:
    """The target can take the result: not a folder, not read-only, in a folder that takes
    files (crawlerfeed.outputs.check_file)."""
    from .outputs import check_file

    check_file(path, what)


@dataclass
class Result:
    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str | None] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        span = f"t = {self.time[0]:g} to {self.time[-1]:g} s" if len(self.time) else "no rows"
        shown = ", ".join(f"{k} [{self.units.get(k) or '1'}]" for k in list(self.signals)[:6])
        more = f", ... ({len(self.signals)} in all)" if len(self.signals) > 6 else ""
        return f"<Result {len(self.time)} rows, {span}: {shown}{more}>"

    def _repr_html_(self) -> str:
        """The signals with unit, min, max and final value (Jupyter)."""
        from .reprs import fmt, table

        rows = [(k, self.units.get(k) or "1", *(fmt(float(f(v))) if len(v) else "-" for f in (np.min, np.max)),
                 fmt(float(v[-1])) if len(v) else "-") for k, v in self.signals.items()]
        span = f"{len(self.time)} rows, t = {self.time[0]:g} to {self.time[-1]:g} s" if len(self.time) else "no rows"
        return table(f"Result: {span}", rows, ("signal", "unit [SI]", "min", "max", "final"))

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no recorded signal {name!r}; recorded: {', '.join(self.signals)}") from None

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self.signals

    @property
    def names(self) -> list[str]:
        return list(self.signals)

    def final(self) -> dict[str, float]:
        """The last value of each recorded signal."""
        return {k: float(v[-1]) for k, v in self.signals.items() if len(v)}

    def window(self, t0: float, t1: float | None = None) -> "Result":
        """The rows with t0 <= time <= t1."""
        mask = self.time >= t0 - 1e-12
        if t1 is not None:
            mask &= self.time <= t1 + 1e-12
        return Result(self.time[mask], {k: v[mask] for k, v in self.signals.items()},
                      dict(self.units), dict(self.meta))

    def write(self, path: str | Path) -> Path:
        """Write the table in the format of the file's extension (.csv, .npz or .mat)."""
        path = check_out_path(path, "result file")
        try:
            return {".csv": self.to_csv, ".npz": self.to_npz, ".mat": self.to_mat}[path.suffix.lower()](path)
        except OSError as exc:   # disk full, a quota, a file-size limit: the target is left as it was
            raise write_error(path, exc) from None

    @classmethod
    def read(cls, path: str | Path) -> "Result":
        """Read a table written by write(), by the file's extension."""
        path = check_out_path(path, "result file")
        return {".csv": cls.read_csv, ".npz": cls.read_npz, ".mat": cls.read_mat}[path.suffix.lower()](path)

    def _columns(self) -> np.ndarray:
        return np.column_stack([self.time] + [self.signals[k] for k in self.signals]).astype(np.float64)

    def to_csv(self, path: str | Path) -> Path:
        """The table as CSV: by the compiled engine's writer where it is installed and a C
        compiler is found (c/cf_csv.c), else by crawlerfeed.floatfmt; the same bytes."""
        from .tablefmt import result_header

        path = Path(path)
        header = result_header(self.signals, self.units)
        columns = [self.time] + [self.signals[k] for k in self.signals]
        with atomic_path(path) as tmp, open(tmp, "r+b") as f:
            f.write((",".join(header) + "\n").encode("utf-8"))
            compiled = _compiled_table_writer()
            if compiled is None or not compiled(f, columns):
                from .floatfmt import write_table

                write_table(f, self._columns())
        return path

    @classmethod
    def read_csv(cls, path: str | Path, max_columns: int | None = None) -> "Result":
        """Read a CSV result table (crawlerfeed.tablefmt, older headers too); refuse one
        of more than `max_columns` columns before reading its body."""
        from .tablefmt import parse_result_header

        path = Path(path)
        try:
            with open(path, newline="", encoding="utf-8") as f:
                header = next(csv.reader(f))
                if max_columns is not None and len(header) > max_columns:
                    raise UserError(f"{path}:1: {len(header)} columns, more than the {max_columns} this reads; "
                                    "write fewer signals (run --record)")
                body = f.read()
        except (OSError, StopIteration, UnicodeDecodeError) as exc:
            raise UserError(f"{path}: cannot read a result table ({exc or 'empty file'})") from None
        try:
            names, units, factors = parse_result_header(header)
        except ValueError as exc:
            raise UserError(f"{path}:1: {exc}") from None
        data = _parse_rows(path, body, len(names) + 1)
        signals = {n: data[:, i + 1] * factors[n] if factors[n] != 1.0 else data[:, i + 1].copy()
                   for i, n in enumerate(names)}
        return cls(data[:, 0].copy(), signals, units)

    def to_npz(self, path: str | Path) -> Path:
        path = Path(path)
        arrays = npz_arrays(self.names, self.units, self.time, self.signals)
        with atomic_path(path) as tmp, open(tmp, "r+b") as f:
            savez(f, arrays)
        return path

    @classmethod
    def read_npz(cls, path: str | Path) -> "Result":
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                names = [str(n) for n in z["__signals__"]]
                units = json.loads(str(z["__units__"]))
                return cls(z["time"].copy(), {n: z[n].copy() for n in names}, units)
        except (OSError, KeyError, ValueError) as exc:
            raise UserError(f"{path}: not a crawlerfeed result table ({exc})") from None

    def to_mat(self, path: str | Path) -> Path:
        from scipy.io import savemat

        path = Path(path)
        content = mat_content(path, self.units, self.time, self.signals)
        with atomic_path(path) as tmp, open(tmp, "r+b") as f:
            savemat(f, content, oned_as="column", long_field_names=True)
        return path

    @classmethod
    def read_mat(cls, path: str | Path) -> "Result":
        from scipy.io import loadmat

        path = Path(path)
        try:
            m = loadmat(path, simplify_cells=True)
            names = m["signals"]
            names = [names] if isinstance(names, str) else [str(n) for n in names]
            signals, units = {}, {}
            for name in names:
                node, _, port = name.partition(".")
                signals[name] = np.atleast_1d(np.asarray(m[node][port], np.float64))
                units[name] = m["units"][node][port]
            return cls(np.atleast_1d(np.asarray(m["time"], np.float64)), signals, units)
        except (OSError, KeyError, ValueError, TypeError) as exc:
            raise UserError(f"{path}: not a crawlerfeed result table ({exc})") from None


def write_error(path: Path, exc: OSError) -> UserError:
    """A result file that could not be written (disk full, a quota, a size limit), located."""
    return UserError(f"{path}: cannot write the result table ({exc.strerror or exc}); the file was not written")


def npz_arrays(names, units, time, signals) -> dict[str, np.ndarray]:
    """The members of a result's .npz in their order: time, __signals__, __units__, then each
    signal (`signals`: name -> values)."""
    arrays = {"time": np.asarray(time, np.float64), "__signals__": np.array(list(names), dtype=str),
              "__units__": np.array(json.dumps({k: units.get(k) for k in names}))}
    arrays.update({k: np.asarray(signals[k], np.float64) for k in names})
    return arrays


def mat_content(path: Path, units, time, signals) -> dict:
    """What scipy.io.savemat writes for a result: time, one struct per node (its fields in
    the signals' order), units shaped the same, signals; UserError for a name MATLAB cannot
    hold."""
    nodes: dict[str, dict] = {}
    shaped: dict[str, dict] = {}
    for name, values in signals.items():
        node, _, port = name.partition(".")
        for part in (node, port):
            if not _MAT_NAME.match(part) or part in _MAT_RESERVED:
                raise UserError(f"{path}: signal {name!r}: {part!r} cannot be a MATLAB field name "
                                f"(a letter first, at most 63 characters, not {', '.join(_MAT_RESERVED)})")
        nodes.setdefault(node, {})[port] = np.asarray(values, np.float64)
        shaped.setdefault(node, {})[port] = units.get(name) or "1"
    return {"time": np.asarray(time, np.float64), **nodes, "units": shaped,
            "signals": np.array(list(signals), dtype=object)}


def savez(f, arrays: dict[str, np.ndarray], data=None) -> None:
    """np.savez's file (an uncompressed zip of NAME.npy members, read by np.load), each
    contiguous array's bytes handed to the zip member as they lie in memory: np.savez copies
    every array into a buffer first (format.write_array on a file that is not a real one).
    `data(member, name, a)` writes a 1-D array's bytes when given (default member.write)."""
    import zipfile

    from numpy.lib import format as npy

    with zipfile.ZipFile(f, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, a in arrays.items():
            with zf.open(name + ".npy", "w", force_zip64=True) as member:
                if a.dtype.hasobject or not a.flags.c_contiguous or a.ndim != 1:
                    npy.write_array(member, a, allow_pickle=False)
                else:
                    npy.write_array_header_1_0(member, npy.header_data_from_array_1_0(a))
                    if data is None:
                        member.write(a.data)
                    else:
                        data(member, name, a)


def compiled_row_formatter(ncols: int, chunk_rows: int):
    """format(rows) -> the CSV text of a row-major block of rows, by the compiled engine's
    writer (a plug-in), or None."""
    from . import plugins

    try:
        engine = plugins.get(plugins.ENGINES, "compiled")
    except plugins.PluginError:
        return None
    make = getattr(engine, "row_formatter", None)
    return make(ncols, chunk_rows) if make is not None else None


def _compiled_table_writer():
    """write_table(f, columns) -> bool of the compiled engine (a plug-in), or None."""
    from . import plugins

    try:
        engine = plugins.get(plugins.ENGINES, "compiled")
    except plugins.PluginError:
        return None
    return getattr(engine, "write_table", None)


def _parse_rows(path: Path, body: str, ncols: int) -> np.ndarray:
    """The CSV body as an (n, ncols) float array (numpy's C parser)."""
    import io

    if not body.strip():
        return np.empty((0, ncols))
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
    except ValueError as exc:
        raise UserError(f"{path}: {exc}") from None
    if data.size == 0:
        return np.empty((0, ncols))
    if data.shape[1] != ncols:
        raise UserError(f"{path}: {data.shape[1]} columns of data but {ncols} in the header")
    return data
