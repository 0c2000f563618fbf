"""scipy.linalg's answers remembered by content (crawlerfeed/linalg_cache.py on
crawlerfeed/memo.py's ArrayStore): read back bit for bit and in scipy's memory order, equal
to scipy's own answer (computed here, memo off), a damaged or foreign file computed again and
never used, nothing kept with CRAWLERFEED_MEMO=off; a second process that sets up the dual
drive imports no scipy and builds the very same matrices."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from crawlerfeed import linalg_cache, memo

ROOT = Path(__file__).resolve().parents[1]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal to the last bit, with the same dtype, shape and memory order."""
    return (a.dtype == b.dtype and a.shape == b.shape and a.tobytes(order="A") == b.tobytes(order="A")
            and a.flags.c_contiguous == b.flags.c_contiguous and a.flags.f_contiguous == b.flags.f_contiguous)


def _chain(n=12):
    """A small stiffness / mass pair and a non-symmetric matrix, with nothing special in their bits."""
    rng = np.random.default_rng(7)
    X = rng.standard_normal((n, n))
    K = X @ X.T + n * np.eye(n)
    M = np.eye(n) + 0.1 * np.diag(rng.random(n))
    return K, M, rng.standard_normal((n, n))


@pytest.fixture
def store_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("CRAWLERFEED_MEMO", str(tmp_path))
    return tmp_path / "arrays"


def _counting(values):
    calls = []

    def compute():
        calls.append(1)
        return values
    return compute, calls


def test_arrays_read_back_bit_for_bit_in_their_order(store_dir):
    values = (np.asfortranarray(np.arange(12.0).reshape(3, 4) / 7.0), np.array([1 + 2j, -0.0, np.nan]),
              np.arange(5, dtype=np.int32), np.array(3.25), np.zeros((0, 3)))
    compute, calls = _counting(values)
    first = memo.ArrayStore("probe", lambda: "t").remembered("k1", compute)
    again = memo.ArrayStore("probe", lambda: "t").remembered("k1", compute)  # another process's store
    assert calls == [1] and len(again) == len(values)
    for a, b in zip(values, again):
        assert _same(a, b) and b.flags.writeable and b.flags.aligned
    assert first[0] is values[0]  # computed: scipy's own arrays, untouched
    assert memo.ArrayStore("probe", lambda: "other").remembered("k1", compute) and calls == [1, 1]  # other tag


@pytest.mark.parametrize("damage", ["truncated", "flipped byte", "another key", "not json", "empty"])
def test_a_damaged_file_is_computed_again_and_replaced(store_dir, damage):
    values = (np.linspace(0.0, 1.0, 50).reshape(5, 10), np.array([2.0, 3.0]))
    store = memo.ArrayStore("probe", lambda: "t")
    store.remembered("k1", lambda: values)
    store.remembered("k2", lambda: (np.ones(3),))
    path, other = store.path("k1"), store.path("k2")
    data = path.read_bytes()
    path.write_bytes({"truncated": data[:-9], "flipped byte": data[:-5] + bytes([data[-5] ^ 1]) + data[-4:],
                      "another key": other.read_bytes(), "not json": b"{\n" + data, "empty": b""}[damage])
    compute, calls = _counting(values)
    got = memo.ArrayStore("probe", lambda: "t").remembered("k1", compute)
    assert calls == [1] and all(_same(a, b) for a, b in zip(values, got))
    got = memo.ArrayStore("probe", lambda: "t").remembered("k1", compute)  # the file was written anew
    assert calls == [1] and all(_same(a, b) for a, b in zip(values, got))


def test_a_file_others_can_write_is_not_read(store_dir):
    store = memo.ArrayStore("probe", lambda: "t")
    store.remembered("k1", lambda: (np.ones(2),))
    os.chmod(store.path("k1"), 0o662)
    compute, calls = _counting((np.zeros(2),))
    assert _same(store.remembered("k1", compute)[0], np.zeros(2)) and calls == [1]


