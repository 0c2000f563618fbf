"""The worker process of an isolated block (fmus/isolated.py): its session and descriptors,
and the loop that serves the block protocol over the shared channel (fmus/shm_channel.py).

After the fork the worker takes a session of its own (setsid), /dev/null as stdin, the capture
pipe as stdout and stderr, and closes every other inherited descriptor; it ignores SIGINT and
dies with its parent (PR_SET_PDEATHSIG). It builds the block, sends its declaration over the
pipe, then answers calls on the channel until told to quit; an exception goes back over the
pipe before the call's reply (status 1), a StopRun as itself.
"""

from __future__ import annotations

import ctypes
import os
import pickle
import signal
import sys
import tempfile
from typing import Any, Callable, Mapping, Sequence

from crawlerfeed.block import Block, BlockError, StopRun
from crawlerfeed.errors import UserError

from .shm_channel import Channel

OK, ERR = b"\x00", b"\x01"
# operations on the shared channel
INIT, OUTPUTS, STEP, SET_STATE, TERMINATE, QUIT, GET_STATE = range(1, 8)


def _die_with_parent() -> None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the pipe's EOF still ends the worker
        pass


def _own_session(keep: set[int], out_fd: int) -> None:
    """A session of its own, stdin from /dev/null, stdout/stderr into the capture pipe, and no
    other descriptor inherited from the master (its result files, its terminal)."""
    try:
        os.setsid()
    except OSError:
        pass
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(out_fd, 1)
    os.dup2(out_fd, 2)
    for fd in range(3, _max_fd()):
        if fd not in keep:
            try:
                os.close(fd)
            except OSError:
                pass


def _max_fd() -> int:
    try:
        return min(os.sysconf("SC_OPEN_MAX"), 65536)
    except (ValueError, OSError):
        return 1024


def _serve(conn, chan: Channel, factory: Callable[..., Block], args: Sequence, kwargs: Mapping,
           folder: str) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()
    tempfile.tempdir = folder  # the block's own temporary files land in the folder the parent removes
    try:
        block = factory(*args, **kwargs)
    except Exception as exc:  # noqa: BLE001 - reported to the parent as the build error
        conn.send_bytes(ERR + pickle.dumps(_describe(exc)))
        return
    decl = {"inputs": block.inputs, "outputs": block.outputs, "feedthrough": block.feedthrough(),
            "PARAMETERS": tuple(getattr(block, "PARAMETERS", ())), "p": dict(getattr(block, "p", {}) or {})}
    nu, ny = len(block.inputs), len(block.outputs)
    chan.ports(nu, ny)
    last = chan.req.value  # before the declaration goes: the first call may be posted at once
    conn.send_bytes(OK + pickle.dumps(decl))
    states: dict[int, Any] = {}
    u, y, cu, cy, th = block.u, block.y, chan.u, chan.y, chan.th
    ops = {OUTPUTS: block.compute_outputs, INIT: block.initialize}
    while True:
        seq = chan.next_request(last, 1.0)
        if seq is None:
            if os.getppid() == 1:  # the master is gone (PDEATHSIG covers Linux)
                return
            continue
        last = seq
        op = chan.op.value
        try:
            if op == STEP:  # the call of every communication step first
                u[:] = cu[:nu]
                block.do_step(th[0], th[1])
            elif op in ops:
                u[:] = cu[:nu]
                if op == INIT and th[1] > 0.0 and hasattr(block, "run_span"):
                    block.run_span(th[0], th[0] + th[1])  # (t0, the run's span)
                    block.initialize(th[0])
                else:
                    ops[op](th[0])
            elif op == GET_STATE:
                token = len(states) + 1
                states[token] = block.get_state()
                th[0] = float(token)
            elif op == SET_STATE:
                block.set_state(states[int(th[1])])
            elif op == TERMINATE:
                block.terminate()
            elif op == QUIT:
                chan.reply(seq, 0)
                return
        except Exception as exc:  # noqa: BLE001 - every failure goes back to the caller
            conn.send_bytes(ERR + pickle.dumps(_describe(exc)))
            chan.reply(seq, 1)
            continue
        if ny:
            cy[:ny] = y
        chan.reply(seq, 0)


def _describe(exc: BaseException) -> tuple:
    if isinstance(exc, StopRun):  # a normal end asked for by the block: crosses over as itself
        return "stop", str(exc), exc.t
    kind = "user" if isinstance(exc, UserError) else "block" if isinstance(exc, BlockError) else "other"
    text = str(exc) or type(exc).__name__
    return kind, text if kind != "other" else f"{type(exc).__name__}: {text}", None


def worker_main(conn, chan, out_fd, factory, args, kwargs, folder):
    try:
        _own_session({conn.fileno()}, out_fd)
        _serve(conn, chan, factory, args, kwargs, folder)
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(0)  # never run the hosted binary's exit code (see fmu_block.loaded_unsafe_at_exit)
