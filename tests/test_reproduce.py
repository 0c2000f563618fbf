"""reproduce on a reduced rig: figures and both reports written, runs judged with the metric."""

import json
from pathlib import Path

import numpy as np
import pytest

from crawlerfeed.paper.reproduce import discover, reproduce, select
from crawlerfeed.errors import UserError

RIG = Path(__file__).parent / "data" / "rig" / "paper"


@pytest.fixture(scope="module")
def full_rig(tmp_path_factory):
    """The whole reduced rig reproduced once (both drives bisected, 2 workers): its folder and
    what reproduce returned, for the tests of its files and of its critical speeds."""
    out = tmp_path_factory.mktemp("reproduction")
    # rig: single creeps below ~36 mm/s, dual (lower stiction) lower
    rep = reproduce(out, jobs=2, scenario_dir=RIG, signal="body.v",
                    brackets={"single": (0.01, 0.08), "dual": (0.005, 0.06)}, tol=2e-3)
    return out, rep


def test_reproduce_writes_figures_and_reports(full_rig):
    out, rep = full_rig
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["fig08.png", "fig10.png", "fig16.png", "fig20.png", "pair_fig10_fig16.png"]
    assert all((out / p).stat().st_size > 10_000 for p in pngs)
    # the time series of every figure beside it, a result table in SI
    from crawlerfeed.results import Result

    for p in pngs:
        csv = Result.read_csv(out / p.replace(".png", ".csv"))
        assert len(csv.names) in (2, 3) and csv.time[-1] >= 11.9
    fig10 = Result.read_csv(out / "fig10.csv")
    assert fig10["command.v_ref"][-1] == pytest.approx(0.06) and fig10["screw.v_table"][-1] == pytest.approx(0.06, rel=0.05)
    data = json.loads((out / "report.json").read_text())
    assert [r["id"] for r in data["results"]] == ["R1", "R2", "R3", "R4", "R5", "R6"]
    kinds = {r["id"]: r["kind"] for r in data["results"]}
    assert kinds["R1"] == kinds["R2"] == "fit (declared beforehand)"
    assert kinds["R5"] == "prediction (declared beforehand)"
    # the rig has no runs at the paper's speeds: its rows say "not computed" instead of a verdict
    r5 = next(r for r in data["results"] if r["id"] == "R5")
    assert r5["agrees"] is None and all(p["point"].startswith("not computed") for p in r5["points"])
    runs = {r["name"]: r for r in data["runs"]}
    assert runs["fig08_single_20"]["metrics"]["creeping"] is True  # stick-slip at 20 mm/s
    assert runs["fig10_single_60"]["metrics"]["creeping"] is False
    assert runs["fig20_dual_sine_50"]["metrics"]["fluct_rms"] > 0
    lo, hi = data["critical_speeds"]["single"]["bracket_mm_s"]
    # the rig is the stick-slip rig of test_critical_speed driven through x_ref: its Radau
    # reference creeps at 34 and slides at 39 mm/s (the last-half ripple of one 12 s run once
    # put V_cr at ~41.5 mm/s: a transient not yet decayed, which the envelope trend sees)
    assert 34 < lo < hi < 39 and hi - lo <= 2 + 1e-9
    lo_d, hi_d = data["critical_speeds"]["dual"]["bracket_mm_s"]
    assert hi_d < lo  # lower stiction gap, lower critical speed
    md = (out / "report.md").read_text()
    assert "| R1 |" in md and "fit (declared beforehand)" in md and "prediction" in md
    assert "-0.0 %" not in md
    assert not list(out.glob("*.part"))  # nothing half-written left behind
    assert rep["figures"] and rep["wall_s"] > 0


def test_only_selects_by_figure_or_name_and_rejects_unknown():
    scen = discover(RIG, signal="body.v")
    assert [s.name for s in select(scen, ["8", "fig16_dual_60"])] == ["fig08_single_20", "fig16_dual_60"]
    s20 = next(s for s in scen if s.figure == 20)
    assert s20.shape == "sine" and s20.period == pytest.approx(4.0) and s20.speed == pytest.approx(0.05)
    with pytest.raises(UserError, match="no scenario 99"):
        select(scen, ["99"])


def test_cli_reproduce_reduced_without_bisection(tmp_path, capsys):
    from crawlerfeed.cli import main

    # the rig records body.v, not screw.v_table: the CLI's default signal must be reported as
    # a user error, not a traceback
    rc = main(["reproduce", "--out", str(tmp_path), "--scenarios", str(RIG), "--only", "8",
               "--no-bisection", "--quiet", "--jobs", "1"])
    assert rc == 2 and "screw" in capsys.readouterr().err


@pytest.fixture(scope="module")
def two_figures(tmp_path_factory):
    """Figures 10 and 16 of the rig reproduced on 1 worker, writing a README's table, and on
    3 workers: (the README, the folder and result of the 1-worker run, the 3-worker result)."""
    from crawlerfeed.paper.report import BEGIN, END

    tmp_path = tmp_path_factory.mktemp("two-figures")
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n\n{BEGIN}\nold\n{END}\n\nafter\n")
    kw = dict(scenario_dir=RIG, signal="body.v", only=["10", "16"], tol=4e-3,
              brackets={"single": (0.01, 0.08), "dual": (0.005, 0.06)}, search={"sliding": False})
    one = reproduce(tmp_path / "1", jobs=1, readme=readme, **kw)
    three = reproduce(tmp_path / "3", jobs=3, **kw)
    return readme, tmp_path / "1", one, three


def test_readme_table_is_the_reports(two_figures):
    from crawlerfeed.paper.report import readme_table, render_readme_table

    readme, out, rep, _ = two_figures
    text = readme.read_text()
    assert text.startswith("# x\n\nbefore\n") and text.endswith("after\n") and "old" not in text
    report = json.loads((out / "report.json").read_text())
    assert readme_table(text) == render_readme_table(report) == render_readme_table(rep)
    v = report["critical_speeds"]["single"]["critical_speed_mm_s"]
    assert f"{v:.3f} mm/s" in readme_table(text)


def test_repository_results_page_carries_a_generated_table():
    from crawlerfeed.paper.report import readme_table

    table = readme_table((Path(__file__).resolve().parent.parent / "docs" / "results.md").read_text())
    for rid in ("R1", "R2", "R3", "R4", "R5", "R6"):
        assert f"| {rid} |" in table
    assert "V_cr single" in table and "V_cr dual" in table


def test_reproduce_and_critical_speed_give_the_same_v_cr(full_rig):
    # one truth: reproduce bisects with critical-speed's own evaluator and criterion (the
    # single drive's bisection of the whole rig: the same bracket, tolerance and workers)
    from crawlerfeed.paper.critical_speed import critical_speed

    _, rep = full_rig
    alone = critical_speed(str(RIG.parent / "single_drive.yaml"), 0.01, 0.08, 2e-3, signal="body.v", jobs=2)
    got = rep["critical_speeds"]["single"]
    assert got["critical_speed_mm_s"] == alone.critical_speed * 1e3
    assert got["bracket_mm_s"] == [alone.bracket[0] * 1e3, alone.bracket[1] * 1e3]


def test_readme_table_does_not_depend_on_the_worker_count(two_figures):
    # `reproduce --readme` on a machine with another core count must write the same table
    from crawlerfeed.paper.report import render_readme_table

    _, _, one, three = two_figures
    assert render_readme_table(one) == render_readme_table(three)
