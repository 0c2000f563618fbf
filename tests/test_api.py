"""The public Python API (crawlerfeed.api through `import crawlerfeed as cf`): a spec is a
frozen value changed by returning new ones, names are checked with the nearest valid ones,
results go to numpy, pandas and figures, and the example script runs."""

from __future__ import annotations

import doctest
from pathlib import Path

import numpy as np
import pytest

import crawlerfeed as cf
from crawlerfeed.errors import DiagramError, UserError

ROOT = Path(__file__).resolve().parent.parent
DUAL = ROOT / "scenarios" / "dual_drive.yaml"
SINGLE = ROOT / "scenarios" / "single_drive.yaml"


@pytest.fixture(scope="module")
def dual():
    return cf.load(DUAL)


def test_with_parameters_returns_a_new_spec_and_leaves_the_old_one(dual):
    slow = cf.with_parameters(dual, {"command.speed": "2 mm/s", "friction.sigma0": 1e7})
    assert slow is not dual
    assert dual.components["command"].parameters["speed"].value == pytest.approx(5e-3)
    assert slow.components["command"].parameters["speed"].value == pytest.approx(2e-3)
    assert cf.parameters(slow)["friction.sigma0"] == (1e7, "N/m")
    named = cf.with_parameters(dual, command__speed="2 mm/s")
    assert named.components["command"].parameters["speed"].value == pytest.approx(2e-3)


def test_with_parameters_runs_like_a_reload(dual):
    """Changing a parameter on the loaded spec gives the run a reload with the override gives,
    to the last bit (the same SI values reach the same blocks)."""
    changed = cf.with_parameters(dual, {"command.speed": "1.5 mm/s"})
    reloaded = cf.load(DUAL, {"command.speed": "1.5 mm/s"})
    a = cf.simulate(changed, stop=0.05, record=["screw.v_table"])
    b = cf.simulate(reloaded, stop=0.05, record=["screw.v_table"])
    assert np.array_equal(a["screw.v_table"], b["screw.v_table"])


def test_with_parameters_errors_name_the_nearest(dual):
    with pytest.raises(DiagramError) as exc:
        cf.with_parameters(dual, {"frction.sigma0": 3, "friction.sigma9": 3, "friction.sigma0": "3 m"})
    text = str(exc.value)
    assert "no node 'frction'; did you mean 'friction'" in text
    assert "no parameter 'sigma9'" in text and "'sigma0'" in text
    assert "'3 m' has dimension [length], expected 'N/m'" in text
    assert len(exc.value.problems) == 3  # every problem at once


def test_ports_follow_a_changed_parameter_and_the_wiring_is_checked(dual):
    with pytest.raises(DiagramError, match="relative.in2 -> |no port 'in2'"):
        cf.with_parameters(dual, {"relative.signs": "+"})
    with pytest.raises(DiagramError, match=r"input relative.in3 \[any unit\] is not connected"):
        cf.with_parameters(dual, {"relative.signs": "+-+"})
    flipped = cf.with_parameters(dual, {"relative.signs": "-+"})
    res = cf.simulate(flipped, stop=0.01, record=["screw.v_table", "crawler.v_rail", "relative.out"])
    assert np.allclose(res["relative.out"], res["crawler.v_rail"] - res["screw.v_table"], rtol=0, atol=1e-15)


def test_with_record_wrong_name_is_located_with_the_nearest(dual):
    with pytest.raises(UserError) as exc:
        cf.with_record(dual, ["screw.v_tabel"])
    assert "node 'screw' has no port 'v_tabel'; did you mean 'v_table'" in str(exc.value)
    assert "is not in list" not in str(exc.value)
    with pytest.raises(UserError, match="no node 'scrw'; did you mean 'screw'"):
        cf.simulate(dual, stop=0.01, record=["scrw.v_table"])


def test_simulate_numpy_pandas_and_units(dual):
    res = cf.simulate(dual, stop="20 ms", record=["screw.v_table", "relative.out", "friction.F"])
    assert res.units["relative.out"] == "m/s"  # a sum of velocities is a velocity
    t, values = cf.to_numpy(res)
    assert values.shape == (len(t), 3) and t[-1] == pytest.approx(0.02)
    # relative.out = v_table - v_rail: recompute it from a second run that records the rail
    both = cf.simulate(dual, stop=0.02, record=["screw.v_table", "crawler.v_rail", "relative.out"])
    assert np.allclose(both["relative.out"], both["screw.v_table"] - both["crawler.v_rail"], rtol=0, atol=1e-15)
    pd = pytest.importorskip("pandas")
    df = cf.to_dataframe(res)
    assert isinstance(df, pd.DataFrame) and list(df.columns) == res.names
    assert df.index.name == "time" and df.attrs["units"]["friction.F"] == "N"
    assert np.array_equal(df["friction.F"].to_numpy(), res["friction.F"])


