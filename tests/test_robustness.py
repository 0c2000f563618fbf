"""Black-box robustness: the CLI on a corpus of bad, hostile and failing inputs.

Every case (tests/robustness/, see its cases.py) runs the console script's entry point in a
separate process of its own session, in a fresh folder outside the checkout with its own
environment, TMPDIR and a bounded address space (2 GiB) and wall time. The process is forked
from a server that has already imported numpy, scipy and PyYAML (tests/robustness/zygote.py:
a case's process is still its own, and imports crawlerfeed afresh; only the interpreter's
start and the libraries' import, 0.15-0.4 s of CPU, are shared). Each case must end with:

- the expected exit code (2 for a user mistake or an invalid diagram, 1 for a failed run,
  0 for inputs that are merely large, 130/143 for SIGINT/SIGTERM), never killed by a signal;
- no Python traceback, no "internal error" (the CLI's last line of defence), and at most a
  few kilobytes on stderr;
- the expected message, located at file:line where the input is a file;
- no leftover files: nothing of crawlerfeed's in TMPDIR (``crawlerfeed-fmu-*`` extractions,
  ``crawlerfeed-engine-*``/``crawlerfeed-cc-*`` build folders), no ``.part`` file in the folder.

Cases not yet fixed are xfail(strict=True) with the number of the finding in the robustness
issue, so that fixing one turns its case into a pass.
"""

from __future__ import annotations

