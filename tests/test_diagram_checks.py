"""Every check before a run, triggered by a broken diagram: message and file:line:column."""

import textwrap

import pytest

from crawlerfeed.cli import main
from crawlerfeed.diagram import load_diagram
from crawlerfeed.errors import DiagramError

GOOD = """\
experiment: {stop: 1 s, step: 1 ms}
nodes:
  force: {type: step, parameters: {t_step: 0.1 s, after: 2}}
  body: {type: mass, parameters: {m: 3 kg}}
connections:
  - force.y -> body.F
record: [body.x]
"""


def problems(tmp_path, text):
    path = tmp_path / "d.yaml"
    path.write_text(textwrap.dedent(text))
    with pytest.raises(DiagramError) as info:
        load_diagram(path)
    return [(loc.line if loc else None, msg) for loc, msg in info.value.problems], str(path)


def only(tmp_path, text):
    found, _ = problems(tmp_path, text)
    assert len(found) == 1, found
    return found[0]


def test_good_diagram_loads(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    d = load_diagram(path)
    assert d.order == ["force", "body"]


def test_unknown_block_type_names_nearest(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("type: mass", "type: masss"))
    assert line == 4 and "unknown block type 'masss'" in msg and "did you mean 'mass'" in msg


def test_unknown_port_names_nearest(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("force.y -> body.F", "force.y -> body.f"))
    assert line == 6 and "has no input 'f'" in msg and "'F'" in msg


def test_unknown_parameter_names_nearest(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("{m: 3 kg}", "{m: 3 kg, mas: 2 kg}"))
    assert line == 4 and "no parameter 'mas'" in msg and "did you mean" in msg


def test_missing_required_parameter(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("{m: 3 kg}", "{}"))
    assert line == 4 and "missing required parameter 'm'" in msg


def test_parameter_with_wrong_dimension(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("{m: 3 kg}", "{m: 3 m}"))
    assert line == 4 and "parameter 'm'" in msg and "[length]" in msg


def test_input_left_unconnected(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("  - force.y -> body.F\n", "  []\n").replace("connections:\n  []", "connections: []"))
    assert line == 4 and "input body.F [N] is not connected" in msg


def test_input_connected_twice(tmp_path):
    text = GOOD.replace("  - force.y -> body.F\n", "  - force.y -> body.F\n  - force.y -> body.F\n")
    line, msg = only(tmp_path, text)
    assert line == 7 and "connected twice" in msg and ":6:" in msg


def test_unit_mismatch_across_a_connection(tmp_path):
    text = GOOD.replace("  body: {type: mass, parameters: {m: 3 kg}}\n",
                        "  body: {type: mass, parameters: {m: 3 kg}}\n  other: {type: mass, parameters: {m: 1 kg}}\n")
    text = text.replace("  - force.y -> body.F\n", "  - force.y -> body.F\n  - body.v -> other.F\n")
    line, msg = only(tmp_path, text)
    assert line == 8 and "unit mismatch" in msg and "'m/s'" in msg and "'N'" in msg


def test_algebraic_loop_lists_its_ports(tmp_path):
    line, msg = only(tmp_path, """\
        experiment: {stop: 1 s, step: 1 ms}
        nodes:
          a: {type: gain, parameters: {k: 0.5}}
          b: {type: gain, parameters: {k: 0.5}}
        connections:
          - a.y -> b.u
          - b.y -> a.u
        """)
    assert "algebraic loop" in msg
    for port in ("a.u", "a.y", "b.u", "b.y"):
        assert port in msg
    assert line in (6, 7)


def test_non_positive_step(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("step: 1 ms", "step: 0 ms"))
    assert line == 1 and "step must be positive" in msg


def test_stop_before_start(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("{stop: 1 s,", "{start: 2 s, stop: 1 s,"))
    assert line == 1 and "must be after start" in msg


def test_invalid_yaml_names_line(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("record: [body.x]", "record: [body.x"))
    assert "invalid YAML" in msg and line is not None


def test_unknown_top_level_key(tmp_path):
    line, msg = only(tmp_path, GOOD.replace("record:", "recrod:"))
    assert line == 7 and "unknown key 'recrod'" in msg and "did you mean 'record'" in msg


def test_several_problems_reported_at_once(tmp_path):
    found, _ = problems(tmp_path, GOOD.replace("type: mass", "type: masss").replace("step: 1 ms", "step: -1 ms"))
    assert len(found) == 2


def test_cli_check_exit_codes_and_no_traceback(tmp_path, capsys):
    good = tmp_path / "good.yaml"
    good.write_text(GOOD)
    assert main(["check", str(good)]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.replace("type: mass", "type: masss"))
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:4:" in err and "Traceback" not in err
    assert main(["run", str(bad)]) == 2
    assert main(["check", str(tmp_path / "missing.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err