def test_reference_takes_tolerances():
    spec = cf.load(SINGLE)
    res = cf.simulate_reference(spec, stop=0.01, rtol=1e-6, atol=1e-10, record=["screw.v_table"])
    assert res.meta["rtol"] == 1e-6 and res.meta["atol"] == 1e-10
    fine = cf.simulate_reference(spec, stop=0.01, record=["screw.v_table"])
    # looser tolerances move the answer, but by far less than the velocity itself
    gap = np.max(np.abs(res["screw.v_table"] - fine["screw.v_table"]))
    assert gap < 1e-3 * np.max(np.abs(fine["screw.v_table"]))


def test_plot_returns_a_figure_or_writes_a_file(dual, tmp_path):
    res = cf.simulate(dual, stop=0.02, record=["screw.v_table", "screw.x_table"])
    fig = cf.plot(res, spec=dual)
    labels = [ax.get_ylabel() for ax in fig.axes]
    # quantity from the port's description; the prefix chosen for the values (here, 20 ms from rest)
    v = max(abs(res["screw.v_table"]))
    prefix = "µ" if 1e-6 <= v < 1e-3 else "n"
    assert f"table velocity [{prefix}m/s]" in labels and "table position [nm]" in labels, labels
    assert fig.texts[0].get_text().startswith("Crawler guide rail dual drive")  # the suptitle
    out = cf.plot(res, ["screw.v_table"], tmp_path / "v.svg", window=(0.01, 0.02))
    assert out.exists() and out.read_text().startswith("<?xml")
    with pytest.raises(UserError, match="did you mean 'screw.v_table'"):
        cf.plot(res, ["screw.v_tabel"])
    with pytest.raises(UserError, match="cannot draw a '.xyz' figure"):
        cf.plot(res, path=tmp_path / "v.xyz")


def test_docstring_examples():
    import crawlerfeed.api
    import crawlerfeed.units
    import crawlerfeed.yamlsource

    for module in (crawlerfeed.units, crawlerfeed.api, crawlerfeed.yamlsource):
        failed, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert failed == 0, module.__name__
    assert doctest.testmod(crawlerfeed.units)[1] >= 4


def test_example_script_runs(tmp_path, monkeypatch, capsys):
    """`python examples/api_tour.py DIR` exits with main(DIR): main is run here, in this process
    (a separate interpreter proved nothing more and cost its start and imports, ~1 s)."""
    import runpy

    monkeypatch.chdir(tmp_path)
    script = runpy.run_path(str(ROOT / "examples" / "api_tour.py"), run_name="api_tour")
    assert script["main"](tmp_path) == 0
    out = capsys.readouterr().out
    lines = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.startswith(("single", "dual"))}
    # at 2 mm/s the single drive creeps and the dual drive does not (the paper's claim)
    assert lines["single_drive"][-1] == "True" and lines["dual_drive"][-1] == "False"
    assert (tmp_path / "api_tour.png").stat().st_size > 10_000


def test_user_guide_python_api_runs(tmp_path, monkeypatch):
    """The user guide's Python API block, as written (scenario paths made absolute)."""
    text = (ROOT / "docs" / "guide.md").read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    code = section[section.index("```python") + len("```python"):section.index("```", section.index("```python") + 9)]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code.replace('"scenarios/', f'"{ROOT}/scenarios/'), "README.md", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "v.png").exists()
    assert namespace["df"].shape[1] == 2 and namespace["values"].shape[1] == 2


def test_with_record_adds_to_the_record_or_replaces_it(dual):
    more = cf.with_record(dual, ["relative.out"])
    assert more.record == (*dual.record, "relative.out")
    assert cf.with_record(more, ["relative.out"]).record == more.record  # no signal twice
    assert cf.with_record(dual, "relative.out").record == more.record  # one name alone
    assert cf.with_record(dual, ["relative.out", "screw.v_table"], replace=True).record == ("relative.out", "screw.v_table")


def test_readme_example_runs(tmp_path, monkeypatch):
    """The README's one example, as written (scenario paths made absolute)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## One example"):]
    code = section[section.index("```python") + len("```python"):section.index("```", section.index("```python") + 9)]
    monkeypatch.chdir(tmp_path)
    exec(compile(code.replace('"scenarios/', f'"{ROOT}/scenarios/'), "README.md", "exec"), {})  # noqa: S102
    assert (tmp_path / "v.png").stat().st_size > 10_000
    assert (tmp_path / "v.csv").read_text().startswith("time,screw.v_table [m/s],")
