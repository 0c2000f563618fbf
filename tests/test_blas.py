"""One BLAS thread around the engine's linear algebra (crawlerfeed/blas.py): the limit is
restored after the block, except when a process was forked inside it."""

from __future__ import annotations

import os

import numpy as np  # noqa: F401 - loads the BLAS threadpoolctl finds
import pytest
from threadpoolctl import threadpool_info

from crawlerfeed.blas import one_thread


def _threads() -> list[int]:
    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]


@pytest.fixture
def two_threads():
    from threadpoolctl import threadpool_limits

    if not _threads():
        pytest.skip("no BLAS that threadpoolctl can limit")
    with threadpool_limits(limits=2, user_api="blas"):
        yield


def test_the_limit_is_restored_after_the_block(two_threads):
    before = _threads()
    with one_thread():
        assert set(_threads()) == {1}
    assert _threads() == before


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_fork_inside_the_block_keeps_one_thread(two_threads):
    # restoring would start OpenBLAS's pool again, which spins on the child's core
    with one_thread():
        pid = os.fork()
        if pid == 0:
            os._exit(0)
        os.waitpid(pid, 0)
    assert set(_threads()) == {1}
