"""The robustness corpus as cases: bad, hostile and failing inputs for the CLI.

Two sources:

- ``diagrams/*.yaml``: one diagram per file, its expectations in ``#:`` header lines
  (``case``, ``argv`` with ``@D@`` for the diagram, ``exit`` (default 2), ``stderr`` /
  ``stderr_not`` regexes, ``finding`` (the number in the robustness issue), ``xfail``,
  ``timeout``, ``max_stderr``, ``max_errors``); a line ending in ``#!`` is where the error
  must be located (``file:line:``); ``#: file: NAME`` starts a further file of the case.
- the generated cases below: inputs that cannot be written as plain UTF-8 text (encodings,
  1 MB files, thousands of nodes), command-line misuse on a good diagram, hostile FMU
  archives and FMUs that fail inside their binary (built from ``fmu/failing.c``), and
  interrupted runs.

Placeholders in argv and text files: ``@D@`` the diagram, ``@W@`` the case's folder,
``@FMU_<MODE>@`` a failing FMU (modes in ``FAIL_MODES``).
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import struct
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent
# FAIL_MODE of fmu/failing.c: what fmi2DoStep does from t_fail = 5 ms on
FAIL_MODES = {"ERROR": 0, "SEGV": 1, "ABORT": 2, "EXIT": 3, "HANG": 4, "QUIET_EXIT": 5}


@dataclass
class Case:
    name: str
    files: dict[str, str | bytes] = field(default_factory=dict)
    argv: list[str] = field(default_factory=lambda: ["check", "@D@"])
    exit: int = 2
    stderr: list[str] = field(default_factory=list)
    stderr_not: list[str] = field(default_factory=list)
    at: str | None = None            # "d.yaml:5": the error's location
    finding: int | None = None
    xfail: str | None = None
    timeout: float = 60.0
    max_stderr: int = 8000
    max_errors: int | None = None
    env: dict[str, str] = field(default_factory=dict)
    prepare: Callable[[Path, dict], None] | None = None  # extra set-up in (folder, {mode: FMU})
    check: Callable[[Path, object], None] | None = None  # extra assertions on (folder, process)
    # (signal, after s of CPU, then s of wall time or until ready(pid) is true)
    interrupt: tuple[int, float, float | Callable[[int], bool]] | None = None
    unprivileged: bool = False       # needs file permissions that bind (not as root)


# ------------------------------------------------------------------ the YAML files
def _parse_file(path: Path) -> Case:
    text = path.read_text(encoding="utf-8")
    case = Case(path.stem)
    files: dict[str, list[str]] = {"d.yaml": []}
    current = "d.yaml"
    for line in text.splitlines(keepends=True):
        m = re.match(r"#: (\w+): ?(.*)$", line.rstrip("\n"))
        if m and m.group(1) == "file":
            current = m.group(2).strip()
            files[current] = []
            continue
        files[current].append(line)
        if m:
            key, value = m.groups()
            if key == "argv":
                case.argv = value.split()
            elif key in ("exit", "finding", "max_stderr", "max_errors"):
                setattr(case, key, int(value))
            elif key == "timeout":
                case.timeout = float(value)
            elif key in ("stderr", "stderr_not"):
                getattr(case, key).append(value)
            elif key in ("xfail", "case"):
                setattr(case, key if key == "xfail" else "_description", value)
            else:
                raise ValueError(f"{path}: unknown header key {key!r}")
        if line.rstrip().endswith("#!"):
            case.at = f"{current}:{len(files[current])}"
    case.files = {name: "".join(lines) for name, lines in files.items()}
    return case


def file_cases() -> list[Case]:
    return [_parse_file(p) for p in sorted((HERE / "diagrams").glob("*.yaml"))]


# ------------------------------------------------------------------ generated cases
GOOD = """\
experiment: {stop: 0.01 s, step: 1 ms}
nodes:
  force: {type: constant, parameters: {value: 2}}
  body: {type: mass, parameters: {m: 4 kg}}
connections: [force.y -> body.F]
record: [body.x, body.v]
"""

FMU_DIAGRAM = """\
experiment: {{stop: 0.01 s, step: 1 ms}}
nodes:
  src: {{type: constant, parameters: {{value: 1}}}}
  f: {{fmu: @FMU_{mode}@{extra}}}