def test_off_computes_every_time_and_keeps_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("CRAWLERFEED_MEMO", "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    compute, calls = _counting((np.ones(2),))
    store = memo.ArrayStore("probe", lambda: "t")
    store.remembered("k1", compute)
    store.remembered("k1", compute)
    assert calls == [1, 1] and not list(tmp_path.rglob("*.arrays"))
    K, M, X = _chain()
    assert all(_same(a, b) for a, b in zip(linalg_cache.eigh(K, M), scipy.linalg.eigh(K, M)))


def test_a_strided_answer_is_not_kept(store_dir):
    compute, calls = _counting((np.arange(10.0)[::2],))
    store = memo.ArrayStore("probe", lambda: "t")
    store.remembered("k1", compute)
    store.remembered("k1", compute)
    assert calls == [1, 1] and not list(store_dir.glob("*.arrays"))


def test_remembered_linalg_is_scipys_answer(store_dir):
    """eigh (Fortran-ordered vectors), eig (complex) and expm, computed and then read back,
    against scipy.linalg called directly: the same bits and memory order (tolerance 0)."""
    K, M, X = _chain()
    truth = {"eigh": scipy.linalg.eigh(K, M), "eig": scipy.linalg.eig(X), "expm": (scipy.linalg.expm(0.1 * X),)}
    for _ in range(2):  # computed, then from the files
        got = {"eigh": linalg_cache.eigh(K, M), "eig": linalg_cache.eig(X), "expm": (linalg_cache.expm(0.1 * X),)}
        for name in truth:
            assert all(_same(a, b) for a, b in zip(truth[name], got[name])), name
    assert len(list(store_dir.glob("linalg-*.arrays"))) == 3
    # another question (one bit of one input) is another file
    K2 = K.copy()
    K2[0, 0] = np.nextafter(K2[0, 0], np.inf)
    assert _same(linalg_cache.eigh(K2, M)[1], scipy.linalg.eigh(K2, M)[1])
    assert len(list(store_dir.glob("linalg-*.arrays"))) == 4


PROBE = """
import hashlib, sys
from crawlerfeed.cli import main
from crawlerfeed.diagram import load_spec
from crawlerfeed.diagram.plan import plan
main(["check", {path!r}])
d = plan(load_spec({path!r}))
h = hashlib.sha256()
for node in d.nodes.values():
    b = node.block
    for a in ("M", "K0", "C0", "Minv"):
        if hasattr(b, a):
            h.update(getattr(b, a).tobytes())
    if getattr(b, "modal", None) is not None:
        t = b.truncated
        for a in (b.modal.lam, b.modal.beta, b.modal.Cz, b.modal.Cr, t.D, t.Cm):
            h.update(a.tobytes())
    if type(b).__name__ in ("MotorLoop", "CrawlerBelt"):
        b._discretise(1e-4)
        h.update(repr(getattr(b, "_d", None) or b._P).encode())
print(h.hexdigest(), "scipy" in sys.modules)
"""


def _probe(memo_setting) -> list[str]:
    env = {**os.environ, "CRAWLERFEED_MEMO": str(memo_setting)}
    code = PROBE.format(path=str(ROOT / "scenarios" / "dual_drive.yaml"))
    # outside the checkout: `python -c` puts the working directory first on sys.path, and the
    # checkout's crawlerfeed/ (without blocks/, which an install places under it) would shadow the install
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300,
                          cwd=tempfile.gettempdir())
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()[-2:]


def test_second_process_sets_up_the_dual_drive_without_scipy_and_the_same_bits(tmp_path):
    """check + plan of the dual drive: the screw's mass, stiffness and damping matrices, its
    modes and the loops' step tables hashed. Without a store (scipy every time), with a new
    store (scipy, kept) and from that store (no scipy) they hash alike."""
    computed = _probe("off")
    assert computed[1] == "True"
    first = _probe(tmp_path / "memo")
    second = _probe(tmp_path / "memo")
    assert first == computed
    assert second == [computed[0], "False"]
    kept = list((tmp_path / "memo" / "arrays").glob("linalg-*.arrays"))
    assert kept and all(json.loads(p.read_bytes().split(b"\n", 1)[0])["sha256"] for p in kept)


def test_past_the_limit_the_least_recently_used_half_goes(store_dir, monkeypatch):
    monkeypatch.setattr(memo, "ARRAY_FILES", 4)
    store = memo.ArrayStore("probe", lambda: "t")
    for i in range(4):
        store.remembered(f"k{i}", lambda i=i: (np.full(2, float(i)),))
        os.utime(store.path(f"k{i}"), ns=(10**18 + i, 10**18 + i))   # k0 the oldest
    store.remembered("k0", lambda: pytest.fail("k0 is kept"))           # read: now the newest
    store.remembered("k4", lambda: (np.ones(1),))                       # the fifth: prune to 2
    left = sorted(p.name.rsplit("-", 1)[1] for p in store_dir.glob("*.arrays"))
    assert left == ["k0.arrays", "k4.arrays"]
