"""The FMU archive without any binary: describe_fmu (ports, types, units, feedthrough, what
is no port and why), parameter checks, extraction limits and the removal of extraction
folders on every way out of the process."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("fmpy")
from strict_fmus import FEEDTHROUGH, build  # noqa: E402

from crawlerfeed.fmus import fmu_archive  # noqa: E402
from crawlerfeed.fmus.build import fmi_headers_dir  # noqa: E402
from crawlerfeed.fmus.fmu_archive import Extraction, describe_fmu  # noqa: E402
from crawlerfeed.fmus.fmu_block import FMUBlock  # noqa: E402
from crawlerfeed.fmus.fmu_errors import FMUError, FMUFileError, FMUPlatformError  # noqa: E402
from crawlerfeed.fmus.fmu_params import parameter_values  # noqa: E402
from crawlerfeed.fmus.fmu_ports import from_fmu, to_fmu  # noqa: E402

UNITS_MD = '''<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="units" instantiationToken="{{u}}">
  <CoSimulation modelIdentifier="units"/>
  <UnitDefinitions>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>
    <Unit name="kmph_"><BaseUnit m="1" s="-1" factor="0.2777777777777778"/></Unit>
    <Unit name="degF"><BaseUnit K="1" factor="0.5555555555555556" offset="255.3722222222222"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="a" valueReference="1" causality="output" variability="continuous" unit="m/s2"/>
    <Float64 name="x" valueReference="2" causality="input" variability="continuous" start="5" unit="mm"/>
    <Float64 name="v" valueReference="3" causality="output" variability="continuous" unit="kmph_"/>
    <Float64 name="T" valueReference="4" causality="output" variability="continuous" unit="degF"/>
    <Float64 name="w" valueReference="5" causality="output" variability="continuous" unit="wibble"/>
    <Float64 name="g" valueReference="6" causality="parameter" variability="fixed" start="9.81" unit="m/s2"/>
    <Float64 name="q" valueReference="7" causality="parameter" variability="fixed" start="1" unit="wibble"/>
    {extra}
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="2"/><Output valueReference="3" dependencies=""/>
    <Output valueReference="4"/><Output valueReference="5" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
'''


def _archive(path: Path, md: str, members=()) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", md)
        for name, data in members:
            zf.writestr(name, data)
    return path


def test_describe_fmu_reads_ports_types_and_feedthrough_without_a_binary(tmp_path):
    d = describe_fmu(_archive(tmp_path / "f.fmu", FEEDTHROUGH))
    assert d.major == 3 and set(d.interfaces) == {"co_simulation", "model_exchange"}
    ins = {p.name: (p.fmi_type, p.discrete) for p in d.inputs}
    assert ins == {"u": ("Float64", False), "d_in": ("Float64", True), "f_in": ("Float32", False),
                   "i_in": ("Int32", True), "e_in": ("Enumeration", True), "b_in": ("Boolean", True)}
    feed = {v.name: v.depends_on for v in d.ports["outputs"]}
    assert feed == {"y": ("u",), "d_out": ("d_in",), "f_out": ("f_in",), "i_out": ("i_in",), "e_out": ("e_in",),
                    "b_out": ("b_in",)}
    assert set(d.not_ports) == {"s_in", "label_out"} and "String variable" in d.not_ports["s_in"]
    assert set(d.parameters) == {"k", "label"}
    with pytest.raises(FMUPlatformError, match=r"no binary for this platform \(binaries/x86_64-linux/feedthrough\.so\)"):
        d.binary("co_simulation")


def test_units_come_from_the_base_unit_when_pint_cannot_read_them(tmp_path):
    d = describe_fmu(_archive(tmp_path / "u.fmu", UNITS_MD.format(extra="")))
    ports = {p.name: p for p in d.inputs + d.outputs}
    assert ports["a"].variable.unit == "m**1 * s**-2" and ports["a"].scale == 1.0  # 'm/s2': its BaseUnit
    # mm is known to pint and agrees with its BaseUnit: kept, values as given
    assert ports["x"].variable.unit == "mm" and ports["x"].scale == 1.0
    # kmph_ is not pint's: the port is declared in SI and converted at the edge
    assert ports["v"].variable.unit == "m**1 * s**-1" and from_fmu(ports["v"], 36.0) == pytest.approx(10.0)
    assert to_fmu(ports["v"], 10.0, "n", 0.0) == pytest.approx(36.0)
    # an offset unit or an unknown one without BaseUnit: a generic port, and a note that says so
    assert ports["T"].variable.unit is None and ports["w"].variable.unit is None
    assert any("'degF' of 'T' has an offset" in n for n in d.notes)
    assert any("unit 'wibble' of 'w' is not known to pint and the FMU gives no BaseUnit" in n for n in d.notes)
    # parameters: a quantity is converted through the BaseUnit; the message for an unknown
    # unit says what is true (the unit exists, it cannot be converted), not "no unit"
    assert parameter_values({"g": "981 cm/s^2"}, d, "n")["g"] == pytest.approx(9.81)
    with pytest.raises(FMUError, match=r"parameter 'q' is in 'wibble', a unit that cannot be converted to "
                       r"\(unit 'wibble' of 'q' is not known to pint.*give a plain number in 'wibble'"):
        parameter_values({"q": "2 m"}, d, "n")
    assert parameter_values({"q": 2}, d, "n") == {"q": 2.0}


def test_dae_mode_is_refused_before_anything_is_extracted(tmp_path):
    manifest = ('<fmiLayeredStandardManifest xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest" '
                'fmi-ls:fmi-ls-name="fmi-ls-dae"><EnableDAE valueReference="8"/></fmiLayeredStandardManifest>')
    extra = '<Boolean name="dae" valueReference="8" causality="structuralParameter" variability="tunable" start="false"/>'
    path = _archive(tmp_path / "dae.fmu", UNITS_MD.format(extra=extra), [(fmu_archive.DAE_MANIFEST, manifest)])
    d = describe_fmu(path)
    assert d.dae_vr == 8 and parameter_values({"dae": False}, d, "n") == {"dae": False}
    with pytest.raises(FMUError, match=r"parameter 'dae' = true switches the FMU to DAE mode"):
        FMUBlock("n", path, {"dae": True})


@pytest.mark.parametrize("limit, value, words", [
    ("MAX_ENTRIES", 2, r"the archive has 3 entries, more than the limit of 2"),
    ("MAX_TOTAL_BYTES", 1000, r"unpacks to 0\.0 MiB, more than the limit of 0 MiB"),
    ("MAX_DESCRIPTION_BYTES", 100, r"modelDescription\.xml is larger than 0 MiB"),
])
def test_archive_limits_are_checked_before_extraction(tmp_path, monkeypatch, limit, value, words):
    path = _archive(tmp_path / "u.fmu", UNITS_MD.format(extra=""), [("resources/big.bin", b"\0" * 4000),
                                                                    ("documentation/x.txt", b"x")])
    monkeypatch.setattr(fmu_archive, limit, value)
    with pytest.raises(FMUFileError, match=words):
        describe_fmu(path)


def test_extraction_enforces_the_byte_limit_while_writing_and_leaves_nothing(tmp_path):
    path = _archive(tmp_path / "u.fmu", UNITS_MD.format(extra=""), [("resources/big.bin", b"\0" * 300_000)])
    before = set(os.listdir(fmu_archive.tempfile.gettempdir()))
    with pytest.raises(FMUFileError, match=r"extraction stopped: more than 0 MiB unpacked"):
        Extraction(path, "n", limit=100_000)
    # this process's extractions only (the folder names carry the pid): other processes, an
    # xdist worker beside this one among them, may extract a node 'n' meanwhile
    ours = f"crawlerfeed-fmu-n-p{os.getpid()}-"
    after = {n for n in os.listdir(fmu_archive.tempfile.gettempdir()) if n.startswith(ours)}
    assert after <= before
    ext = Extraction(path, "n")
    assert Path(ext.file("resources/big.bin")).stat().st_size == 300_000
    fmu_archive.remove_all_extractions()
    assert not Path(ext.folder).exists()


@pytest.fixture(scope="module")
def ball(tmp_path_factory):
    return build("ball", tmp_path_factory.mktemp("ball"), fmi_headers_dir())


@pytest.mark.parametrize("how", ["run", "check", "os._exit"])
def test_no_extraction_folder_is_left_on_any_way_out(ball, tmp_path, how):
    (tmp_path / "d.yaml").write_text(f"experiment: {{stop: 0.1 s, step: 10 ms}}\nnodes:\n  b: {{fmu: {ball}}}\n")
    env = dict(os.environ, TMPDIR=str(tmp_path))
    if how == "os._exit":  # the console script's exit past unsafe binaries (cli.entry_point)
        code = ("import sys; from crawlerfeed.fmus import fmu_block; fmu_block._EXIT_HAZARDS.add('x'); "
                "sys.argv = ['crawlerfeed', 'check', 'd.yaml']; from crawlerfeed.cli import entry_point; "
                "from crawlerfeed.fmus.fmu_block import FMUBlock; keep = FMUBlock('b', sys.argv and "
                f"{str(ball)!r}); entry_point()")
        cmd = [sys.executable, "-c", code]
    else:
        cmd = [sys.executable, "-m", "crawlerfeed.cli", how, "d.yaml"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith("crawlerfeed-fmu-")]