connections: [src.y -> f.u]
record: [f.y]
"""


def _readonly_dir(work: Path, fmus=None) -> None:
    (work / "ro").mkdir()
    os.chmod(work / "ro", 0o555)


def _readonly_file(work: Path, fmus=None) -> None:
    (work / "ro.csv").write_text("keep\n")
    os.chmod(work / "ro.csv", 0o444)


def _mkdir(name):
    return lambda work, fmus=None: (work / name).mkdir()


def _strict_json(work: Path, proc) -> None:
    def refuse(token):
        raise AssertionError(f"not JSON: {token} in --json output")

    json.loads(proc.stdout, parse_constant=refuse)


def _rows(path: Path) -> list[list[float]]:
    lines = path.read_text().splitlines()
    return [[float(x) for x in line.split(",")] for line in lines[1:]]


def _kept_rows_to(t_last: float, n_rows: int | None = None):
    """The CSV is complete (every row has every column) and ends at t_last."""
    def check(work: Path, proc) -> None:
        out = work / "o.csv"
        assert out.exists(), "the rows so far were not written"
        header = out.read_text().splitlines()[0].split(",")
        rows = _rows(out)
        assert rows and all(len(r) == len(header) for r in rows)
        assert abs(rows[-1][0] - t_last) < 1e-12, f"last row at t = {rows[-1][0]}, expected {t_last}"
        if n_rows is not None:
            assert len(rows) == n_rows
        assert all(math.isfinite(x) for r in rows for x in r), "a kept row holds a non-finite value"
    return check


def _interrupted(work: Path, proc) -> None:
    out = work / "o.csv"
    assert out.exists(), "an interrupted run must write the rows so far"
    rows = _rows(out)
    assert len(rows) > 10 and all(len(r) == len(rows[0]) for r in rows)
    assert len([ln for ln in proc.stderr.strip().splitlines() if ln.strip()]) == 1, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "interrupted" and summary["steps"] == 10 * (len(rows) - 1)
    assert abs(summary["stop"] - rows[-1][0]) < 1e-9


def _about_as_fast_as_libyaml(work: Path, proc) -> None:
    """`check` of a 1 MB file within twice the CPU time of a bare libyaml load of it, plus
    0.5 s to start. CPU time, not wall time: a loaded machine stretches the wall times of the
    two sides unequally (the case and the bare load run at different moments), not their CPU
    times. Measured (PyYAML 6, 1 MB, one BLAS thread): bare libyaml 0.53 s, check 0.91 s in a
    fresh process (0.75 s forked), the pure-Python parser 2.2 s, i.e. check on it about 2.8 s
    against the bound's 1.56 s: 1.7 times the bound's margin on the good side, 1.8 on the bad
    one (the 2 MB file of before had 1.9 and 1.3 against 3 x bare + 1 s, at twice the cost)."""
    import time

    import yaml

    text = (work / "p.yaml").read_text()
    t0 = time.process_time()
    yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    bare = time.process_time() - t0
    assert proc.cpu <= 2 * bare + 0.5, f"check took {proc.cpu:.1f} s of CPU, a bare libyaml load {bare:.1f} s"


def encoding_cases() -> list[Case]:
    head = "experiment: {stop: 0.01 s, step: 1 ms}\nnodes:\n"
    return [
        Case("latin1_bytes", {"d.yaml": (head + "  body: {type: mass, description: caf\xe9}\n").encode("latin-1")},
             stderr=["UTF-8"], at="d.yaml:3", finding=6),
        Case("nul_byte", {"d.yaml": (head + "  body: {type: mass}\x00\n").encode()},
             stderr=["NUL|null"], at="d.yaml:3", finding=6),
        Case("utf16_file", {"d.yaml": (head + "  body: {type: mass}\n").encode("utf-16")},
             stderr=["UTF-16"], at="d.yaml:1", finding=6),
    ]


def size_cases() -> list[Case]:
    n = 3000
    chain = ["experiment: {stop: 2 ms, step: 1 ms}", "nodes:", "  g0: {type: constant, parameters: {value: 1}}"]
    chain += [f"  g{i}: {{type: gain, parameters: {{k: 1}}}}" for i in range(1, n)]
    chain += ["connections:"] + [f"  - g{i - 1}.y -> g{i}.u" for i in range(1, n)]
    chain += [f"record: [g{n - 1}.y]", ""]
    big = ["parameter_files: [p.yaml]", "experiment: {stop: 0.01 s, step: 1 ms}", "nodes:",
           "  body: {type: mass, parameter_sets: [s0], inputs: {F: 0 N}}", ""]
    entry = "    {name}: {{value: 1.5 kg, source: 'a measured mass, see the test bench notes'}}"
    params = ["parameter_sets:", "  s0: {m: 1 kg}", "  s1:"]
    params += [entry.format(name=f"p{i}") for i in range(1_000_000 // len(entry))] + [""]
    return [
        Case("check_3000_node_chain", {"d.yaml": "\n".join(chain)}, exit=0, timeout=25, finding=4,
             stderr_not=["."]),
        Case("run_3000_outputs", {"d.yaml": "\n".join(chain)}, argv=["run", "@D@", "--quiet", "--json"],
             exit=0, timeout=40, finding=4),
        Case("check_1_MB_yaml", {"d.yaml": "\n".join(big), "p.yaml": "\n".join(params)}, exit=0, timeout=300,
             finding=6, check=_about_as_fast_as_libyaml),
    ]


def cli_cases() -> list[Case]:
    run = ["run", "@D@", "--quiet"]
    cases = [
        Case("out_is_a_directory", {"d.yaml": GOOD}, run + ["--out", "@W@/dir"], prepare=_mkdir("dir"),
             stderr=["--out"], finding=2),
        Case("out_in_readonly_folder", {"d.yaml": GOOD}, run + ["--out", "@W@/ro/o.csv"], prepare=_readonly_dir,
             stderr=["--out"], finding=2, unprivileged=True),
        Case("out_readonly_file", {"d.yaml": GOOD}, run + ["--out", "@W@/ro.csv"], prepare=_readonly_file,
             stderr=["--out"], finding=2, unprivileged=True),
        Case("out_in_proc", {"d.yaml": GOOD}, run + ["--out", "/proc/crawlerfeed-o.csv"], stderr=["--out"],
             finding=2),
        Case("out_wrong_format", {"d.yaml": GOOD}, run + ["--out", "@W@/o.xlsx"], stderr=["--out"], finding=2),
        Case("plot_unknown_format", {"d.yaml": GOOD}, run + ["--plot", "@W@/x.xyz"], stderr=["--plot"],
             finding=2),
        Case("plot_is_a_directory", {"d.yaml": GOOD}, run + ["--plot", "@W@/dir"], prepare=_mkdir("dir"),
             stderr=["--plot"], finding=2),
        Case("plot_nothing_recorded", {"d.yaml": GOOD.replace("record: [body.x, body.v]", "record: []")},
             run + ["--plot", "@W@/p.png"], stderr=["--plot"], finding=2),
        Case("export_output_is_a_directory", {}, ["export-fmu", "gain", "-o", "@W@/g.fmu"],
             prepare=_mkdir("g.fmu"), stderr=["-o"], finding=2),
        Case("export_output_in_proc", {}, ["export-fmu", "gain", "-o", "/proc/crawlerfeed-g.fmu"], stderr=["-o"],
             finding=2),
        Case("export_output_in_readonly_folder", {}, ["export-fmu", "gain", "-o", "@W@/ro/g.fmu"],
             prepare=_readonly_dir, stderr=["-o"], finding=2, unprivileged=True),
        Case("reproduce_out_is_a_file", {"taken": "x"}, ["reproduce", "--out", "@W@/taken", "--only", "8"],
             stderr=["--out"], finding=2),
        Case("export_step_nan", {}, ["export-fmu", "gain", "--step", "nan", "-o", "@W@/g.fmu"],
             stderr=["--step"], finding=6),
        Case("export_step_negative", {}, ["export-fmu", "gain", "--step", "-1", "-o", "@W@/g.fmu"],
             stderr=["--step"], finding=6),
        Case("export_cc_missing", {}, ["export-fmu", "gain", "-o", "@W@/g.fmu"], env={"CC": "/nonexistent/cc"},
             stderr=["/nonexistent/cc"], finding=6),
        Case("export_cc_shell_text", {}, ["export-fmu", "gain", "-o", "@W@/g.fmu"],
             env={"CC": "gcc; touch @W@/pwned"}, stderr=["CC"], finding=6,
             check=lambda work, proc: not (work / "pwned").exists() or (_ for _ in ()).throw(
                 AssertionError("CC ran a shell command"))),
        Case("run_stop_nan", {"d.yaml": GOOD}, run + ["--stop", "nan"], stderr=["stop"], finding=2),
        Case("run_step_zero", {"d.yaml": GOOD}, run + ["--step", "0"], stderr=["step"]),
        Case("run_set_nan_mass", {"d.yaml": GOOD}, run + ["--set", "body.m=.nan"], stderr=["parameter 'm' must be a number"]),
        Case("run_set_unknown_node", {"d.yaml": GOOD}, run + ["--set", "bdy.m=1"], stderr=["did you mean 'body'"]),
        Case("run_missing_diagram", {}, ["run", "@W@/nowhere.yaml"], stderr=["no such file"]),
        Case("run_diagram_is_a_directory", {}, ["run", "@W@"], stderr=["cannot read|directory|folder"]),
        Case("run_set_without_equals", {"d.yaml": GOOD}, run + ["--set", "body.m"], stderr=["expected node.param"]),
    ]
    return cases


def numeric_cases() -> list[Case]:
    nan_friction = """\
