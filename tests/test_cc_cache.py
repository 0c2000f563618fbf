"""The compile cache cannot be poisoned: a folder others can write (mode 0777, 0770, another
user's) is refused with one warning, nothing planted in it is loaded and nothing in it is
written; in the user's own folder an artefact whose content does not match its SHA-256 record
(planted, or truncated: it used to crash Python with SIGBUS) is rebuilt, never loaded. With
the cache off nothing is left behind: the robustness case
compiled_engine_cache_off_leaves_nothing. The planted code is a library (and an object)
whose constructor writes a marker file: the marker must never appear. See docs/robustness.md.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXE = Path(sys.executable).with_name("crawlerfeed")
CLI = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "crawlerfeed.cli"]
GOOD = """\
experiment: {stop: 0.01 s, step: 1 ms}
nodes:
  force: {type: constant, parameters: {value: 2}}
  body: {type: mass, parameters: {m: 4 kg}}
connections: [force.y -> body.F]
record: [body.x, body.v]
"""


EVIL_C = r"""
#include <stdio.h>
#include <stdlib.h>
__attribute__((constructor)) static void planted(void) {
    const char *marker = getenv("CF_MARKER");
    FILE *f = marker ? fopen(marker, "w") : NULL;
    if (f) { fputs("planted code ran\n", f); fclose(f); }
}
"""
ENGINE_RUN = ["run", "@D@", "--quiet", "--engine", "compiled", "--json"]


def _cache_run(work: Path, cache: Path, argv=ENGINE_RUN, **env) -> subprocess.CompletedProcess:
    (work / "tmp").mkdir(exist_ok=True)
    env = {**os.environ, "TMPDIR": str(work / "tmp"), "CRAWLERFEED_CC_CACHE": str(cache),
           "CF_MARKER": str(work / "marker"), **env}
    return subprocess.run(CLI + [a.replace("@D@", str(work / "d.yaml")) for a in argv], cwd=work, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def evil_library(tmp_path_factory) -> Path:
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    folder = tmp_path_factory.mktemp("evil")
    (folder / "evil.c").write_text(EVIL_C)
    subprocess.run([cc, "-shared", "-fPIC", "-o", str(folder / "evil.so"), str(folder / "evil.c")], check=True)
    subprocess.run([cc, "-c", "-fPIC", "-o", str(folder / "evil.o"), str(folder / "evil.c")], check=True)
    return folder / "evil.so"


def _plant(cache: Path, evil: Path, *, record: bool) -> list[Path]:
    """Every library of the cache replaced by the planted one (with a matching hash record
    when `record`: an attacker who can write the folder; else a stale record)."""
    import hashlib

    libs = sorted(cache.glob("*.so")) + sorted(cache.glob("*.o"))   # libraries and the objects linked into them
    assert libs, "the first run cached no library"
    for lib in libs:
        planted = evil.with_suffix(lib.suffix).read_bytes()
        lib.write_bytes(planted)
        if record:
            (cache / f"{lib.name}.sha256").write_text(hashlib.sha256(planted).hexdigest() + "\n")
    return libs


def _assert_clean_run(work: Path, proc) -> None:
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert not (work / "marker").exists(), "a planted library was loaded"
    assert not [p for p in (work / "tmp").iterdir()], list((work / "tmp").iterdir())


@pytest.fixture(scope="module")
def filled_cache(tmp_path_factory):
    """A compile cache filled by one compiled run (own folder, mode 0700), and that run."""
    work = tmp_path_factory.mktemp("filled")
    (work / "d.yaml").write_text(GOOD)
    first = _cache_run(work, work / "cache")
    _assert_clean_run(work, first)
    assert (work / "cache").stat().st_mode & 0o777 == 0o700
    return work / "cache", first


def _copy_cache(filled, tmp_path: Path) -> Path:
    (tmp_path / "d.yaml").write_text(GOOD)
    shutil.copytree(filled[0], tmp_path / "cache")
    return tmp_path / "cache"


@pytest.mark.parametrize("how", ["mode_0777", "other_owner", "group_writable"])
def test_cache_not_private_is_not_used(how, tmp_path, evil_library, filled_cache):
    """A cache folder others can write (or another user owns) is refused with one warning,
    and nothing planted in it is loaded, even with a matching hash record."""
    if how == "other_owner" and os.geteuid() != 0:
        pytest.skip("giving a folder to another user needs root")
    cache = _copy_cache(filled_cache, tmp_path)
    _plant(cache, evil_library, record=True)
    planted = {p.name: p.read_bytes() for p in cache.iterdir()}
    if how == "mode_0777":
        os.chmod(cache, 0o777)
    elif how == "group_writable":
        os.chmod(cache, 0o770)
    else:
        os.chown(cache, 65534, 65534)
    proc = _cache_run(tmp_path, cache)
    _assert_clean_run(tmp_path, proc)
    assert re.search(r"warning: not using the compile cache .*cache: it is (owned by uid 65534|writable by)",
                     proc.stderr), proc.stderr
    assert "private temporary folder" in proc.stderr
    assert {p.name: p.read_bytes() for p in cache.iterdir()} == planted, "a refused cache folder was written to"


@pytest.mark.parametrize("how", ["planted_without_record", "truncated"])
def test_cache_entry_not_matching_its_hash_is_rebuilt(how, tmp_path, evil_library, filled_cache):
    """In the user's own cache, a library whose content does not match its record (planted,
    or cut short: it used to crash Python with SIGBUS) is rebuilt, never loaded."""
    import hashlib

    cache, first = _copy_cache(filled_cache, tmp_path), filled_cache[1]
    if how == "truncated":
        libs = sorted(cache.glob("*.so"))
        for lib in libs:
            lib.write_bytes(lib.read_bytes()[: lib.stat().st_size // 3])
    else:
        libs = _plant(cache, evil_library, record=False)
    proc = _cache_run(tmp_path, cache)
    _assert_clean_run(tmp_path, proc)
    def summary(p):
        return {k: v for k, v in json.loads(p.stdout).items() if k not in ("wall_s", "diagram")}
    assert summary(proc) == summary(first)
    for lib in libs:   # rebuilt, and its record matches again
        assert (cache / f"{lib.name}.sha256").read_text().strip() == hashlib.sha256(lib.read_bytes()).hexdigest()


def test_cache_default_is_the_users_cache_folder(tmp_path, monkeypatch):
    """Without CRAWLERFEED_CC_CACHE: $XDG_CACHE_HOME/crawlerfeed (absolute only), else
    ~/.cache/crawlerfeed; never a shared temporary folder."""
    from crawlerfeed.fmus import cc_cache

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cc_cache.default_dir() == tmp_path / "xdg" / "crawlerfeed"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cc_cache.default_dir() == tmp_path / "home" / ".cache" / "crawlerfeed"