import importlib.util
import io
import json
import locale
import math
import os
import re
import resource
import shutil
import socket
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("robustness_cases", HERE / "robustness" / "cases.py")
corpus = sys.modules["robustness_cases"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(corpus)

EXE = Path(sys.executable).with_name("crawlerfeed")  # argv[0] of a case, as the console script's
MEMORY_LIMIT = 2 << 30  # bytes of address space per case: a blow-up fails, it does not swap the machine

# the cases whose fix has not landed yet (xfail, strict, with the case's finding)
PENDING: set[str] = set()



def _all_cases():
    cases = corpus.file_cases() + corpus.generated_cases()
    assert PENDING <= {c.name for c in cases}, PENDING - {c.name for c in cases}
    params = []
    for case in cases:
        marks = []
        reason = case.xfail or (f"finding {case.finding}" if case.name in PENDING else None)
        if reason:
            marks.append(pytest.mark.xfail(strict=True, reason=reason))
        if case.unprivileged and os.geteuid() == 0:
            marks.append(pytest.mark.skip(reason="file permissions do not bind root"))
        params.append(pytest.param(case, id=case.name, marks=marks))
    return params


# ------------------------------------------------------------------ the failing FMUs
@pytest.fixture(scope="session")
def failing_fmus(tmp_path_factory) -> dict[str, Path]:
    """fmu/failing.c compiled once per FAIL_MODE and packed as an FMI 2 co-simulation FMU."""
    from crawlerfeed.fmus.build import fmi_headers_dir

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler to build the failing FMUs")
    folder = tmp_path_factory.mktemp("failing-fmus")
    src = HERE / "robustness" / "fmu" / "failing.c"
    md = (HERE / "robustness" / "fmu" / "modelDescription.xml").read_text()
    fmus = {}
    for mode, number in corpus.FAIL_MODES.items():
        so = folder / f"failing{number}.so"
        proc = subprocess.run([cc, "-shared", "-fPIC", "-O1", f"-DFAIL_MODE={number}", "-I", str(fmi_headers_dir()),
                               "-o", str(so), str(src)], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        fmus[mode] = folder / mode.lower() / "failing.fmu"
        fmus[mode].parent.mkdir()
        with zipfile.ZipFile(fmus[mode], "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", md)
            zf.write(so, "binaries/linux64/failing.so")
            zf.write(src, "sources/failing.c")
    return fmus


@pytest.fixture(scope="session")
def cc_cache(tmp_path_factory) -> Path:
    """One compiled-object cache for every case (the FMU step helper, exports)."""
    return tmp_path_factory.mktemp("cc-cache")


# ------------------------------------------------------------------ the case's process
class Forked:
    """A case's process forked by the server (tests/robustness/zygote.py), with the part of
    subprocess.Popen's interface run_case uses: pid, poll, wait, send_signal, communicate
    (text, universal newlines, errors replaced, as Popen(text=True, errors="replace")),
    returncode (negative: killed by that signal) and cpu, its user + system CPU time [s]."""

    def __init__(self, server: socket.socket, request: dict):
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        null = os.open(os.devnull, os.O_RDONLY)
        try:
            socket.send_fds(server, [json.dumps(request).encode()], [null, out_w, err_w])
        finally:
            for fd in (null, out_w, err_w):
                os.close(fd)
        reply = server.recv(256).decode().split()
        if reply[:1] != ["pid"]:
            os.close(out_r)
            os.close(err_r)
            raise RuntimeError(f"the fork server did not start the case: {reply!r}")
        self.args, self.pid, self.returncode, self.cpu = request["argv"], int(reply[1]), None, None
        self._server, self._chunks = server, {out_r: [], err_r: []}
        self._threads = [threading.Thread(target=self._drain, args=(fd,), daemon=True) for fd in (out_r, err_r)]
        self._ended = threading.Thread(target=self._wait_for_exit, daemon=True)
        self._out_fd, self._err_fd = out_r, err_r
        for t in (*self._threads, self._ended):
            t.start()

    def _drain(self, fd: int) -> None:
        with open(fd, "rb", closefd=True) as f:
            self._chunks[fd].append(f.read())

    def _wait_for_exit(self) -> None:
        reply = self._server.recv(256).decode().split()  # exit STATUS USER SYSTEM
        self.cpu = float(reply[2]) + float(reply[3])
        self.returncode = os.waitstatus_to_exitcode(int(reply[1]))

    def poll(self):
        return None if self._ended.is_alive() else self.returncode

    def wait(self, timeout=None):
        self._ended.join(timeout)
        if self._ended.is_alive():
            raise subprocess.TimeoutExpired(self.args, timeout)
        return self.returncode

    def send_signal(self, sig) -> None:
        if self.poll() is None:
            os.kill(self.pid, sig)

    def communicate(self, timeout=None):
        deadline = None if timeout is None else time.monotonic() + timeout
        for t in (*self._threads, self._ended):
            t.join(None if deadline is None else max(0.0, deadline - time.monotonic()))
            if t.is_alive():
                raise subprocess.TimeoutExpired(self.args, timeout)
        enc = locale.getpreferredencoding(False)
        return tuple(io.TextIOWrapper(io.BytesIO(b"".join(self._chunks[fd])), encoding=enc, errors="replace").read()
                     for fd in (self._out_fd, self._err_fd))


@pytest.fixture(scope="session")
def fork_server():
    """The fork server of this test process (one per xdist worker); closed at the end."""
    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    server = subprocess.Popen([sys.executable, str(HERE / "robustness" / "zygote.py"), str(theirs.fileno())],
                              pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                              env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}, start_new_session=True)
    theirs.close()
    try:
        yield ours
    finally:
        ours.close()  # the server reads an empty message and exits
        try:
            server.wait(30)
        except subprocess.TimeoutExpired:  # pragma: no cover
            server.kill()
            server.wait()


# ------------------------------------------------------------------ running one case
def _fill(text: str, work: Path, fmus: dict[str, Path]) -> str:
    text = text.replace("@D@", str(work / "d.yaml")).replace("@W@", str(work))
    return re.sub(r"@FMU_(\w+)@", lambda m: str(fmus[m.group(1)]), text)


def run_case(case, work: Path, fmus: dict[str, Path], cc_cache: Path, server: socket.socket) -> subprocess.CompletedProcess:
    tmp = work / "tmp"
    tmp.mkdir()
    for name, content in case.files.items():
        path = work / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(_fill(content, work, fmus), encoding="utf-8")
    if case.prepare is not None:
        case.prepare(work, fmus)
    env = {**os.environ, "TMPDIR": str(tmp), "PYTHONDONTWRITEBYTECODE": "1", "COLUMNS": "100",
           "CRAWLERFEED_CC_CACHE": str(cc_cache), "CRAWLERFEED_ISOLATE_FMUS": "auto",
           **{k: _fill(v, work, fmus) for k, v in case.env.items()}}
    argv = [str(EXE)] + [_fill(a, work, fmus) for a in case.argv]
    start = time.perf_counter()
    proc = Forked(server, {"argv": argv, "cwd": str(work), "env": env, "address_space": MEMORY_LIMIT})
    try:
        if case.interrupt is not None:
            sig, cpu, delay = case.interrupt
            _wait_for_cpu(proc, cpu)
            if callable(delay):
                _wait_until(proc, delay)
                proc.send_signal(sig)
            else:
                try:
                    proc.wait(delay)
                except subprocess.TimeoutExpired:
                    proc.send_signal(sig)
        out, err = proc.communicate(timeout=case.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, 9)
        proc.communicate()
        raise AssertionError(f"no answer within {case.timeout:g} s") from None
    finally:
        if proc.poll() is None:  # pragma: no cover - only after an error above
            os.killpg(proc.pid, 9)
    done = subprocess.CompletedProcess(argv, proc.returncode, out, err)
    done.wall, done.cpu = time.perf_counter() - start, proc.cpu
    return done


def _cpu_seconds(pid: int) -> float | None:
    """User + system CPU time of a process (Linux /proc), or None."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_for_cpu(proc, seconds: float, limit: float = 120.0) -> None:
    """Until the process has used `seconds` of CPU (its start-up is past, whatever the load of
    the machine), or has ended, or `limit` s of wall time passed."""
    t0 = time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < limit:
        used = _cpu_seconds(proc.pid)
        if used is None or used >= seconds:
            return
        time.sleep(0.05)


def _wait_until(proc, ready, limit: float = 20.0) -> None:
    """Until ready(pid) is true, or the process has ended, or `limit` s of wall time passed."""
    t0 = time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < limit and not ready(proc.pid):
        time.sleep(0.02)


def _leftovers(work: Path) -> list[str]:
    """What a case left behind: anything of crawlerfeed's in its TMPDIR (FMU extractions,
    build and engine work folders, private compile caches), .part files in its folder."""
    left = [p.name for p in (work / "tmp").iterdir() if p.name.startswith(("crawlerfeed", "cf-"))]
    left += [str(p.relative_to(work)) for p in work.rglob("*") if ".part" in p.name]
    return left


@pytest.mark.parametrize("case", _all_cases())
def test_bad_input(case, tmp_path, failing_fmus, cc_cache, fork_server):
    work = tmp_path / "case"
    work.mkdir()
    try:
        proc = run_case(case, work, failing_fmus, cc_cache, fork_server)
        err = proc.stderr
        said = err.replace(str(work), "<case>")  # patterns must not match the case's own folder name
        assert proc.returncode >= 0, f"killed by signal {-proc.returncode}: {err[-2000:]}"
        assert "Traceback" not in err, err[-3000:]
        assert "internal error" not in err, err[-3000:]
        assert len(err) <= case.max_stderr, f"{len(err)} characters on stderr: {err[:500]}..."
        assert proc.returncode == case.exit, f"exit {proc.returncode}, expected {case.exit}: {err[-2000:]}"
        for pattern in case.stderr:
            assert re.search(pattern, said), f"{pattern!r} not in stderr: {said[-2000:]}"
        for pattern in case.stderr_not:
            assert not re.search(pattern, said), f"{pattern!r} in stderr: {said[-2000:]}"
        if case.at is not None:
            file, line = case.at.split(":")
            assert re.search(rf"{re.escape(str(work / file))}:{line}:\d+", err), \
                f"not located at {case.at}: {err[-2000:]}"
        if case.max_errors is not None:
            assert err.count("error:") <= case.max_errors, err
        assert not _leftovers(work), _leftovers(work)
        if case.check is not None:
            case.check(work, proc)
    finally:
        for p in (work, *work.rglob("*")):  # read-only folders of the case
            if p.is_dir() and not p.is_symlink():
                os.chmod(p, 0o755)


def test_corpus_size():
    """The corpus covers every finding of the robustness issue (1-6) with many inputs."""
    cases = corpus.file_cases() + corpus.generated_cases()
    assert len({c.name for c in cases}) == len(cases), "two cases with one name"
    assert {c.finding for c in cases} >= {1, 2, 3, 4, 5, 6}
    assert len(cases) >= 90


# ------------------------------------------------------------------ generated documents
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from crawlerfeed.diagram.components import NODE_KEYS  # noqa: E402
from crawlerfeed.diagram.document import TOP_KEYS  # noqa: E402
from crawlerfeed.diagram.experiment import EXPERIMENT_KEYS  # noqa: E402

BLOCK_TYPES = ("constant", "gain", "mass", "lugre", "sum", "product", "integrator", "screw_beam", "table",
               "feed_profile", "transfer_function", "state_space", "recorder", "sine", "saturation")
NAMES = ("m", "k", "F", "u", "y", "x", "v", "value", "n", "signs", "n_elements", "E", "sigma0", "signals",
         "path", "num", "den", "A", "B", "C", "D", "s", "a", "b", "rule", "from", "parameter_sets", "derived_sets")
SPECIAL = ("1 kg", "2 mm/s", "-1 ms", "1e308 s", "0 N", "1e-4", "$s.m", "$a.b", "a.y -> b.u", "x", "", " ",
           "nan", "inf", ".nan", "1 kg*m", "3 m/s", "[1, 2]", "{a: 1}", "c\n", "\x00", "1e400", "-0", "~")
scalars = st.one_of(st.none(), st.booleans(), st.integers(-3, 100), st.sampled_from(SPECIAL),
                    st.floats(-1e3, 1e3), st.sampled_from((math.nan, math.inf, -math.inf, 1e308, 5e-324)),
                    st.text(max_size=12))
keys = st.one_of(st.sampled_from(TOP_KEYS + NODE_KEYS + EXPERIMENT_KEYS + NAMES), st.text(max_size=6),
                 st.integers(-2, 2), st.booleans())
values = st.recursive(scalars, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                      st.dictionaries(keys, kids, max_size=4)), max_leaves=20)
node_names = st.sampled_from(("a", "b", "c", "body", "s", "_x", "c\n", "1a", "a-b"))


@st.composite
def diagrams(draw):
    """Documents shaped like diagrams (so that they reach past the first checks), with any
    value anywhere."""
    names = draw(st.lists(node_names, min_size=1, max_size=4, unique=True))
    nodes = {}
    for name in names:
        spec = {"type": draw(st.one_of(st.sampled_from(BLOCK_TYPES), values))}
        for key in draw(st.lists(st.sampled_from(NODE_KEYS), max_size=3, unique=True)):
            spec[key] = draw(st.one_of(st.dictionaries(st.sampled_from(NAMES), values, max_size=4), values))
        nodes[name] = spec
    ports = st.builds(lambda a, p, b, q: f"{a}.{p} -> {b}.{q}", node_names, st.sampled_from(NAMES), node_names,
                      st.sampled_from(NAMES))
    doc = {"nodes": nodes,
           "experiment": draw(st.dictionaries(st.sampled_from(EXPERIMENT_KEYS), scalars, max_size=5)),
           "connections": draw(st.lists(st.one_of(ports, scalars), max_size=5))}
    for key in draw(st.lists(st.sampled_from(TOP_KEYS), max_size=3, unique=True)):
        doc[key] = draw(values)
    return doc


def _load_only_user_errors(path, overrides=None):
    from crawlerfeed.diagram import load_diagram
    from crawlerfeed.errors import UserError

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (min(MEMORY_LIMIT * 2, hard) if hard > 0 else MEMORY_LIMIT * 2, hard))
    try:
        load_diagram(path, overrides)
    except UserError:
        pass  # the project's own error: a located message for the user
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


_FUZZ = settings(max_examples=150, deadline=None, derandomize=True,
                 suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@_FUZZ
@given(doc=diagrams())
def test_generated_documents_give_only_user_errors(doc, tmp_path):
    import yaml

    path = tmp_path / "g.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    _load_only_user_errors(path)


GOOD_TEXT = corpus.GOOD + "parameter_files: [p.yaml]\n"
PARAMS_TEXT = "parameter_sets:\n  s: {m: 2 kg}\nderived_sets:\n  d: {rule: transmission_ratios, from: [s]}\n"


@_FUZZ
@given(at=st.integers(0, len(GOOD_TEXT)), cut=st.integers(0, 12),
       insert=st.text(alphabet="{}[]:,-&*!|>'\"#%@ \n\tabkms.0123456789e", max_size=12))
def test_edited_documents_give_only_user_errors(at, cut, insert, tmp_path):
    (tmp_path / "p.yaml").write_text(PARAMS_TEXT)
    path = tmp_path / "g.yaml"
    path.write_text(GOOD_TEXT[:at] + insert + GOOD_TEXT[at + cut:], encoding="utf-8")
    _load_only_user_errors(path)


@_FUZZ
@given(sets=st.lists(st.tuples(st.one_of(st.sampled_from(("body.m", "force.value", "body.x0", "force.y", "body")),
                                         st.text(max_size=10)), st.text(max_size=16)), max_size=3))
def test_set_values_give_only_user_errors(sets, tmp_path):
    from crawlerfeed.cli_engine import _value

    path = tmp_path / "g.yaml"
    path.write_text(corpus.GOOD, encoding="utf-8")
    _load_only_user_errors(path, {k: _value(v) for k, v in sets})


# ------------------------------------------------------------------ the worker-process proxy
def test_isolated_block_steps_and_rolls_back_like_the_block_in_process():
    """Any block behind the proxy gives bit-identical outputs (the doubles cross the pipe
    packed, not printed), its state round-trips, and closing removes its folder."""
    from crawlerfeed.fmus.isolated import IsolatedBlock
    from crawlerfeed.registry import block_types

    lugre = block_types()["lugre"]
    here, there = lugre("f", {}), IsolatedBlock("f", lugre, ("f", {}))
    assert [v.name for v in there.outputs] == [v.name for v in here.outputs] and there.feedthrough() == here.feedthrough()
    h = 1e-4

    def run(blocks, k0, k1):
        for k in range(k0, k1):
            for b in blocks:
                b.u[0] = 2e-3 * math.sin(40 * k * h)
                b.do_step(k * h, h)

    for b in (here, there):
        b.initialize(0.0)
    run((here, there), 0, 200)
    assert there.y == here.y
    saved, y_saved = there.get_state(), list(there.y)
    run((there,), 200, 300)
    moved = list(there.y)
    there.set_state(saved)
    assert there.y == y_saved
    run((there,), 200, 300)
    assert there.y == moved
    folder = Path(there._folder)
    assert folder.is_dir()
    there.terminate()
    there.close()
    assert not folder.exists() and not there._proc.is_alive()


# ------------------------------------------------------------------ the Python API
API_PROBES = {
    "load_none": lambda cf, s, r, w: cf.load(None),
    "load_int": lambda cf, s, r, w: cf.load(42),
    "load_bytes": lambda cf, s, r, w: cf.load(b"x"),
    "load_parameters_list": lambda cf, s, r, w: cf.load(s.path, [1]),
    "with_parameters_int_key": lambda cf, s, r, w: cf.with_parameters(s, {1: 2}),
    "with_parameters_list": lambda cf, s, r, w: cf.with_parameters(s, [1, 2]),
    "with_parameters_not_a_spec": lambda cf, s, r, w: cf.with_parameters(42, {}),
    "simulate_not_a_spec": lambda cf, s, r, w: cf.simulate(42),
    "simulate_record_int": lambda cf, s, r, w: cf.simulate(s, record=5),
    "parameters_not_a_spec": lambda cf, s, r, w: cf.parameters(object()),
    "simulate_reference_rtol_text": lambda cf, s, r, w: cf.simulate_reference(s, rtol="x"),
    "to_numpy_unknown_signal": lambda cf, s, r, w: cf.to_numpy(r, ["nosuch"]),
    "to_numpy_not_a_result": lambda cf, s, r, w: cf.to_numpy(42),
    "to_dataframe_not_a_result": lambda cf, s, r, w: cf.to_dataframe(42),
    "plot_unwritable_path": lambda cf, s, r, w: cf.plot(r, path="/proc/crawlerfeed-x.png"),
    "plot_onto_a_folder": lambda cf, s, r, w: cf.plot(r, path=str(w)),
    "plot_not_a_result": lambda cf, s, r, w: cf.plot(42),
    "with_record_int": lambda cf, s, r, w: cf.with_record(s, 5),
    "description_not_a_spec": lambda cf, s, r, w: cf.description(42),
    "load_spec_none": lambda cf, s, r, w: cf.load_spec(None),
    "load_diagram_int": lambda cf, s, r, w: cf.load_diagram(42),
    "plan_int": lambda cf, s, r, w: cf.plan(42),
    "check_int": lambda cf, s, r, w: cf.check(42),
}


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    import crawlerfeed as cf

    folder = tmp_path_factory.mktemp("api")
    (folder / "d.yaml").write_text(corpus.GOOD)
    spec = cf.load(folder / "d.yaml")
    return spec, cf.simulate(spec)


@pytest.mark.parametrize("probe", sorted(API_PROBES))
def test_api_wrong_argument_is_a_user_error(probe, small_run, tmp_path):
    """Every public function refuses a wrong argument with cf.UserError naming the function."""
    import crawlerfeed as cf

    spec, result = small_run
    with pytest.raises(cf.UserError) as err:
        API_PROBES[probe](cf, spec, result, tmp_path)
    assert str(err.value).strip()


def test_api_takes_a_path_where_a_spec_is_expected(small_run):
    """cf.simulate("d.yaml") runs the file, as cf.simulate(cf.load("d.yaml")) does."""
    import crawlerfeed as cf

    spec, result = small_run
    again = cf.simulate(str(spec.path))
    assert again.names == result.names and (again.time == result.time).all()
    assert all((again[s] == result[s]).all() for s in result.names)