experiment: {stop: 0.01 s, step: 1 ms}
nodes:
  src: {type: constant, parameters: {value: 0.001}}
  friction: {type: lugre, parameters: {sigma0: .nan}}
  body: {type: mass, parameters: {m: 1 kg}}
connections: [src.y -> friction.v, friction.F -> body.F]
record: [body.x, friction.F]
"""
    # finite parameters whose product is not: non-finite from the first row on, at the gain
    inf_at_start = """\
experiment: {stop: 0.01 s, step: 1 ms}
nodes:
  src: {type: constant, parameters: {value: 1e308}}
  amp: {type: gain, parameters: {k: 10}}
  body: {type: mass, parameters: {m: 1 kg}}
connections: [src.y -> amp.u, amp.y -> body.F]
record: [body.x, amp.y]
"""
    blow_up = """\
experiment: {stop: 1 s, step: 1 ms}
nodes:
  x: {type: integrator, parameters: {x0: 1}}
  k: {type: gain, parameters: {k: 1e30}}
connections: [x.y -> k.u, k.y -> x.u]
record: [x.y, k.y]
"""
    run = ["run", "@D@", "--quiet", "--json", "--out", "@W@/o.csv"]
    return [
        Case("nan_parameter_refused_by_check", {"d.yaml": nan_friction}, exit=2, at="d.yaml:4",
             stderr=["sigma0"], finding=3),
        Case("first_row_non_finite_names_its_source", {"d.yaml": inf_at_start}, run, exit=1,
             stderr=[r"amp\.y = inf at t = 0 s", "no rows"], stderr_not=[r"body\."], finding=3,
             check=lambda w, p: (_strict_json(w, p), _no_rows(w))),
        Case("blow_up_keeps_finite_rows", {"d.yaml": blow_up}, run, exit=1,
             stderr=[r"non-finite value k\.y = inf"], finding=3,
             check=lambda w, p: (_strict_json(w, p), _counted_rows(w, p))),
        Case("failed_step_reports_progress", {"d.yaml": FMU_DIAGRAM.format(mode="ERROR", extra="")}, run,
             exit=1, stderr=["fmi2DoStep failed at t = 0.005 s"], finding=3,
             check=lambda w, p: (_kept_rows_to(0.005, 6)(w, p), _summary_at(w, p, 0.005))),
    ]


def _no_rows(work: Path) -> None:
    assert _rows(work / "o.csv") == []


def _counted_rows(work: Path, proc) -> None:
    rows = _rows(work / "o.csv")
    n = int(re.search(r"the (\d+) rows", proc.stderr).group(1))
    assert n == len(rows) and all(math.isfinite(x) for r in rows for x in r)


def _summary_at(work: Path, proc, t: float) -> None:
    s = json.loads(proc.stdout)
    assert abs(s["stop"] - t) < 1e-12 and s["status"] == "failed", s


# ------------------------------------------------------------------ FMUs
def _rezip(src: Path, dst: Path, *, md: str | None = None, extra: dict | None = None,
           links: dict | None = None, drop=()) -> None:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            if info.filename in drop:
                continue
            data = zin.read(info.filename)
            if info.filename == "modelDescription.xml" and md is not None:
                data = md.encode()
            zout.writestr(info, data)
        for name, data in (extra or {}).items():
            zout.writestr(name, data)
        for name, target in (links or {}).items():
            info = zipfile.ZipInfo(name)
            info.external_attr = (0o120777 << 16)
            zout.writestr(info, target)


def _declare_size(path: Path, member: str, size: int) -> None:
    """Rewrite the uncompressed size the archive declares for `member` in its local header
    and its central directory entry (a zip bomb's header, without the gigabytes)."""
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        offset = zf.getinfo(member).header_offset
    struct.pack_into("<I", data, offset + 22, size)
    name, pos = member.encode(), 0
    while True:
        pos = data.find(b"PK\x01\x02", pos)
        assert pos >= 0, member
        n = struct.unpack_from("<H", data, pos + 28)[0]
        if bytes(data[pos + 46:pos + 46 + n]) == name:
            struct.pack_into("<I", data, pos + 24, size)
            break
        pos += 4
    path.write_bytes(bytes(data))


def fmu_archive_cases() -> list[Case]:
    """Hostile archives made from the well-behaved failing FMU (mode ERROR)."""
    md = (HERE / "fmu" / "modelDescription.xml").read_text()

    def diagram(name: str) -> dict:
        return {"d.yaml": FMU_DIAGRAM.format(mode="ERROR", extra="").replace("@FMU_ERROR@", name)}

    def archive(name, **kw):
        def make(work: Path, fmus: dict) -> None:
            _rezip(fmus["ERROR"], work / name, **kw)
        return make

    def bomb(work: Path, fmus: dict) -> None:
        _rezip(fmus["ERROR"], work / "bomb.fmu", extra={"resources/zeros.bin": b"\0" * (1 << 20)})
        _declare_size(work / "bomb.fmu", "resources/zeros.bin", 4_000_000_000)

    def many(work: Path, fmus: dict) -> None:
        with zipfile.ZipFile(fmus["ERROR"]) as zin, zipfile.ZipFile(work / "many.fmu", "w") as zout:
            for info in zin.infolist():
                zout.writestr(info, zin.read(info.filename))
            # one entry over the limit (was 100 000: five times the writing and reading for
            # the same refusal, and the boundary itself was not tried)
            from crawlerfeed.fmus.fmu_archive import MAX_ENTRIES

            for i in range(MAX_ENTRIES + 1 - len(zin.infolist())):
                zout.writestr(f"resources/e{i}", b"")

    def huge_md(work: Path, fmus: dict) -> None:
        padded = md.replace("</fmiModelDescription>", "<!--" + " " * (1 << 20) + "-->\n</fmiModelDescription>")
        _rezip(fmus["ERROR"], work / "hugemd.fmu", md=padded)
        _declare_size(work / "hugemd.fmu", "modelDescription.xml", 100 << 20)

    xxe = md.replace('<?xml version="1.0" encoding="UTF-8"?>',
                     '<?xml version="1.0"?>\n<!DOCTYPE m [<!ENTITY x SYSTEM "file:///etc/passwd">]>').replace(
        'description="y(t+h)', 'description="&x; y(t+h)')
    laughs = md.replace('<?xml version="1.0" encoding="UTF-8"?>', '<?xml version="1.0"?>\n<!DOCTYPE m [' + "".join(
        f'<!ENTITY l{i} "' + f"&l{i - 1};" * 10 + '">' for i in range(1, 10)).replace("&l0;" * 10, "lol") + "]>"
    ).replace('description="y(t+h)', 'description="&l9; y(t+h)')
    traversal = md.replace('modelIdentifier="failing"', 'modelIdentifier="../../../tmp/evil"')
    return [
        Case("fmu_zip_slip", diagram("slip.fmu"), prepare=archive("slip.fmu", extra={"../../evil.txt": "x"}),
             stderr=["refusing to extract"]),
        Case("fmu_absolute_entry", diagram("abs.fmu"), prepare=archive("abs.fmu", extra={"/tmp/evil.txt": "x"}),
             stderr=["refusing to extract"]),
        Case("fmu_symlink_entry", diagram("link.fmu"),
             prepare=archive("link.fmu", links={"resources/passwd": "/etc/passwd"}), stderr=["refusing to extract"]),
        Case("fmu_model_identifier_traversal", diagram("trav.fmu"), prepare=archive("trav.fmu", md=traversal),
             stderr=["no binary|modelIdentifier"]),
        Case("fmu_xxe", diagram("xxe.fmu"), prepare=archive("xxe.fmu", md=xxe), stderr_not=["root:"],
             stderr=["xxe.fmu"]),
        Case("fmu_billion_laughs", diagram("laughs.fmu"), prepare=archive("laughs.fmu", md=laughs),
             stderr=["laughs.fmu"], timeout=30),
        Case("fmu_not_a_zip", {**diagram("nozip.fmu"), "nozip.fmu": b"MZ\x90\x00 not a zip"}, stderr=["not a zip"]),
        Case("fmu_without_model_description", diagram("nomd.fmu"),
             prepare=archive("nomd.fmu", drop=("modelDescription.xml",)), stderr=["no modelDescription.xml"]),
        Case("fmu_zip_bomb_resource", diagram("bomb.fmu"), prepare=bomb, stderr=["bomb.fmu.*(size|large|limit)"],
             finding=4),
        Case("fmu_many_entries", diagram("many.fmu"), prepare=many, stderr=["many.fmu.*(entries|limit)"],
             finding=4, timeout=60),
        Case("fmu_huge_model_description", diagram("hugemd.fmu"), prepare=huge_md,
             stderr=["hugemd.fmu.*modelDescription.xml.*(size|large|limit)"], finding=4),
    ]


def fmu_binary_cases() -> list[Case]:
    run = ["run", "@D@", "--quiet", "--json", "--out", "@W@/o.csv"]
    cases = []
    for mode, what in (("SEGV", "SIGSEGV"), ("ABORT", "SIGABRT"), ("EXIT", "exit status 3"),
                       ("QUIET_EXIT", "exit status 0")):
        cases.append(Case(f"fmu_{mode.lower()}_in_do_step", {"d.yaml": FMU_DIAGRAM.format(mode=mode, extra="")},
                          run, exit=1, finding=1,
                          stderr=["node 'f'", r"failing\.fmu", r"t = 0\.005 s", what],
                          check=lambda w, p: (_kept_rows_to(0.005, 6)(w, p), _strict_json(w, p))))
    cases.append(Case("fmu_hang_in_do_step", {"d.yaml": FMU_DIAGRAM.format(mode="HANG", extra=", timeout: 1 s")},
                      run, exit=1, finding=1, timeout=30,
                      stderr=["node 'f'", r"failing\.fmu", r"t = 0\.005 s", "did not return within 1 s"],
                      check=_kept_rows_to(0.005, 6)))
    return cases


def _descendants(pid: int) -> list[int]:
    """The processes below `pid` (Linux /proc/PID/task/*/children), children first."""
    found, todo = [], [pid]
    while todo:
        p = todo.pop(0)
        for task in Path(f"/proc/{p}/task").glob("*/children"):
            try:
                kids = [int(k) for k in task.read_text().split()]
            except OSError:
                continue
            found += kids
            todo += kids
    return found


def _fmu_worker_sleeping(pid: int) -> bool:
    """A process below the case's, its FMU worker, sleeps in nanosleep: the hanging FMU's
    fmi2DoStep (``for (;;) sleep(1)``, fmu/failing.c) has been reached. The case's own
    process is not looked at (it waits for the worker's answer in a futex or poll)."""
    for child in _descendants(pid):
        try:
            if "nanosleep" in Path(f"/proc/{child}/wchan").read_text():
                return True
        except OSError:
            pass
    return False


def interrupt_cases() -> list[Case]:
    long_run = """\
experiment: {stop: 100000 s, step: 1 ms, output_interval: 10 ms}
nodes:
  force: {type: sine, parameters: {amplitude: 1, frequency: 1 Hz}}
  body: {type: mass, parameters: {m: 1 kg}}
connections: [force.y -> body.F]
record: [body.x, body.v]
"""
    run = ["run", "@D@", "--quiet", "--json", "--out", "@W@/o.csv"]
    # The signal comes once the case's process has used this much CPU (its start-up is past,
    # whatever the load), then after the delay. The process is forked with numpy, scipy and
    # PyYAML imported (test_robustness): its start-up up to the first step (crawlerfeed's
    # import, loading, the stability prediction) costs 0.3-0.6 s of CPU, so 1.0 s is well
    # into the run: the Python engine steps this small diagram at ~700 000 steps per second
    # (20 000 in 0.03 s, measured), so the remaining >= 0.4 s give thousands of rows
    # (_interrupted asks > 10), and the 1e8 steps of the whole run cannot end first. The
    # hanging FMU's run spends its time waiting for the FMU's worker, not computing: it is
    # signalled once the worker sleeps in the FMU's hanging step (or after 20 s).
    return [
        Case("sigint_keeps_rows", {"d.yaml": long_run}, run, exit=130, interrupt=(signal.SIGINT, 1.0, 0.1),
             stderr=["interrupted"], finding=5, check=_interrupted),
        Case("sigterm_keeps_rows", {"d.yaml": long_run}, run, exit=143, interrupt=(signal.SIGTERM, 1.0, 0.1),
             stderr=["terminated|interrupted"], finding=5, check=_interrupted),
        Case("sigterm_fmu_run_cleans_up", {"d.yaml": FMU_DIAGRAM.format(mode="HANG", extra=", timeout: 60 s")},
             run, exit=143, interrupt=(signal.SIGTERM, 0.1, _fmu_worker_sleeping),
             stderr=["terminated|interrupted"], finding=5, timeout=30),
    ]


# ------------------------------------------------------------------ round 3 (issue 22)
def _script(name: str, text: str):
    def make(work: Path, fmus=None) -> None:
        (work / name).write_text(text)
        os.chmod(work / name, 0o755)
    return make


def _nothing_in(name: str):
    def check(work: Path, proc) -> None:
        left = list((work / name).iterdir())
        assert not left, f"left in {name}: {left}"
    return check


def _fifo(work: Path, fmus=None) -> None:
    os.mkfifo(work / "fifo.csv")


def _readonly(name: str):
    def make(work: Path, fmus=None) -> None:
        (work / name).write_text("keep\n")
        os.chmod(work / name, 0o444)
    return make


def _unchanged(name: str):
    def check(work: Path, proc) -> None:
        assert (work / name).read_text() == "keep\n", f"{name} was replaced"
    return check


SCENARIOS = HERE.parent.parent / "scenarios"


def _complete_rows(work: Path) -> None:
    header = (work / "o.csv").read_text().splitlines()[0].split(",")
    rows = _rows(work / "o.csv")
    assert rows and all(len(r) == len(header) for r in rows), "the rows so far were not written"


NODE_STEP = GOOD.replace("body: {type: mass,", "body: {type: mass, step: STEP,")
CC_NOOP = "#!/bin/sh\nexit 0\n"                                  # "succeeds", writes nothing
CC_GARBAGE = '#!/bin/sh\nwhile [ $# -gt 0 ]; do [ "$1" = -o ] && echo junk > "$2"; shift; done\nexit 0\n'


SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="S"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
 <ssd:System name="sys">
  <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
   <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
  <ssd:Elements>
   <ssd:Component name="f" source="resources/failing.fmu">
    <ssd:Connectors>
     <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
     <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
    </ssd:Connectors>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
     <ssv:ParameterSet version="1.0" name="p">
      <ssv:Parameters><ssv:Parameter name="t_fail"><ssv:Real value="{value}"{unit}/></ssv:Parameter></ssv:Parameters>
     </ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
   </ssd:Component>
  </ssd:Elements>
  <ssd:Connections><ssd:Connection startConnector="u" endElement="f" endConnector="u"/>
   <ssd:Connection startElement="f" startConnector="y" endConnector="y"/></ssd:Connections>
 </ssd:System>
 <ssd:Units><ssc:Unit name="{name}"><ssc:BaseUnit {base}/></ssc:Unit></ssd:Units>
</ssd:SystemStructureDescription>
"""
SSP_DIAGRAM = """\
experiment: {stop: 0.01 s, step: 1 ms}
nodes:
  src: {type: constant, parameters: {value: 1}}
  s: {ssp: s.ssp}
connections: [src.y -> s.u]
record: [s.y]
"""


def _ssp(value: str, unit: str | None, name: str = "tick", base: str = 's="1" factor="0.001"'):
    """s.ssp: the failing FMU (t_fail bound to `value` `unit`) and one unit definition."""
    def make(work: Path, fmus: dict) -> None:
        text = SSD.format(value=value, unit=f' unit="{unit}"' if unit else "", name=name, base=base)
        with zipfile.ZipFile(work / "s.ssp", "w") as zf:
            zf.writestr("SystemStructure.ssd", text)
            zf.write(fmus["ERROR"], "resources/failing.fmu")
    return make


def ssp_cases() -> list[Case]:
    d = {"d.yaml": SSP_DIAGRAM}
    run = ["run", "@D@", "--quiet", "--json", "--out", "@W@/o.csv"]
    return [
        Case("ssp_unit_factor_nan", d, prepare=_ssp("5", "tick", base='s="1" factor="NaN"'),
             stderr=[r"s\.ssp\[SystemStructure\.ssd\]:\d+:\d+: error: unit 'tick': factor must be a finite, non-zero"],
             finding=22),
        Case("ssp_unit_factor_zero", d, prepare=_ssp("5", "tick", base='s="1" factor="0"'),
             stderr=["unit 'tick': factor must be a finite, non-zero number, got '0'"], finding=22),
        Case("ssp_unit_newton_as_kilogram", d, prepare=_ssp("5", "ms", name="N", base='kg="1"'),
             stderr=["unit 'N': defined as kg, but N measures"], finding=22),
        Case("ssp_unit_contradicts_its_name", d, prepare=_ssp("5", "ms", name="ms", base='s="1"'),
             stderr=["unit 'ms': defined with factor 1, but 1 ms is 0.001 s"], finding=22),
        Case("ssp_unit_exponent_not_whole", d, prepare=_ssp("5", "tick", base='s="1.5"'),
             stderr=[r"s\.ssp\[SystemStructure\.ssd\]:\d+:\d+: error: not valid against the SSP 1\.0 schema.*'1\.5'"],
             finding=22),
        Case("ssp_parameter_nan_at_load", d, prepare=_ssp("NaN", "s"),
             stderr=["parameter 't_fail': expected a finite number, got 'NaN'"], finding=22),
        Case("ssp_parameter_inf_at_load", d, run, prepare=_ssp("INF", None),
             stderr=["parameter 't_fail': expected a finite number"], finding=22),
        # a correct run: t_fail = 5 tick is 5 ms by the SSP's own definition (5 s if it were ignored)
        Case("ssp_own_unit_definition_used", d, run, exit=1, prepare=_ssp("5", "tick"),
             stderr=["fmi2DoStep failed at t = 0.005 s"], finding=22, check=_kept_rows_to(0.005, 6)),
    ]


def round3_cases() -> list[Case]:
    run = ["run", "@D@", "--quiet"]
    fmu = {"d.yaml": FMU_DIAGRAM.format(mode="ERROR", extra="")}
    cases = [
        Case("env_fmu_max_bytes_text", fmu, run, env={"CRAWLERFEED_FMU_MAX_BYTES": "abc"},
             stderr=["CRAWLERFEED_FMU_MAX_BYTES='abc': expected a whole number"], finding=22),
        Case("env_fmu_max_bytes_negative", fmu, ["check", "@D@"], env={"CRAWLERFEED_FMU_MAX_BYTES": "-1"},
             stderr=["CRAWLERFEED_FMU_MAX_BYTES='-1'"], finding=22),
        Case("env_isolate_fmus_unknown", fmu, run, env={"CRAWLERFEED_ISOLATE_FMUS": "maybe"},
             stderr=["CRAWLERFEED_ISOLATE_FMUS='maybe': expected on or off or auto"], finding=22),
        Case("env_step_helper_unknown", fmu, run + ["--no-isolate-fmus"], env={"CRAWLERFEED_FMU_STEP_HELPER": "fast"},
             stderr=["CRAWLERFEED_FMU_STEP_HELPER='fast': expected on or off"], finding=22),
        Case("sweep_scheduler_not_an_address", {"d.yaml": GOOD},
             ["sweep", "@D@", "--vary", "body.m=1,2", "--scheduler", "foo", "--out", "@W@/s.csv", "--quiet"],
             stderr=["--scheduler 'foo': expected a Dask scheduler address"], timeout=30, finding=22),
        Case("sweep_scheduler_bad_port", {"d.yaml": GOOD},
             ["sweep", "@D@", "--vary", "body.m=1,2", "--scheduler", "tcp://localhost:99999", "--out", "@W@/s.csv"],
             stderr=["--scheduler"], timeout=30, finding=22),
        Case("node_step_1e308_s", {"d.yaml": NODE_STEP.replace("STEP", "1e308 s")}, at="d.yaml:4",
             stderr=["step 1e\\+308 s is longer than the run"], finding=22),
        Case("node_step_longer_than_run_check", {"d.yaml": NODE_STEP.replace("STEP", "20 ms")}, at="d.yaml:4",
             stderr=["longer than the run"], finding=22),
        Case("node_step_longer_than_run_run", {"d.yaml": NODE_STEP.replace("STEP", "20 ms")}, run, at="d.yaml:4",
             stderr=["longer than the run"], timeout=30, finding=22),
        Case("node_step_huge_multiple", {"d.yaml": NODE_STEP.replace("STEP", "100000000000000000000")}, at="d.yaml:4",
             stderr=["longer than the run"], finding=22),
        Case("node_step_not_a_whole_period", {"d.yaml": NODE_STEP.replace("STEP", "3 ms")}, at="d.yaml:4",
             stderr=["not a whole number of the nodes' common period"], finding=22),
        Case("node_step_inf", {"d.yaml": NODE_STEP.replace("STEP", ".inf")}, at="d.yaml:4",
             stderr=["step must be a positive, finite time"], finding=22),
        Case("fmu_timeout_1e308_s", {"d.yaml": FMU_DIAGRAM.format(mode="ERROR", extra=", timeout: 1e308 s")}, run,
             stderr=["timeout must be a positive number of seconds up to"], finding=22),
        Case("critical_speed_tol_nan", {"d.yaml": GOOD}, ["critical-speed", "@D@", "--tol", "nan"],
             stderr=["--tol nan: expected a positive, finite speed"], finding=22),
        Case("critical_speed_lo_inf", {"d.yaml": GOOD}, ["critical-speed", "@D@", "--lo", "inf"],
             stderr=["--lo inf"], finding=22),
        Case("cc_wrapper_writes_nothing_export", {}, ["export-fmu", "gain", "-o", "@W@/g.fmu"],
             prepare=_script("cc", CC_NOOP), env={"CC": "@W@/cc"}, stderr=["exited 0 but wrote no"], finding=22,
             check=lambda w, p: not (w / "g.fmu").exists() or (_ for _ in ()).throw(AssertionError("g.fmu written"))),
        Case("cc_wrapper_writes_junk_engine", {"d.yaml": GOOD}, run + ["--engine", "compiled"],
             prepare=_script("cc", CC_GARBAGE), env={"CC": "@W@/cc"}, stderr=["is not an object file"], finding=22),
        Case("cc_wrapper_bad_interpreter", {"d.yaml": GOOD}, run + ["--engine", "compiled"],
             prepare=_script("cc", "#!/nonexistent/sh\n"), env={"CC": "@W@/cc"}, stderr=["cannot be run"],
             finding=22),
        Case("compiled_engine_cache_off_leaves_nothing", {"d.yaml": GOOD}, run + ["--engine", "compiled"], exit=0,
             env={"CRAWLERFEED_CC_CACHE": "off"}, check=_nothing_in("tmp"), finding=22),
        Case("compiled_engine_failure_leaves_nothing", {"d.yaml": GOOD}, run + ["--engine", "compiled"],
             env={"CRAWLERFEED_CC_CACHE": "off", "CC": "@W@/cc"}, prepare=_script("cc", "#!/bin/sh\nexit 1\n"),
             stderr=["compiling C sources with .*cc failed", r"exit status 1, no message"], finding=22),
        # a cache folder others can write: test_cc_cache's test_cache_not_private_is_not_used
        Case("table_fifo", {"d.yaml": GOOD.replace("force: {type: constant, parameters: {value: 2}}",
                                                   "force: {type: table, parameters: {path: @W@/fifo.csv}}")},
             prepare=_fifo, stderr=["not a regular file"], timeout=30, at="d.yaml:3", finding=22),
        Case("extends_fifo", {"d.yaml": "extends: fifo.yaml\n"}, prepare=lambda w, f=None: os.mkfifo(w / "fifo.yaml"),
             stderr=["not a regular file"], timeout=30, finding=22),
    ]
    stiff = ["run", str(SCENARIOS / "single_drive.yaml"), "--reference", "--set", "motorA.K_pp=1e9", "--quiet"]
    cases += [
        # 1 s of wall time (was 2 s, the same proof at twice the cost): the stiff loop's solver
        # is then at t ~ 2.5 ms of 6 s (steps of ~2 us), past the rows at 0, 1 and 2 ms that
        # _complete_rows asks for; the limit striking before any row is
        # test_reference_wall_limit's
        Case("reference_stiff_loop_wall_limit", {}, stiff + ["--max-wall", "1", "--json", "--out", "@W@/o.csv"],
             exit=1, stderr=["stopped at the wall-time limit of 1 s, at t = "], timeout=90, finding=22,
             check=lambda w, p: (_strict_json(w, p), _complete_rows(w))),
        Case("reference_max_wall_nan", {"d.yaml": GOOD}, run + ["--reference", "--max-wall", "nan"],
             stderr=["--max-wall"], finding=22),
        Case("reference_rtol_nan", {"d.yaml": GOOD}, run + ["--reference", "--rtol", "nan"],
             stderr=["--rtol nan: expected a tolerance"], finding=22),
    ]
    split = SCENARIOS / "single_drive_split_table.yaml"
    swapped = (f"extends: {split}\nbonds:\n"
               "  nut: {effort: table.v_table -> screw.v_table, flow: screw.F_nut -> table.F_nut}\n"
               "  friction: {effort: friction.F -> table.F_friction, flow: table.v_table -> friction.v}\n")
    header = "point,key,body.m [kg],body.x:final [m],body.v:final [m/s],status,message,study\n"
    cases += [
        Case("bond_effort_and_flow_swapped", {"d.yaml": swapped}, at="d.yaml:3", max_errors=1,
             stderr=["bond 'nut': effort and flow are swapped"], stderr_not=["bond 'friction'"], finding=22),
        Case("check_stability_at_nan", {"d.yaml": GOOD}, ["check", "@D@", "--stability", "--at", "nan"],
             stderr=["--at nan: expected a time within the run"], finding=22),
        Case("check_stability_at_after_the_run", {"d.yaml": GOOD}, ["check", "@D@", "--stability", "--at", "5"],
             stderr=["--at 5: expected a time within the run"], finding=22),
        Case("sweep_table_cut_mid_row", {"d.yaml": GOOD, "t.csv": header + "0,361b1854a01cb771,1.0,0.0001,0.02,ok,,948f"},
             ["sweep", "@D@", "--vary", "body.m=1,2", "--out", "@W@/t.csv", "--quiet", "--jobs", "1"],
             stderr=[r"t\.csv:2: the table is truncated: it ends in the middle of row 1"], stderr_not=["another study"],
             finding=22),
        Case("sweep_table_cut_in_header", {"d.yaml": GOOD, "t.csv": header[:30]},
             ["sweep", "@D@", "--vary", "body.m=1,2", "--out", "@W@/t.csv", "--quiet", "--jobs", "1"],
             stderr=[r"t\.csv:1: the table is truncated"], finding=22),
    ]
    for fmt in ("csv", "npz", "mat"):
        cases += [
            Case(f"out_{fmt}_onto_a_folder", {"d.yaml": GOOD}, run + ["--out", f"@W@/r.{fmt}"], prepare=_mkdir(f"r.{fmt}"),
                 stderr=[f"--out <case>/r.{fmt}: is a folder"], finding=22),
            Case(f"out_{fmt}_onto_a_read_only_file", {"d.yaml": GOOD}, run + ["--out", f"@W@/r.{fmt}"],
                 prepare=_readonly(f"r.{fmt}"), stderr=[f"--out <case>/r.{fmt}: the file is read-only"], finding=22,
                 check=lambda w, p, fmt=fmt: _unchanged(f"r.{fmt}")(w, p)),
        ]
    return cases


def generated_cases() -> list[Case]:
    return (encoding_cases() + size_cases() + cli_cases() + numeric_cases() + fmu_archive_cases()
            + fmu_binary_cases() + interrupt_cases() + round3_cases() + ssp_cases())
