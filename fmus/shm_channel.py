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

- each side publishes whether it sleeps (a flag beside the sequence numbers); a waiter whose
  peer was asleep when the call was posted (it has to be woken, which takes longer than any
  useful spin) sleeps at once;
- otherwise it spins on a budget that adapts, as an adaptive mutex's does: up to twice the
  time answers took while they came during the spin (at most SPIN_MAX_NS), a quarter of it
  after a spin that failed;
- every PROBE-th wait spins anyway (on at least PROBE_NS), so that a pair that went to
  sleeping in turns finds out when processors are free again.

On a machine with processors to spare both sides spin and a call costs a few microseconds;
on an oversubscribed one both sleep and no processor time goes to spinning. Where a C
compiler exists the publishing and the waiting run in C (c/cf_shm_wait.c, compiled on first
use like the step helper; CRAWLERFEED_FMU_STEP_HELPER=off does without): a post then wakes
the peer only when it sleeps (the C code fences the flag against the sequence number, which
Python cannot), so the fast path makes no system call; a ctypes futex call costs ~2 µs.
Without futexes (not Linux) the wait sleeps in short slices instead.

Layout (bytes): 0 request seq (int32) | 4 reply seq | 8 op | 12 status | 16 t | 24 h |
32 caller sleeps (int32) | 36 worker sleeps | 40 u[nu] | 40 + 8 nu y[ny].
"""

from __future__ import annotations

import ctypes
import mmap
import platform
import time

SPIN_MAX_NS = 40_000  # the longest spin before sleeping on the futex
SPIN_MIN_NS = 1_000
PROBE, PROBE_NS = 16, 10_000  # every PROBE-th wait spins at least PROBE_NS, whatever the peer does
HEADER = 40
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
_HELPER: dict = {}


def _helper():
    """c/cf_shm_wait.c loaded (cf_shm_publish, cf_shm_wait), or None: the Python waits."""
    if "lib" not in _HELPER:
        lib = None
        if _LIBC is not None:
            from crawlerfeed.envvars import env_switch
            from crawlerfeed.errors import UserError

            try:
                if env_switch("CRAWLERFEED_FMU_STEP_HELPER", True):
                    from .build import cached_shared_library
                    from .c_models import C_DIR

                    lib = ctypes.CDLL(str(cached_shared_library(C_DIR / "cf_shm_wait.c")))
                    p = ctypes.c_void_p
                    lib.cf_shm_publish.argtypes = [p, ctypes.c_int32, p]
                    lib.cf_shm_publish.restype = ctypes.c_int
                    lib.cf_shm_wait.argtypes = [p, ctypes.c_int32, ctypes.c_int, ctypes.c_int64, ctypes.c_int64, p, p]
                    lib.cf_shm_wait.restype = ctypes.c_int
            except (UserError, OSError, AttributeError):
                lib = None  # no compiler, or it cannot be loaded: the Python waits
        _HELPER["lib"] = lib
    return _HELPER["lib"]


CAPACITY = 1 << 17  # port values the area can hold (1 MiB of address space; pages are touched as used)


class Channel:
    """The shared call area (made before forking the worker, sized by ``ports`` after the
    worker has built its block and told the ports)."""

    def __init__(self, use_c: bool = True):
        self.mm = mmap.mmap(-1, HEADER + 8 * CAPACITY)  # anonymous, MAP_SHARED: both processes see it
        self.req = ctypes.c_int32.from_buffer(self.mm, 0)
        self.rep = ctypes.c_int32.from_buffer(self.mm, 4)
        self.op = ctypes.c_int32.from_buffer(self.mm, 8)
        self.status = ctypes.c_int32.from_buffer(self.mm, 12)
        self.th = (ctypes.c_double * 2).from_buffer(self.mm, 16)
        self.caller_sleeps = ctypes.c_int32.from_buffer(self.mm, 32)
        self.worker_sleeps = ctypes.c_int32.from_buffer(self.mm, 36)
        self._req_addr = ctypes.addressof(self.req)
        self._rep_addr = ctypes.addressof(self.rep)
        self.spin = SPIN_MAX_NS // 2  # this process's spin budget (ns), adapted by every wait
        self.waits = [0, 0, 0, 0]  # this process's waits by how they ended (AT_ONCE ... SLEPT_AT_ONCE)
        lib = _helper() if use_c else None
        self._c = lib is not None
        if lib is not None:
            self._publish, self._cwait = lib.cf_shm_publish, lib.cf_shm_wait
            self._spun = ctypes.c_int64(0)
            self._spun_ref = ctypes.byref(self._spun)
            self._caller_sleeps_addr = ctypes.addressof(self.caller_sleeps)
            self._worker_sleeps_addr = ctypes.addressof(self.worker_sleeps)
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
        self.th[0], self.th[1] = t, h
        if self.nu:
            self.u[:self.nu] = u
        seq = self.req.value + 1
        if self._c:
            self._peer_slept = self._publish(self._req_addr, seq, self._worker_sleeps_addr)
            return seq
        self._peer_slept = self.worker_sleeps.value  # before the post: a worker asleep has to be woken
        self.req.value = seq
        _wake(self._req_addr)
        return seq

    def answered(self, seq: int, slice_s: float) -> bool:
        """Wait up to about slice_s for the reply to request seq (True when it is there)."""
        return self._wait(self.rep, self._rep_addr, seq, slice_s, False, self.caller_sleeps,
                          self._caller_sleeps_addr if self._c else 0)

    # -- the worker's side ---------------------------------------------------------------------
    def next_request(self, last: int, slice_s: float) -> int | None:
        """The number of a request newer than `last`, waiting up to about slice_s; None if none."""
        ok = self._wait(self.req, self._req_addr, last, slice_s, True, self.worker_sleeps,
                        self._worker_sleeps_addr if self._c else 0)
        return self.req.value if ok else None

    def reply(self, seq: int, status: int) -> None:
        self.status.value = status
        if self._c:
            self._peer_slept = self._publish(self._rep_addr, seq, self._caller_sleeps_addr)
            return
        self._peer_slept = self.caller_sleeps.value
        self.rep.value = seq
        _wake(self._rep_addr)

    # -- waiting -------------------------------------------------------------------------------
    _peer_slept = 0
    peer_aware = True  # sleep at once when the peer was asleep (off: spin on the budget all the same)

    def _wait(self, cell, addr: int, value: int, slice_s: float, differ: bool, mine, mine_addr: int) -> bool:
        """Until cell == value (or, with differ, cell != value): a spin when it can pay, then
        the futex (see the module's docstring)."""
        v = cell.value
        if (v != value) if differ else (v == value):
            self.waits[AT_ONCE] += 1
            return True
        waits, spin = self.waits, self.spin
        probe = sum(waits) % PROBE == 0
        at_once = self._peer_slept and not probe and self.peer_aware
        budget = 0 if at_once else max(spin, PROBE_NS) if probe else spin
        if mine_addr:
            rc = self._cwait(addr, value, differ, budget, int(slice_s * 1e9), mine_addr, self._spun_ref)
            if rc == 0:
                waits[AT_ONCE] += 1
            elif rc == 1:
                waits[SPUN] += 1
                self.spin = min(SPIN_MAX_NS, max(spin, 2 * self._spun.value))
            elif rc != 0:
                waits[SLEPT_AT_ONCE if at_once else SLEPT] += 1
                if not (probe or at_once):
                    self.spin = max(SPIN_MIN_NS, spin // 4)
            return rc >= 0
        if at_once:
            waits[SLEPT_AT_ONCE] += 1
            return _sleep(cell, addr, value, slice_s, differ, mine)
        now = time.perf_counter_ns
        start = now()
        end = start + budget
        while now() < end:
            v = cell.value
            if (v != value) if differ else (v == value):
                waits[SPUN] += 1
                self.spin = min(SPIN_MAX_NS, max(spin, 2 * (now() - start)))
                return True
        waits[SLEPT] += 1
        if not probe:
            self.spin = max(SPIN_MIN_NS, spin // 4)
        return _sleep(cell, addr, value, slice_s, differ, mine)


def _wake(addr: int) -> None:
    if _LIBC is not None:
        _LIBC.syscall(_SYS_FUTEX, ctypes.c_void_p(addr), _FUTEX_WAKE, 1, None, None, 0)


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
