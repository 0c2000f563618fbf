"""Answers remembered across processes by content (crawlerfeed/memo.py): the key follows
the value (not where it was written), a stored answer is returned without computing, and the
run's stability warning read back from the store is the one computed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from crawlerfeed import memo
from crawlerfeed.diagram.spec import Connection
from crawlerfeed.errors import Location

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_digest_follows_the_value_not_its_location():
    a = Connection("m", "y", "s", "u", Location("a.yaml", 3, 1))
    b = Connection("m", "y", "s", "u", Location("b.yaml", 9, 4))
    assert memo.digest([a, {"k": 1.0}]) == memo.digest([b, {"k": 1.0}])
    assert memo.digest([a, {"k": 1.0}]) != memo.digest([a, {"k": 1.0 + 1e-16 * 2}])  # one ulp apart
    assert memo.digest(np.arange(3.0)) != memo.digest(np.arange(3.0) + [0, 0, 1e-12])
    assert memo.digest(1) != memo.digest(1.0)


def test_store_answers_without_computing_and_keeps_no_failure(tmp_path, monkeypatch):
    monkeypatch.setenv("CRAWLERFEED_MEMO", str(tmp_path))
    calls = []
    store = memo.Store("probe", lambda: "v1")
    assert store.remembered("k", lambda: calls.append(1) or 2.5) == 2.5
    store.flush()
    again = memo.Store("probe", lambda: "v1")
    assert again.remembered("k", lambda: calls.append(1) or 0.0) == 2.5 and calls == [1]
    other = memo.Store("probe", lambda: "v2")  # another tag: another file, computed again
    assert other.remembered("k", lambda: 7) == 7
    other.forget()  # nothing left for the exit's flush (which would write outside tmp_path)


def test_run_warns_the_same_from_the_store(capsys, tmp_path, monkeypatch):
    from crawlerfeed.cli import main
    from crawlerfeed.coupling import report

    monkeypatch.setenv("CRAWLERFEED_MEMO", str(tmp_path))
    monkeypatch.setattr(report, "_VERDICTS", None)
    args = ["run", "--quiet", "--coupling", "plain", "--extrapolation", "1", "--step", "5e-4", "--stop", "0.02",
            str(SCENARIOS / "single_drive_split_table.yaml")]
    main(args)
    first = capsys.readouterr().err
    report._VERDICTS.flush()
    assert "predicted unstable" in first and list(tmp_path.glob("stability-*.json"))
    monkeypatch.setattr(report, "_VERDICTS", None)
    monkeypatch.setattr(report, "warn_if_unstable", lambda *a: "not computed again")
    main(args)
    assert capsys.readouterr().err == first


def test_derived_sets_from_the_store_equal_the_computed(tmp_path, monkeypatch):
    from crawlerfeed.diagram import load_spec, parameters

    path = SCENARIOS / "dual_drive.yaml"
    monkeypatch.setenv("CRAWLERFEED_MEMO", "off")
    monkeypatch.setattr(parameters, "_DERIVED", None)
    computed = load_spec(path).parameter_sets
    monkeypatch.setenv("CRAWLERFEED_MEMO", str(tmp_path))
    monkeypatch.setattr(parameters, "_DERIVED", None)
    assert load_spec(path).parameter_sets == computed  # computed and kept
    parameters._DERIVED.flush()
    assert list(tmp_path.glob("derived-*.json"))
    monkeypatch.setattr(parameters, "_DERIVED", None)
    assert load_spec(path).parameter_sets == computed  # read back: bit for bit
    assert parameters._DERIVED._table and not parameters._DERIVED._added  # nothing computed again


def test_a_run_to_another_stop_reads_the_same_verdict(capsys, tmp_path, monkeypatch):
    """The prediction is the start's one-step map: the stop, output interval and engine are no
    part of its key, so a run to another stop reads the verdict back (and warns alike)."""
    from crawlerfeed.cli import main
    from crawlerfeed.coupling import report

    monkeypatch.setenv("CRAWLERFEED_MEMO", str(tmp_path))
    monkeypatch.setattr(report, "_VERDICTS", None)
    args = ["run", "--quiet", "--coupling", "plain", "--extrapolation", "1", "--step", "5e-4",
            str(SCENARIOS / "single_drive_split_table.yaml")]
    main(args + ["--stop", "0.02"])
    first = capsys.readouterr().err
    report._VERDICTS.flush()
    monkeypatch.setattr(report, "_VERDICTS", None)
    monkeypatch.setattr(report, "warn_if_unstable", lambda *a: "not computed again")
    main(args + ["--stop", "0.03", "--output-interval", "1e-3"])
    assert "predicted unstable" in first and capsys.readouterr().err == first
    main(args + ["--stop", "0.02", "--step", "1e-3"])  # another step: another question
    assert "not computed again" in capsys.readouterr().err
