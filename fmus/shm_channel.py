"""A request/reply channel between a process and its forked worker over shared memory.

One anonymous shared mapping (made before the fork) holds the call: two sequence numbers
(request, reply), the operation, its status, (t, h) and the port values u and y as doubles.
A call writes its arguments, bumps the request number and wakes the worker; the worker
answers by writing y and the status and setting the reply number to the request's. No bytes
are copied through the kernel.

Waiting: a Linux futex on the sequence number (FUTEX_WAIT with a timeout slice, so that the
caller can check the worker's life and its own time limit; FUTEX_WAKE after every post),
after a brief spin when a spin can pay. Putting a process to sleep and waking it costs some
4 µs of kernel time on each side (more in a virtual machine) and then the wait for a
processor; a cheap FMU's step is a few µs. But a spin pays only when the other side runs at
the same time, on a processor of its own; on an oversubscribed machine spinning only burns
the share of processor time the other side needs. So:

- where no more threads are runnable than there are processors (/proc/loadavg's count, read
  with each look at the delay; the two sides, spinning, count), both spin, up to
  SPARE_SPIN_NS (waking a halted virtual processor took 40-70 µs), whatever the delay of the
  last window said: on an idle machine a single preemption (a daemon, a timer) no longer
  turns spinning off for up to BACKOFF_MAX windows;
- otherwise each side measures whether it gets a processor when it wants one: its thread's time spent
  runnable but not running (/proc/thread-self/schedstat), over windows of WINDOW waits. It
  starts as on a crowded machine, for a first window of TRIAL waits; a window below CROWDED_NS per wait starts a trial of
  TRIAL waits with every wait spinning up to SPIN_MAX_NS (where processors are to spare,
  waking a sleeping side costs more than that: a halted virtual processor took ~38 µs to
  answer a futex wake). A spinning process that has to share its processor is soon
  preempted, which shows as delay at once (150 µs per wait): the trial ends, and the next
  one waits twice as many windows (up to BACKOFF_MAX); a trial that holds goes on;
- on a crowded machine a waiter whose peer was asleep when the call was posted (it has to
  be woken, which takes longer than any useful spin) sleeps at once (each side publishes
  whether it sleeps, a flag beside the sequence numbers); otherwise it spins on a budget
  that adapts, as an adaptive mutex's does: up to twice the time answers took while they
  came during the spin, a quarter of it after a spin that failed; every PROBE-th wait spins
  anyway (on at least PROBE_NS).

On a machine with processors to spare both sides spin and a call costs a few microseconds;
on an oversubscribed one both sleep and no processor time goes to spinning.

The wake-up (FUTEX_WAKE, ~2 µs through ctypes) is skipped when the other side does not
sleep, on x86-64: the sleeper stores its flag and then, in the kernel, reads the sequence
number (futex_wait orders the two with a full barrier); the poster stores the sequence
number, takes a full fence (acquiring and releasing a lock: locked instructions on x86) and
reads the flag. Of two such store-fence-load pairs at least one load sees the other's store,
so either the poster sees the flag and wakes, or the sleeper's FUTEX_WAIT sees the new
number and does not sleep: no wake-up is lost. Elsewhere every post wakes. Without futexes
(not Linux) the wait sleeps in short slices instead.

Layout (bytes; each sequence number and flag on a cache line of its own, so that a spinning
side's reads do not pull the lines the other side is writing): 0 request seq (int32) | 64
reply seq | 128 caller sleeps | 192 worker sleeps | 256 op | 260 status | 264 t | 272 h |
280 u[nu] | 280 + 8 nu y[ny].
"""

from __future__ import annotations

import ctypes
import mmap
import os
import platform
import threading
import time

SPIN_MAX_NS = 50_000  # the longest spin before sleeping on the futex (a crowded machine)
# ... and with processors to spare: waking a sleeping side there costs 40-70 µs (a halted virtual
# processor), so a pause of the other side's longer than a step (its collector, a flush) is spun through
SPARE_SPIN_NS = 200_000
_READS = range(8)  # reads of the cell per clock read while spinning (~0.04 µs each)
SPIN_MIN_NS = 1_000
PROBE, PROBE_NS = 16, 10_000  # every PROBE-th wait spins at least PROBE_NS, whatever the peer does
# waits per look at the run-queue delay, and the delay per wait that means crowded: measured
# 17-20 µs per wait with 3 CPU-bound processes on 2 processors, 0 spinning with processors to
# spare, 0.2-6 µs sleeping there (a halted virtual processor's wake-up)
WINDOW, CROWDED_NS = 512, 10_000
TRIAL, BACKOFF_MAX = 64, 64  # waits of a first window (and of a trial); windows before a trial, at most
HEADER = 280
_FUTEX_WAIT, _FUTEX_WAKE = 0, 1
_SYS_FUTEX = {"x86_64": 202, "amd64": 202, "aarch64": 98, "arm64": 98}.get(platform.machine().lower())
# how a wait ended (Channel.waits): there at once, during the spin, slept after a spin, slept at once
AT_ONCE, SPUN, SLEPT, SLEPT_AT_ONCE = range(4)


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def _libc():
    try:
        lib = ctypes.CDLL(None, use_errno=True)
        lib.syscall.restype = ctypes.c_long
        return lib if _SYS_FUTEX is not None and platform.system() == "Linux" else None
    except (OSError, AttributeError):
        return None


