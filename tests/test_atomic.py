"""Results are written completely or not at all, with the permissions of a normal new file."""

import os

import numpy as np
import pytest

from crawlerfeed.atomic import atomic_path, write_text_files
from crawlerfeed.results import Result


def test_written_file_has_the_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        path = Result(np.array([0.0, 1.0]), {"a.y": np.array([1.0, 2.0])}, {"a.y": "m"}).to_csv(tmp_path / "r.csv")
    finally:
        os.umask(old)
    assert os.stat(path).st_mode & 0o777 == 0o644
    assert Result.read_csv(path)["a.y"].tolist() == [1.0, 2.0]


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "keep.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(path) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_several_files_are_replaced_together_or_not_at_all(tmp_path):
    a, b = tmp_path / "a.md", tmp_path / "sub" / "b.json"
    write_text_files({a: "A", b: "B"})
    assert (a.read_text(), b.read_text()) == ("A", "B")
    with pytest.raises(TypeError):
        write_text_files({a: "A2", b: None})  # the second write fails before any rename
    assert (a.read_text(), b.read_text()) == ("A", "B")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.md", "b.json", "sub"]
