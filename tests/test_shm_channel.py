"""The isolation channel (fmus/shm_channel.py) between this process and a forked answerer:
every call answered with its own values and no wake-up lost, spinning or sleeping, on a
machine taken as crowded or as having processors to spare.

A lost wake-up would leave a side asleep until its slice ends: the slices here are 5 s and
every wait must succeed within one, so a lost wake-up fails the test instead of slowing it.
"""

from __future__ import annotations

import os
import sys

import pytest

from crawlerfeed.fmus import shm_channel as sc

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="futex waits: Linux")
SLICE = 5.0


def _answerer(ch: sc.Channel) -> None:
    """The worker's side: y = 2 u + t + h, op 0 ends."""
    last = 0
    while True:
        seq = ch.next_request(last, SLICE)
        if seq is None:
            os._exit(3)  # no request within a slice: the caller's post was lost
        last, op = seq, ch.op.value  # read before the reply: the next call may follow at once
        ch.y[0] = 2.0 * ch.u[0] + ch.th[0] + ch.th[1]
        ch.y[1] = float(op)
        ch.reply(seq, 0)
        if op == 0:
            os._exit(0)


@pytest.mark.parametrize("crowded", [True, False], ids=["crowded", "spare"])
@pytest.mark.parametrize("spin", ["adaptive", "never"])
def test_every_call_is_answered_with_its_own_values(crowded, spin, monkeypatch):
    monkeypatch.setattr(sc.Channel, "_look", lambda self, count: setattr(self, "crowded", crowded))
    if spin == "never":  # every wait goes to sleep: each post must wake the other side
        monkeypatch.setattr(sc, "SPIN_MAX_NS", 0)
        monkeypatch.setattr(sc, "SPARE_SPIN_NS", 0)
        monkeypatch.setattr(sc, "SPIN_MIN_NS", 0)
        monkeypatch.setattr(sc, "PROBE_NS", 0)
    ch = sc.Channel()
    ch.ports(1, 2)
    if spin == "never":
        ch.spin = 0
    pid = os.fork()
    if pid == 0:
        try:
            _answerer(ch)
        finally:
            os._exit(4)
    try:
        for k in range(1, 3001):
            seq = ch.post(k % 7 + 1, k * 1e-4, 1e-4, [float(k)])
            assert ch.answered(seq, SLICE), f"call {k} not answered within {SLICE} s"
            assert ch.status.value == 0 and ch.y[1] == k % 7 + 1
            assert ch.y[0] == 2.0 * k + k * 1e-4 + 1e-4
        seq = ch.post(0, 0.0, 0.0, [0.0])
        assert ch.answered(seq, SLICE)
    finally:
        _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
    assert sum(ch.waits) >= 3001
    if spin == "never":
        assert ch.waits[sc.SPUN] == 0


def test_spinning_is_tried_where_waits_get_a_processor_and_backs_off_where_not(monkeypatch):
    """The run-queue delay per wait over a window decides: a low window starts a trial of
    spinning, a trial that waited for a processor ends it and doubles the windows before
    the next trial."""
    ch = sc.Channel()
    total = [0]

    def look(delay_per_wait):  # the next look, after the waits of the window, at that delay
        n = ch._next_look - ch._count if ch._count else 1
        total[0] += delay_per_wait * n
        ch._count += n
        ch._look(ch._count)

    monkeypatch.setattr(sc, "_runqueue_delay", lambda: total[0])
    monkeypatch.setattr(sc, "_runnable", lambda: sc._NCPU + 1)  # more runnable threads than processors
    assert ch.crowded  # at the start: as on a crowded machine
    look(0)
    look(sc.CROWDED_NS / 2)  # a window without waiting for a processor: a trial
    assert not ch.crowded and ch._next_look - ch._count == sc.TRIAL
    look(15 * sc.CROWDED_NS)  # the trial waited for a processor: crowded, next trial in 2 windows
    assert ch.crowded and ch._backoff == 2
    look(0)
    assert ch.crowded
    look(0)
    assert not ch.crowded
    look(0)  # the trial holds: spinning goes on
    look(0)
    assert not ch.crowded and ch._backoff == 1


def test_a_processor_for_every_runnable_thread_means_spinning_whatever_the_delay(monkeypatch):
    """No more runnable threads than processors (the two sides included): spin, even after a
    window that waited for a processor (a passing hiccup); more: back to the delay's verdict."""
    ch = sc.Channel()
    total, running = [0], [sc._NCPU]
    monkeypatch.setattr(sc, "_runqueue_delay", lambda: total[0])
    monkeypatch.setattr(sc, "_runnable", lambda: running[0])
    ch._count = 1
    ch._look(1)
    assert not ch.crowded  # at once, not after a first window
    total[0] += 100 * sc.CROWDED_NS * sc.TRIAL
    ch._count = ch._next_look
    ch._look(ch._count)
    assert not ch.crowded and ch._backoff == 1
    running[0] = sc._NCPU + 1
    total[0] += 100 * sc.CROWDED_NS * sc.WINDOW
    ch._count = ch._next_look
    ch._look(ch._count)
    assert ch.crowded and ch._backoff == 2


def test_the_runnable_count_is_read():
    assert sc._runnable() >= 1  # this thread, running, counts (/proc/loadavg, Linux)


def test_a_wait_with_no_answer_times_out():
    ch = sc.Channel()
    ch.ports(1, 1)
    seq = ch.post(1, 0.0, 0.0, [0.0])  # nobody answers
    assert not ch.answered(seq, 0.02)
    assert ch.caller_sleeps.value == 0  # the sleep flag is cleared on the way out
