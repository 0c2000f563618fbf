"""A block hosted in a worker process, so that a crash inside it cannot take the run down.

``IsolatedBlock(name, factory, args, timeout=...)`` forks a worker that builds the real block
(``factory(*args)``, e.g. ``FMUBlock(name, path, params)``) and serves the block protocol;
the proxy in the master's process has the same ports, feedthrough and life cycle. A call goes
over shared memory (fmus/shm_channel.py: (t, h) and the inputs in, the outputs back, a spin
then a futex to wait), so a communication step costs no pipe round trip; the pipe beside it
carries only what is rare: the block's declaration, errors, state tokens.

The worker runs in a session (and process group) of its own, so an FMU that signals its group
(``kill(0, SIGKILL)``) ends only the worker; its stdin is /dev/null, its stdout and stderr go to
a pipe that this process drains into a bounded buffer (the first OUTPUT_LIMIT bytes are kept
and written to this process's stderr with the node's name when the worker ends, the rest
counted): an FMU printing megabytes cannot corrupt the run's stdout (``--json``), and a child
the FMU forks holds that pipe, not the run's stdout. Other inherited descriptors are closed.

When the worker dies inside a call (segmentation fault, ``abort()``, ``exit()``, a signal to
its group) or does not answer within ``timeout`` seconds (it is then killed), the call raises
one error naming the node, the file, the call and its time, and how the worker ended; the
master then keeps the rows so far. The worker builds inside a private temporary folder that
this process removes on every path out (normal end, failure, worker crash, interpreter exit);
ending the worker kills its whole process group (children the FMU started included).

The worker ignores SIGINT (the master's process decides how a run is interrupted) and is
killed by the kernel when the master's process dies (Linux: PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import shutil
import signal
import sys
import tempfile
import threading
import weakref
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from crawlerfeed.block import Block, BlockError, StopRun
from crawlerfeed.errors import UserError

from .isolated_worker import ERR, GET_STATE, INIT, OUTPUTS, QUIT, SET_STATE, STEP, TERMINATE, worker_main
from .shm_channel import Channel

DEFAULT_TIMEOUT = 60.0  # s per call: longer than any sane step, short enough to end a hang
OUTPUT_LIMIT = 64 * 1024  # bytes of the worker's stdout/stderr kept for the log
_SLICE = 0.05  # s: how often a waiting call checks that the worker lives



class IsolationError(UserError, BlockError):
    """The worker hosting a block failed: it crashed, exited or did not answer in time."""


def _signal_name(code: int) -> str:
    try:
        sig = signal.Signals(-code)
    except ValueError:
        return f"signal {-code}"
    return f"{sig.name} ({signal.strsignal(sig) or sig.name})"


# ------------------------------------------------------------------ captured output
class _Output:
    """The worker's stdout/stderr, drained by a daemon thread: the first `limit` bytes kept,
    the rest counted (a pipe a forked grandchild may keep open is simply never joined)."""

    def __init__(self, fd: int, limit: int = OUTPUT_LIMIT):
        self.fd, self.limit, self.kept, self.total = fd, limit, bytearray(), 0
        self._thread = threading.Thread(target=self._drain, daemon=True, name="fmu-worker-output")
        self._thread.start()

    def _drain(self) -> None:
        try:
            while chunk := os.read(self.fd, 1 << 16):
                self.total += len(chunk)
                room = self.limit - len(self.kept)
                if room > 0:
                    self.kept += chunk[:room]
        except OSError:
            pass
        finally:
            try:
                os.close(self.fd)
            except OSError:
                pass

    def text(self, wait: float = 0.2) -> str:
        self._thread.join(wait)
        if not self.total:
            return ""
        more = f"\n[... {self.total - len(self.kept)} more bytes not kept]" if self.total > len(self.kept) else ""
        return self.kept.decode("utf-8", "replace").rstrip("\n") + more


# ------------------------------------------------------------------ the proxy
_LIVE: "weakref.WeakSet[IsolatedBlock]" = weakref.WeakSet()


def reap_all() -> None:
    """End every worker and remove its folder (the exit path calls this before os._exit,
    which skips the finalizers)."""
    for block in list(_LIVE):
        block._finalizer()


def _reap(proc, folder: str, output: _Output | None, who: str) -> None:
    if proc is not None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the worker's group: children the FMU forked too
        except (ProcessLookupError, PermissionError, OSError):
            pass
        if proc.is_alive():
            proc.kill()
        proc.join(5)
    shutil.rmtree(folder, ignore_errors=True)
    text = output.text() if output is not None else ""
    if text:
        try:
            sys.stderr.write(f"crawlerfeed: output of {who}:\n{text}\n")
            sys.stderr.flush()
        except (OSError, ValueError):
            pass


class IsolatedBlock(Block):
    """The block ``factory(*args, **kwargs)`` in a worker process; same ports and life cycle."""

    type_name = ""
    description = "a block hosted in a worker process"

    def __init__(self, name: str, factory: Callable[..., Block], args: Sequence = (),
                 kwargs: Mapping | None = None, *, timeout: float = DEFAULT_TIMEOUT, label: str | None = None):
        self.name = name
        self.timeout = float(timeout)
        self._who = label or f"node '{name}'"
        self._dead: str | None = None
        self._folder = tempfile.mkdtemp(prefix=f"crawlerfeed-fmu-{name}-p{os.getpid()}-")
        self._proc = None
        self._finalizer = weakref.finalize(self, _reap, None, self._folder, None, self._who)
        ctx = multiprocessing.get_context("fork")
        parent, child = ctx.Pipe(duplex=True)
        self._chan = Channel()
        r, w = os.pipe()
        self._proc = ctx.Process(target=worker_main, args=(child, self._chan, w, factory, tuple(args),
                                                            dict(kwargs or {}), self._folder), daemon=True)
        self._proc.start()
        child.close()
        os.close(w)
        self._output = _Output(r)
        self._conn = parent
        self._finalizer.detach()
        self._finalizer = weakref.finalize(self, _reap, self._proc, self._folder, self._output, self._who)
        _LIVE.add(self)
        reply = self._receive("building the block", None, build=True)
        decl = pickle.loads(reply[1:])
        self.inputs, self.outputs = list(decl["inputs"]), list(decl["outputs"])
        self._parameters, self.p = decl["PARAMETERS"], decl["p"]
        self._feed = {k: tuple(v) for k, v in decl["feedthrough"].items()}
        self.u = [float(v.start) for v in self.inputs]
        self.y = [float(v.start) for v in self.outputs]
        self._chan.ports(len(self.inputs), len(self.outputs))
        self._ny = len(self.outputs)

    @property
    def PARAMETERS(self):  # noqa: N802 - the hosted block's declaration
        return self._parameters

    # -- transport ------------------------------------------------------------------------------
    def _ended(self, what: str, when: str, build: bool):
        proc = self._proc
        proc.join(5)
        code = proc.exitcode
        how = (_signal_name(code) if code is not None and code < 0 else
               f"exit status {code}" if code is not None else "an unknown cause")
        self._fail(f"{self._who}: the worker process hosting it ended with {how} during {what}{when}", build)

    def _receive(self, what: str, t: float | None, build: bool = False) -> bytes:
        """The next message on the pipe (the build's declaration, or an error)."""
        conn, proc = self._conn, self._proc
        when = "" if t is None else f" at t = {t:g} s"
        try:
            ready = conn.poll(self.timeout)
        except (OSError, EOFError):
            ready = True
        except KeyboardInterrupt:  # the run is being stopped: the call's answer is not awaited
            self._dead = f"{self._who}: stopped during {what}{when}"
            self.close()
            raise
        if not ready:
            self._kill()
            self._fail(f"{self._who}: {what}{when} did not return within {self.timeout:g} s; its worker "
                       "process was killed", build)
        try:
            reply = conn.recv_bytes()
        except (EOFError, OSError):
            self._ended(what, when, build)
        if reply[:1] == ERR:
            self._raise(pickle.loads(reply[1:]), what, when, build)
        return reply

    def _raise(self, err: tuple, what: str, when: str, build: bool = False):
        kind, text, t_stop = err
        if kind == "stop":
            raise StopRun(text, t_stop)
        if build and kind in ("user", "block"):
            self.close()
            raise UserError(text)
        raise IsolationError(text if kind != "other" else f"{self._who}: {what}{when} failed: {text}")

    def _kill(self) -> None:
        try:
            os.killpg(self._proc.pid, signal.SIGKILL)
        except OSError:
            self._proc.kill()
        self._proc.join(5)

    def _fail(self, message: str, build: bool):
        self._dead = message
        self.close()
        raise (UserError if build else IsolationError)(message)

    def _call(self, op: int, t: float, h: float, what: str, when_t: float | None = None) -> None:
        """One call over the shared channel: post, wait for the reply (checking the worker's
        life every _SLICE and the time limit), read y, or raise what the worker reported."""
        if self._dead is not None:
            raise IsolationError(self._dead)
        chan, proc = self._chan, self._proc
        seq = chan.post(op, t, h, self.u)
        waited = 0.0
        try:
            while not chan.answered(seq, _SLICE):
                waited += _SLICE
                when = "" if when_t is None else f" at t = {when_t:g} s"
                if not proc.is_alive():
                    self._ended(what, when, False)
                if waited >= self.timeout:
                    self._kill()
                    self._fail(f"{self._who}: {what}{when} did not return within {self.timeout:g} s; its worker "
                               "process was killed", False)
        except KeyboardInterrupt:  # the run is being stopped: the call's answer is not awaited
            self._dead = f"{self._who}: stopped during {what}"
            self.close()
            raise
        if chan.status.value:
            when = "" if when_t is None else f" at t = {when_t:g} s"
            self._receive(what, when_t)  # the error the worker sent before answering: raised there
            raise IsolationError(f"{self._who}: {what}{when} failed")  # (not reached)
        if self._ny:
            self.y[:] = chan.y[:self._ny]

    # -- the block protocol ---------------------------------------------------------------------
    def feedthrough(self) -> dict[str, tuple[str, ...]]:
        return dict(self._feed)

    def run_span(self, start: float, stop: float) -> None:
        self._span = max(stop - start, 0.0)  # goes with the initialisation, to the block's run_span

    def initialize(self, t0: float) -> None:
        self._call(INIT, t0, getattr(self, "_span", 0.0), "initialisation", t0)

    def compute_outputs(self, t: float) -> None:
        self._call(OUTPUTS, t, 0.0, "computing the outputs", t)

    def do_step(self, t: float, h: float) -> None:
        self._call(STEP, t, h, "the step", t)

    def get_state(self) -> dict[str, Any]:
        y = list(self.y)
        self._call(GET_STATE, 0.0, 0.0, "getting the state")
        token = int(self._chan.th[0])
        self.y[:] = y
        return {"token": token, "u": list(self.u), "y": y}

    def set_state(self, state: Mapping[str, Any]) -> None:
        self.u[:] = state["u"]
        self._call(SET_STATE, 0.0, float(state["token"]), "setting the state")
        self.y[:] = state["y"]

    def terminate(self) -> None:
        if self._dead is None and self._proc is not None and self._proc.is_alive():
            try:
                self._call(TERMINATE, 0.0, 0.0, "terminate")
            except IsolationError:
                pass

    def close(self) -> None:
        """End the worker and remove its folder (also done when the proxy is collected)."""
        proc = self._proc
        if proc is not None and proc.is_alive() and self._dead is None and hasattr(self, "_ny"):
            try:
                seq = self._chan.post(QUIT, 0.0, 0.0, self.u)
                self._chan.answered(seq, min(self.timeout, 5.0))
                proc.join(min(self.timeout, 5.0))
            except (OSError, ValueError):
                pass
        self._finalizer()

    def __repr__(self):
        return f"<isolated {self._who}>"


def default_isolation() -> bool | None:
    """The default for FMU nodes without `isolate`, from CRAWLERFEED_ISOLATE_FMUS: "on" (every
    FMU in a worker), "off" (every FMU in this process) or "auto" (the default: FMUs from
    outside the project in a worker, see from_this_project) as None."""
    from crawlerfeed.envvars import env_switch

    return env_switch("CRAWLERFEED_ISOLATE_FMUS", None, auto=True)   # UserError for another value


def from_this_project(path: str | os.PathLike) -> bool:
    """True for an FMU this project exported (generationTool "crawlerfeed ..." in the first
    kilobytes of a small modelDescription.xml; read as text, no XML parsing), so that its
    binary, compiled from our own C sources, may run in the master's process. Anything else,
    and anything that cannot be read, counts as foreign."""
    import re
    import zipfile

    try:
        with zipfile.ZipFile(path) as zf:
            info = zf.getinfo("modelDescription.xml")
            if info.file_size > (1 << 20):
                return False
            with zf.open(info) as f:
                head = f.read(4096).decode("utf-8", "replace")
    except Exception:  # noqa: BLE001 - not readable here: the FMU's own checks will say why
        return False
    return re.search(r'generationTool\s*=\s*"crawlerfeed ', head) is not None


def isolated_fmu(name: str, path: str | os.PathLike, params: Mapping[str, Any] | None = None,
                 options: Mapping[str, Any] | None = None, timeout: float = DEFAULT_TIMEOUT) -> IsolatedBlock:
    """An FMU node: FMUBlock(name, path, params, options) built in the worker."""
    from .fmu_block import FMUBlock

    label = f"FMU node '{name}' ({Path(path).name})"
    return IsolatedBlock(name, FMUBlock, (name, Path(path), dict(params or {}), dict(options or {})),
                         timeout=timeout, label=label)


ISOLATION_KEYS = ("isolate", "timeout")
MAX_TIMEOUT = 7 * 86400.0   # s: the longest wait for one call of an isolated FMU


def isolation(options: dict, path: str | os.PathLike) -> tuple[bool, float]:
    """Take the node keys `isolate` (true/false; default: CRAWLERFEED_ISOLATE_FMUS, else
    isolated unless from_this_project) and `timeout` (s per call, > 0; implies isolation
    unless `isolate: false`) out of `options`: (isolate, timeout)."""
    from crawlerfeed.units import UnitProblem, to_si

    from .fmu_errors import FMUParameterError

    isolate, timeout = options.pop("isolate", None), options.pop("timeout", None)
    if isolate is not None and not isinstance(isolate, bool):
        raise FMUParameterError(f"isolate must be true or false, got {isolate!r}", "isolate")
    seconds = DEFAULT_TIMEOUT
    if timeout is not None:
        try:
            seconds = to_si(timeout, "s")
        except UnitProblem as exc:
            raise FMUParameterError(f"timeout: {exc}", "timeout") from None
        if not (0 < seconds <= MAX_TIMEOUT):   # a pipe's poll takes no more (1e308 s overflowed)
            raise FMUParameterError(f"timeout must be a positive number of seconds up to {MAX_TIMEOUT:g} s "
                                    f"(7 days), got {timeout!r}", "timeout")
        if isolate is None:
            isolate = True
    if isolate is None:
        isolate = default_isolation()
    if isolate is None:
        isolate = not from_this_project(path)
    return isolate, seconds
