"""Values remembered across processes, keyed by content: what a command derived once (a
unit conversion by pint, the coupling's stability verdict for a diagram) is read back by the
next command that asks the same question, instead of computed again.

A Store is one small JSON file per user, per kind and per `tag` (what the answers depend on
besides the question: pint's installation for units, the installed sources for a verdict;
another tag is another file). It is read once per process and written back at exit, merged
with what other processes added meanwhile. Only answers are kept: a question that raised is
asked again. Floats go through JSON's repr, which round-trips exactly.

CRAWLERFEED_MEMO=off turns every store off; CRAWLERFEED_MEMO=DIR puts them in DIR. The
folder (default: memo/ in the user's cache folder, $XDG_CACHE_HOME/crawlerfeed or
~/.cache/crawlerfeed, beside the compile cache: nothing is left in the temporary folder) is
created private; a folder
or file another user owns, or others can write, is not read.

Arrays (numbers a JSON file would not hold compactly: a modal basis, a matrix exponential)
are kept by an ArrayStore, one file per question under arrays/ in the same folder, each
with the SHA-256 of its content, verified when read: a file cut short, altered, or stored
for another question is computed again and replaced, never used.
"""

from __future__ import annotations

import atexit
import dataclasses
import hashlib
import json
import math
import os
import stat
from pathlib import Path
from typing import Any, Callable

from .errors import Location
from .userdirs import cache_home

LIMIT = 20_000  # entries per store: a sweep over many written values cannot grow it without bound
ARRAY_FILES = 4_000  # files an ArrayStore keeps; past that the least recently used half goes


def folder() -> Path | None:
    where = os.environ.get("CRAWLERFEED_MEMO", "")
    if where.lower() in ("off", "0", "no"):
        return None
    return Path(where) if where else cache_home() / "memo"


def _trusted(path: Path) -> bool:
    """The file's folder, and the file if it exists, owned by this user and writable by no
    one else."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    for p in (path.parent, path):
        try:
            st = os.stat(p)
        except FileNotFoundError:
            return p is path
        except OSError:
            return False
        if (uid is not None and st.st_uid != uid) or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            return False
    return True


def _read(path: Path | None) -> dict[str, Any]:
    if path is None or not path.exists() or not _trusted(path):
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return {}
    return data if isinstance(data, dict) else {}


class Store:
    """Answers of one kind: remembered(key, compute) -> compute()'s value, kept for next time."""

    def __init__(self, kind: str, tag: Callable[[], str | None]):
        self.kind, self._tag = kind, tag      # tag() -> None: nothing to key on, nothing kept
        self._table: dict[str, Any] | None = None
        self._added: dict[str, Any] = {}

    def path(self) -> Path | None:
        d = folder()
        tag = self._tag() if d is not None else None
        if tag is None:
            return None
        return d / f"{self.kind}-{hashlib.sha256(tag.encode()).hexdigest()[:16]}.json"

    def _load(self) -> dict[str, Any]:
        if self._table is None:
            self._table = _read(self.path())
        return self._table

    def remembered(self, key: str, compute: Callable[[], Any]) -> Any:
        table = self._load()
        if key in table:
            return table[key]
        value = compute()
        if len(table) < LIMIT:
            if not self._added:
                atexit.register(self.flush)
            table[key] = self._added[key] = value
        return value

    def forget(self) -> None:
        """Read the file again on next use (after CRAWLERFEED_MEMO changed, in tests)."""
        self._table, self._added = None, {}

    def flush(self) -> None:
        """Write what this process added, merged with the file as it is now; never raises."""
        path = self.path()
        if path is None or not self._added:
            return
        try:
            path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
            if not _trusted(path):
                return
            merged = {**_read(path), **self._added}
            tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                json.dump(merged, fh)
            os.replace(tmp, path)
            self._added.clear()
        except (OSError, ValueError, TypeError):
            pass


class ArrayStore:
    """Arrays of one kind: remembered(key, compute) -> compute()'s tuple of numpy arrays,
    bit for bit and in the same memory order (C or Fortran), read back from a verified file
    by the next process that asks. Answers with an array in neither order, or of a dtype
    that is not plain numbers, are computed every time.

    File (arrays/<kind>-<tag hash>-<key>.arrays): one JSON line {"key", "arrays": [[dtype,
    shape, order], ...], "sha256"} and the arrays' bytes; sha256 is that of the key, the
    array list and the bytes."""

    def __init__(self, kind: str, tag: Callable[[], str | None]):
        self.kind, self._tag = kind, tag      # tag() -> None: nothing to key on, nothing kept
        self._tag_hash: str | None = None

    def path(self, key: str) -> Path | None:
        d = folder()
        if d is None:
            return None
        if self._tag_hash is None:
            tag = self._tag()
            if tag is None:
                return None
            self._tag_hash = hashlib.sha256(tag.encode()).hexdigest()[:16]
        return d / "arrays" / f"{self.kind}-{self._tag_hash}-{key}.arrays"

    def remembered(self, key: str, compute: Callable[[], tuple]) -> tuple:
        path = self.path(key)
        if path is not None:
            found = _read_arrays(path, key)
            if found is not None:
                return found
        value = tuple(compute())
        if path is not None:
            _write_arrays(path, key, value)
        return value


def _layout(a) -> str | None:
    """'C' or 'F' (the order the array's bytes are kept in), None for a strided view or a
    dtype that is not plain numbers (object, structured, ...)."""
    if a.dtype.kind not in "biufc" or a.dtype.fields is not None:
        return None
    if a.flags.c_contiguous:
        return "C"
    return "F" if a.flags.f_contiguous else None


