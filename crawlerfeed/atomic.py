"""Files written completely or not at all: write to a temporary name beside the target, then
rename it over the target; on any failure the temporary file is removed and the target is
left as it was."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator


def umask() -> int:
    """The process's umask (os.umask can only be read by setting it, so it is set back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on a clean exit it becomes `path` (with the
    permissions a newly created file would get), otherwise it is deleted."""
    path = Path(path)
    with _deferred(path) as tmp:
        yield tmp
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)


def write_text_files(files: dict[Path, str]) -> None:
    """Write several text files so that either all of them are replaced or none is."""
    with contextlib.ExitStack() as stack:
        tmps = []
        for path, text in files.items():
            tmp = stack.enter_context(_deferred(path))
            tmp.write_text(text, encoding="utf-8")
            tmps.append((tmp, path))
        mode = 0o666 & ~umask()
        for tmp, path in tmps:
            os.chmod(tmp, mode)
            os.replace(tmp, path)


@contextlib.contextmanager
def _deferred(path: Path) -> Iterator[Path]:
    """A temporary path beside `path` that is deleted on exit unless renamed before."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part" + path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