_LIBC = _libc()
_SKIP_WAKE = platform.machine().lower() in ("x86_64", "amd64")  # when the other side does not sleep
# FUTEX_WAKE(uaddr, 1): syscall number, operation and count as ctypes values (uaddr per channel)
_C_SYS, _C_WAKE, _C_ONE = ctypes.c_long(_SYS_FUTEX or 0), ctypes.c_int(_FUTEX_WAKE), ctypes.c_int(1)

CAPACITY = 1 << 17  # port values the area can hold (1 MiB of address space; pages are touched as used)


class Channel:
    """The shared call area (made before forking the worker, sized by ``ports`` after the
    worker has built its block and told the ports)."""

    def __init__(self):
        self.mm = mmap.mmap(-1, HEADER + 8 * CAPACITY)  # anonymous, MAP_SHARED: both processes see it
        self.req = ctypes.c_int32.from_buffer(self.mm, 0)
        self.rep = ctypes.c_int32.from_buffer(self.mm, 64)
        self.caller_sleeps = ctypes.c_int32.from_buffer(self.mm, 128)
        self.worker_sleeps = ctypes.c_int32.from_buffer(self.mm, 192)
        self.op = ctypes.c_int32.from_buffer(self.mm, 256)
        self.status = ctypes.c_int32.from_buffer(self.mm, 260)
        self.th = (ctypes.c_double * 2).from_buffer(self.mm, 264)
        # acquired and released after a post: a full memory fence on x86 (see the docstring); one
        # per channel, made before the fork and used by its one caller, so that no fork can copy
        # it held by another thread
        fence = threading.Lock()
        self._fence_in, self._fence_out = fence.acquire, fence.release  # bound once: 0.14 µs, `with` 0.26
        self._req_addr = ctypes.addressof(self.req)
        self._rep_addr = ctypes.addressof(self.rep)
        # the wake-up's arguments made once (a ctypes call converting them costs 0.6 µs more)
        self._wake_req = (_C_SYS, ctypes.c_void_p(self._req_addr), _C_WAKE, _C_ONE)
        self._wake_rep = (_C_SYS, ctypes.c_void_p(self._rep_addr), _C_WAKE, _C_ONE)
        self.spin = SPIN_MAX_NS // 2  # this process's spin budget (ns), adapted by every wait
        self.waits = [0, 0, 0, 0]  # this process's waits by how they ended (AT_ONCE ... SLEPT_AT_ONCE)
        self.crowded = True  # no processor to spare (from the run-queue delay, see _look)
        self._delay0 = None  # (waits, run-queue delay in ns) at the window's start
        self._count, self._next_look = 0, 1
        self._backoff = self._countdown = 1  # windows between trials of spinning; left before the next
        self.ports(0, 0)

    def ports(self, nu: int, ny: int) -> None:
        if nu + ny > CAPACITY:
            raise ValueError(f"{nu} inputs and {ny} outputs are more than the {CAPACITY} values of the shared area")
        self.u = (ctypes.c_double * max(nu, 1)).from_buffer(self.mm, HEADER)
        self.y = (ctypes.c_double * max(ny, 1)).from_buffer(self.mm, HEADER + 8 * nu)
        self.nu, self.ny = nu, ny

    # -- the caller's side ---------------------------------------------------------------------
    def post(self, op: int, t: float, h: float, u) -> int:
        """Write a call and wake the worker; the request number to wait for."""
        self.op.value = op
        th = self.th
        th[0] = t
        th[1] = h
        if self.nu:
            self.u[:self.nu] = u
        req, sleeps = self.req, self.worker_sleeps
        seq = req.value + 1
        self._peer_slept = sleeps.value  # before the post: a worker asleep has to be woken
        req.value = seq
        if _LIBC is not None:
            if _SKIP_WAKE:
                self._fence_in()
                self._fence_out()
                if not sleeps.value:
                    return seq
            _LIBC.syscall(*self._wake_req)
        return seq

    def answered(self, seq: int, slice_s: float) -> bool:
        """Wait up to about slice_s for the reply to request seq (True when it is there)."""
        return self._wait(self.rep, self._rep_addr, seq, slice_s, False, self.caller_sleeps)

    # -- the worker's side ---------------------------------------------------------------------
    def next_request(self, last: int, slice_s: float) -> int | None:
        """The number of a request newer than `last`, waiting up to about slice_s; None if none."""
        ok = self._wait(self.req, self._req_addr, last, slice_s, True, self.worker_sleeps)
        return self.req.value if ok else None

    def reply(self, seq: int, status: int) -> None:
        self.status.value = status
        sleeps = self.caller_sleeps
        self._peer_slept = sleeps.value
        self.rep.value = seq
        if _LIBC is not None:
            if _SKIP_WAKE:
                self._fence_in()
                self._fence_out()
                if not sleeps.value:
                    return
            _LIBC.syscall(*self._wake_rep)

    # -- waiting -------------------------------------------------------------------------------
    _peer_slept = 0
    peer_aware = True  # sleep at once when the peer was asleep (off: spin on the budget all the same)

    def _wait(self, cell, addr: int, value: int, slice_s: float, differ: bool, mine) -> bool:
        """Until cell == value (or, with differ, cell != value): a spin when it can pay, then
        the futex (see the module's docstring)."""
        v = cell.value
        if (v != value) if differ else (v == value):
            self.waits[AT_ONCE] += 1
            return True
        waits, spin = self.waits, self.spin
        self._count = count = self._count + 1
        if count >= self._next_look:
            self._look(count)
        if not self.crowded:
            at_once, probe, budget = False, True, SPARE_SPIN_NS  # processors to spare: spin, whoever sleeps
        else:
            probe = count % PROBE == 0
            at_once = self._peer_slept and not probe and self.peer_aware
            budget = 0 if at_once else max(spin, PROBE_NS) if probe else spin
        if not at_once:
            now = time.perf_counter_ns
            t0 = now()
            end = t0 + budget
            while now() < end:
                for _ in _READS:  # a few reads per clock read: the answer seen sooner
                    v = cell.value
                    if (v != value) if differ else (v == value):
                        waits[SPUN] += 1
                        self.spin = min(SPIN_MAX_NS, max(spin, 2 * (now() - t0)))
                        return True
            if not probe:
                self.spin = max(SPIN_MIN_NS, spin // 4)
        waits[SLEPT_AT_ONCE if at_once else SLEPT] += 1
        return _sleep(cell, addr, value, slice_s, differ, mine)

    def _look(self, count: int) -> None:
        """Crowded or not, from this thread's run-queue delay per wait over the last window."""
        delay = _runqueue_delay()
        self._next_look = count + (WINDOW if self._delay0 is not None else TRIAL)  # a short first window
        if delay is None:
            return  # not known (not Linux): the crowded policy, which never spins for nothing
        running = _runnable()
        if running is not None and running <= _NCPU:  # a processor for each runnable thread, both sides too
            self.crowded, self._backoff = False, 1
        elif self._delay0 is not None:
            n0, d0 = self._delay0
            low = (delay - d0) <= CROWDED_NS * (count - n0)
            if not self.crowded and not low:  # a spinning window waited for a processor
                self.crowded, self._backoff = True, min(2 * self._backoff, BACKOFF_MAX)
                self._countdown = self._backoff
            elif not self.crowded:  # spinning pays: go on, and try again soon after a change
                self._backoff = 1
            elif low:
                self._countdown -= 1
                if self._countdown <= 0:  # a trial: a short first window
                    self.crowded, self._next_look = False, count + TRIAL
        self._delay0 = (count, delay)


_NCPU = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _runnable() -> int | None:
    """Threads runnable on the machine now, this one included (/proc/loadavg), or None."""
    try:
        fd = os.open("/proc/loadavg", os.O_RDONLY)
        try:
            return int(os.read(fd, 128).split()[3].split(b"/")[0])
        finally:
            os.close(fd)
    except (OSError, ValueError, IndexError):
        return None


def _runqueue_delay() -> int | None:
    """ns this thread has spent runnable but waiting for a processor (schedstat), or None."""
    try:
        fd = os.open("/proc/thread-self/schedstat", os.O_RDONLY)
        try:
            return int(os.read(fd, 128).split()[1])
        finally:
            os.close(fd)
    except (OSError, ValueError, IndexError):
        return None


def _sleep(cell, addr: int, value: int, slice_s: float, differ: bool, mine) -> bool:
    """Sleep on the futex until the cell arrives or about slice_s passed; `mine` (this side's
    sleep flag) says so to the peer meanwhile."""
    deadline = time.monotonic() + slice_s
    mine.value = 1
    try:
        while True:
            current = cell.value
            if (current != value) if differ else (current == value):
                return True
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            if _LIBC is not None:
                ts = _Timespec(int(left), int((left - int(left)) * 1e9))
                # sleeps only while the cell still holds `current` (no lost wake-up)
                _LIBC.syscall(_SYS_FUTEX, ctypes.c_void_p(addr), _FUTEX_WAIT, current, ctypes.byref(ts), None, 0)
            else:
                time.sleep(min(left, 1e-4))
    finally:
        mine.value = 0