def _seal(key: str, meta: list, body: bytes) -> str:
    h = hashlib.sha256(key.encode() + b"\0" + json.dumps(meta).encode() + b"\0")
    h.update(body)
    return h.hexdigest()


def _read_arrays(path: Path, key: str) -> tuple | None:
    """The arrays kept in `path` for `key`, or None (absent, untrusted, not this key's,
    not matching its SHA-256: computed again)."""
    try:
        if not _trusted(path.parent) or not _trusted(path):
            return None
        data = path.read_bytes()
    except OSError:
        return None
    try:
        import numpy as np

        end = data.index(b"\n")
        head = json.loads(data[:end])
        meta, body = head["arrays"], memoryview(data)[end + 1:]
        if head["key"] != key or head["sha256"] != _seal(key, meta, body):
            return None
        out, at = [], 0
        for dtype, shape, order in meta:
            dt = np.dtype(dtype)
            if not all(type(k) is int and k >= 0 for k in shape):
                return None
            n = dt.itemsize * math.prod(shape)
            if order not in ("C", "F") or dt.kind not in "biufc" or at + n > len(body):
                return None
            flat = np.frombuffer(body, dt, count=n // dt.itemsize, offset=at)
            out.append(flat.reshape(shape, order=order).copy(order=order))  # own, aligned, writable
            at += n
        if at != len(body):
            return None
    except (ValueError, TypeError, KeyError, UnicodeDecodeError):
        return None
    try:
        os.utime(path)  # used: the last to go when the folder is pruned
    except OSError:
        pass
    return tuple(out)


def _write_arrays(path: Path, key: str, value: tuple) -> None:
    """Keep `value` in `path` (atomically, private); never raises."""
    try:
        orders = [_layout(a) for a in value]
        if None in orders:
            return
        meta = [[a.dtype.str, list(a.shape), o] for a, o in zip(value, orders)]
        body = b"".join(a.tobytes(order=o) for a, o in zip(value, orders))
        head = json.dumps({"key": key, "arrays": meta, "sha256": _seal(key, meta, body)}).encode()
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        if not _trusted(path.parent) or not _trusted(path):
            return
        tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(head + b"\n" + body)
        os.replace(tmp, path)
        _prune(path.parent)
    except (OSError, ValueError, TypeError, AttributeError):
        pass


def _prune(where: Path) -> None:
    """More than ARRAY_FILES files: remove the least recently used half."""
    files = [p for p in where.iterdir() if p.suffix == ".arrays"]
    if len(files) <= ARRAY_FILES:
        return
    def used(p):
        try:
            return p.stat().st_mtime_ns
        except OSError:
            return 0
    for p in sorted(files, key=used)[:len(files) - ARRAY_FILES // 2]:
        try:
            p.unlink()
        except OSError:
            pass


def installed_sources(*packages: str) -> str | None:
    """A tag of the installed sources of `packages` (every .py file's path, size and
    modification time): any edit gives another tag."""
    import importlib.util

    parts = []
    for name in packages:
        spec = importlib.util.find_spec(name)
        for root in (spec.submodule_search_locations or []) if spec else []:
            for dirpath, dirnames, files in os.walk(root):
                dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
                for f in sorted(files):
                    if f.endswith(".py"):
                        st = os.stat(os.path.join(dirpath, f))
                        parts.append(f"{dirpath}/{f}:{st.st_size}:{st.st_mtime_ns}")
    return "\n".join(parts) if parts else None


def digest(obj: Any) -> str:
    """A key for a value built of dicts, sequences, dataclasses (the fields that take part in
    their equality), numbers, strings, paths (with their file's size and time) and numpy
    arrays (by their bytes), with the file locations left out; TypeError for anything else."""
    h = hashlib.sha256()
    _feed(h, obj)
    return h.hexdigest()


def _feed(h, obj) -> None:
    if isinstance(obj, Location):  # where a value was written is no part of it
        h.update(b"@;")
    elif obj is None or isinstance(obj, (bool, int, float, str, complex)):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    elif isinstance(obj, dict):
        h.update(b"{")
        for k in sorted(obj, key=repr):
            _feed(h, k)
            _feed(h, obj[k])
        h.update(b"}")
    elif isinstance(obj, (list, tuple)):
        h.update(b"[")
        for v in obj:
            _feed(h, v)
        h.update(b"]")
    elif isinstance(obj, Path):
        try:
            st = obj.stat()
            h.update(f"path:{obj}:{st.st_size}:{st.st_mtime_ns};".encode())
        except OSError:
            h.update(f"path:{obj}:missing;".encode())
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        h.update(f"<{type(obj).__qualname__}".encode())
        for f in dataclasses.fields(obj):
            if not f.compare:  # not part of the value (where it was written)
                continue
            h.update(f.name.encode())
            _feed(h, getattr(obj, f.name))
        h.update(b">")
    elif hasattr(obj, "tobytes") and hasattr(obj, "dtype"):
        h.update(f"nd:{obj.dtype}:{getattr(obj, 'shape', ())};".encode() + obj.tobytes())
    elif hasattr(obj, "items"):  # a mapping that is no dict (MappingProxyType)
        _feed(h, dict(obj.items()))
    else:
        raise TypeError(f"no content key for {type(obj).__name__}")
