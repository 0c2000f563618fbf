"""Test-session hooks."""

import os
import sys

import pytest

_STATUS = {"exit": 0}

# One OpenBLAS thread in every test process and the processes it starts (read when numpy and
# scipy load their OpenBLAS, so before their import; an explicit setting wins). The suite
# already runs one process per core (pytest-xdist), its matrices are small, and the engine
# limits BLAS to one thread around its own linear algebra (crawlerfeed.blas.one_thread): the
# pool's threads only contended with the other workers and spun after each call and at each
# start (~0.1 s of CPU per process and library, measured: a robustness case 0.30 -> 0.12 s of
# CPU, five physics test files 28 -> 22 s). test_blas sets its own limits with threadpoolctl.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# FMU nodes in this process: the FMU import tests inspect FMUBlock itself; the worker-process
# isolation (the CLI's default for foreign FMUs) is tested end to end by test_robustness
os.environ.setdefault("CRAWLERFEED_ISOLATE_FMUS", "off")


def pytest_sessionfinish(session, exitstatus):
    _STATUS["exit"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """A session that loaded an FMU binary unsafe at a normal exit (PythonFMU's, see
    crawlerfeed.fmus.fmu_block.loaded_unsafe_at_exit) ends with os._exit once the report is
    out, so that the binary's faulty exit code cannot abort a passing run."""
    archive = sys.modules.get("crawlerfeed.fmus.fmu_archive")
    if archive is not None:  # os._exit skips atexit: no FMU extraction folder left behind
        archive.remove_all_extractions()
    fmu_block = sys.modules.get("crawlerfeed.fmus.fmu_block")
    if fmu_block is not None and fmu_block.loaded_unsafe_at_exit():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_STATUS["exit"])
