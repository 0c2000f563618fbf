"""A fork server for the robustness cases: one interpreter that has imported the third-party
libraries the console script needs (numpy, scipy, PyYAML, ...), and forks a fresh process
per case that then does what the installed console script does: imports crawlerfeed.cli
and calls entry_point(), and exits through the interpreter's normal shutdown (atexit,
flushing) or entry_point's own os._exit.

What a case proves is unchanged by this: each runs in its own process (its own session,
address-space limit, folder, environment, TMPDIR and file descriptors), which the test
signals, times and waits for; its exit status is the process's, a crash is a signal, and
what it leaves behind is checked after it has exited. Only the interpreter's start and the
import of libraries that are not crawlerfeed's are shared (0.15-0.4 s of CPU a case, half
of a short one; crawlerfeed itself is imported in each case afresh). The console script file itself is run by the
tests that start it (test_fmu_import, test_cli_fmu, test_cc_cache).

Protocol (a SOCK_SEQPACKET pair): the test sends a JSON request with three file descriptors
(stdin, stdout, stderr); the server answers "pid N", then, once the case's process ended,
"exit STATUS USER_S SYSTEM_S" (its wait status and CPU times from wait4).
"""

from __future__ import annotations

import json
import os
import socket
import sys

PRELOAD = ("argparse", "concurrent.futures", "csv", "ctypes", "dataclasses", "decimal", "difflib", "email.parser",
           "fractions", "importlib.metadata", "inspect", "json", "logging", "subprocess", "tempfile", "zipfile",
           "numpy", "yaml", "threadpoolctl", "scipy.linalg", "scipy.integrate")


def serve(sock: socket.socket):
    """Answer requests until the test closes its end; returns only in a forked child, with
    that child's request and file descriptors."""
    while True:
        msg, fds, _, _ = socket.recv_fds(sock, 1 << 20, 3)
        if not msg:
            sys.exit(0)
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            sock.close()
            return json.loads(msg), fds
        for fd in fds:
            os.close(fd)
        sock.send(f"pid {pid}".encode())
        _, status, usage = os.wait4(pid, 0)
        sock.send(f"exit {status} {usage.ru_utime!r} {usage.ru_stime!r}".encode())


def become(request: dict, fds: list[int]) -> None:
    """Turn this forked child into the case's process: session, limits, descriptors, folder,
    environment and argv as the console script would have them."""
    import resource
    import tempfile

    os.setsid()
    limit = request["address_space"]
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    for target, fd in enumerate(fds):
        os.dup2(fd, target)
        os.close(fd)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    tempfile.tempdir = None  # TMPDIR is read again at the first use
    sys.argv = list(request["argv"])
    sys.path[0] = os.path.dirname(request["argv"][0])  # the console script's folder, as for the script


def main() -> None:
    import gc
    import importlib

    sock = socket.socket(fileno=int(sys.argv[1]))
    for name in PRELOAD:
        importlib.import_module(name)
    # the libraries' objects out of the collector's sight: a case's collections would touch
    # (and so copy) every page of them (0.45 -> 0.29 s of CPU for a short run, measured)
    gc.freeze()
    request, fds = serve(sock)
    become(request, fds)
    from crawlerfeed.cli import entry_point

    sys.exit(entry_point())


if __name__ == "__main__":
    main()
