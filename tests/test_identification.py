"""The identification's pieces that need no long run: residuals and the tie-break of the plan
(docs/plans/identification-2.md §2–3), the physical-parameter overrides against what the
parameter file derives, the dissipativity rule D1 against its closed form, the Monte Carlo
table from rows."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from crawlerfeed.diagram import load_diagram
from crawlerfeed.paper import axis_params as ap
from crawlerfeed.paper import identify as idf
from crawlerfeed.paper import uncertainty as unc


def test_residuals_follow_the_plan():
    creeping = {"creeping": True, "ripple": 1.5, "f_dominant": 2.0}
    flutter = {"creeping": True, "ripple": 0.3, "f_dominant": 290.0}
    smooth = {"creeping": False, "ripple": 5e-4, "f_dominant": 0.5}
    assert idf.creep_residual(creeping) == 0.0
    assert idf.creep_residual(flutter) == 1.0
    assert idf.creep_residual(smooth) == pytest.approx(1.0 + math.log10(0.05 / 5e-4))
    assert idf.smooth_residual(smooth) == 0.0
    assert idf.smooth_residual(creeping) == pytest.approx(1.0 + math.log10(1.5 / 0.05))
    assert idf.settle_residual(None, 2.0, 0.75) == (2.0, 0.0)
    assert idf.settle_residual(2.5, 2.0, 0.75)[0] == 0.0
    assert idf.settle_residual(3.5, 2.0, 0.75)[0] == pytest.approx(0.75 / 0.75)


def test_tie_break_is_zero_at_the_log_middle_and_small_at_the_bounds():
    b = idf.STAGES[1]["unknowns"]
    mid = {k: math.sqrt(lo * hi) for k, (lo, hi) in b.items()}
    assert idf.prior(mid, b) == pytest.approx(0.0, abs=1e-15)
    edge = {k: lo for k, (lo, hi) in b.items()}
    assert idf.prior(edge, b) == pytest.approx(0.01 * 0.25 * len(b))


def test_vd_rule_meets_its_definition():
    s1, s2, Fc, Fs, vs = 3e3, 200.0, 15.0, 35.0, 1.8e-3
    vd = ap.vd_rule(s1, s2, Fc, Fs, vs)
    v = np.linspace(1e-6, 10 * vs, 200001)
    e = np.exp(-(v / vs) ** 2)
    k = (Fs - Fc) * 2 * (v / vs) ** 2 * e / (Fc + (Fs - Fc) * e)
    assert np.max(s1 * np.exp(-(v / vd) ** 2) * k) == pytest.approx(s2, rel=1e-4)
    assert vd / vs == pytest.approx(0.413, abs=0.001)  # docs/identification.md D1


def test_overrides_rederive_the_belt_as_the_parameter_file_does():
    dual = str(idf.DUAL)
    b = ap.base(dual)
    o = ap.overrides(dual, {"zeta": b["zeta"], "c_n": b["c_n"]})
    assert o["crawler.c_cr"] == pytest.approx(float(load_diagram(dual).nodes["crawler"].block.p["c_cr"]), rel=1e-12)
    o = ap.overrides(dual, {"f_v": 4.0, "Fs_B": 40.0})
    assert o["motorA.K_vp"] == o["motorB.K_vp"] == pytest.approx(2 * math.pi * 4.0 * ap.J_TOT / ap.K_T)
    assert o["motorA.T_i"] == pytest.approx(0.05)
    assert o["crawler.Fs"] == 40.0 and "crawler.vd" in o and "friction.vd" not in o
    with pytest.raises(ValueError, match="unknown physical"):
        ap.overrides(dual, {"Fs": 1.0})


def test_sample_overrides_keep_the_identified_stiction_gap():
    single = str(idf.SINGLE)
    b = ap.base(single)
    theta = {"Fs_A": 60.0, "vs_A": 1.5e-3, "f_v": 3.0}
    o = unc.sample_overrides(single, theta, {"Fc_A": 12.0, "m_t": 25.0, "K_pp": 3.0})
    assert o["friction.Fc"] == 12.0
    assert o["friction.Fs"] == pytest.approx(12.0 + 60.0 - b["Fc_A"])
    assert o["screw.m_t"] == 25.0 and o["motorA.K_pp"] == 3.0


def test_mc_table_counts_fractions(tmp_path):
    p = tmp_path / "mc.csv"
    with open(p, "w", newline="") as f:
        w = csv.DictWriter(f, unc.MC_FIELDS, extrasaction="ignore")
        w.writeheader()
        for i, (vs, vd, fd, r) in enumerate([(2.5, 1.2, 1.0, "True"), (2.4, 2.6, 290.0, "False")]):
            w.writerow({"sample": i, "vcr_single_mm_s": vs, "vcr_dual_mm_s": vd, "f_single_hz": 1.0,
                        "f_dual_hz": fd, "R3": r, "R4": r, "R5": r, "R6": r})
    t = unc.mc_table(str(p))
    assert "(2 samples" in t
    assert "| dual below single | 50.0 % |" in t
    assert "| dual V_cr by stick–slip | 50.0 % |" in t


def test_monte_carlo_draws_every_tag_a_parameter_but_no_unknown():
    d0, d1 = unc.draw_sample(0, 17), unc.draw_sample(1, 17)
    unknowns = {k for st in idf.STAGES.values() for k in st["unknowns"]}
    assert set(d0) == set(unc.SAMPLED) - unknowns
    assert {"sigma0_A", "sigma0_B", "zeta"} <= set(d0)  # fixed before the fit, but tag A: drawn
    assert d0 != d1 and d0 == unc.draw_sample(0, 17)
    for k, v in d0.items():
        lo, hi = unc.SAMPLED[k]
        assert lo <= v <= hi


def test_reproduce_report_carries_the_stored_monte_carlo(tmp_path):
    from crawlerfeed.paper.report import render_markdown

    assert unc.stored_table(tmp_path / "none.csv") is None
    report = {"critical_speeds": {}, "results": [], "runs": [], "wall_s": 1.0, "jobs": 1,
              "monte_carlo": "| conclusion | holds in |"}
    assert "## Robustness to the lost Table 1" in render_markdown(report)
    assert "| conclusion | holds in |" in render_markdown(report)
    del report["monte_carlo"]
    assert "Robustness" not in render_markdown(report)


def test_readme_carries_the_stored_monte_carlo_table():
    # the front page's block is generated from the stored rows; it cannot drift from them
    from crawlerfeed.paper.report import readme_table

    root = Path(__file__).resolve().parents[1]   # the checkout (idf.ROOT is the install's)
    block = readme_table((root / "README.md").read_text(encoding="utf-8"), unc.README_BEGIN, unc.README_END)
    assert block == unc.mc_summary(str(root / unc.MC_CSV))
    assert "samples" in block and "| dual below single |" in block


def test_mc_summary_writes_between_the_markers(tmp_path):
    from crawlerfeed.paper.report import update_readme

    p = tmp_path / "mc.csv"
    with open(p, "w", newline="") as f:
        w = csv.DictWriter(f, unc.MC_FIELDS, extrasaction="ignore")
        w.writeheader()
        w.writerow({"sample": 0, "vcr_single_mm_s": 2.45, "vcr_dual_mm_s": 1.15, "f_single_hz": 3.9,
                    "f_dual_hz": 3.9, "R3": "True", "R4": "True", "R5": "False", "R6": "True", "note": ""})
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{unc.README_BEGIN}\nold\n{unc.README_END}\n\nafter\n")
    update_readme(readme, unc.mc_summary(str(p)), unc.README_BEGIN, unc.README_END)
    text = readme.read_text()
    assert "\nold\n" not in text and text.endswith("\nafter\n")
    assert "| all but R5 | 100.0 % |" in text and "| all of them | 0.0 % |" in text
    assert "(2.5 ± 0.1 in 100.0 %)" in text
