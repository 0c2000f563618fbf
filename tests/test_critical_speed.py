"""Bisection for the critical creeping speed: on a synthetic function with a known threshold,
and on a small stick-slip rig (mass + LuGre + spring) cross-checked by the stiff reference."""

import json
import math
import os
from pathlib import Path

import pytest

from crawlerfeed.cli import main
from crawlerfeed.paper.critical_speed import PROBES, bisect, critical_speed, planned_runs
from crawlerfeed.errors import UserError

RIG = str(Path(__file__).parent / "data" / "stick_slip.yaml")


def _synthetic(v_cr):
    calls = []

    def evaluate(speeds):
        calls.append(list(speeds))
        return [{"speed": s, "ripple": 1.0 if s < v_cr else 0.0, "creeping": s < v_cr} for s in speeds]

    return evaluate, calls


@pytest.mark.parametrize("per_round", [1, 2, 3])
def test_bisection_brackets_a_known_threshold(per_round):
    v_cr, lo, hi, tol = 2.4567e-3, 1e-3, 5e-3, 1e-5
    evaluate, calls = _synthetic(v_cr)
    res = bisect(evaluate, lo, hi, tol, per_round)
    a, b = res.bracket
    assert a < v_cr <= b and b - a <= tol * (1 + 1e-9)
    assert abs(res.critical_speed - v_cr) <= tol / 2
    # per round the bracket shrinks by per_round + 1 exactly
    assert len(res.runs) == planned_runs(lo, hi, tol, per_round)
    assert all(len(c) == per_round for c in calls[1:]) and len(calls[0]) == 2
    assert res.monotone


def test_bisection_keeps_the_largest_creeping_speed_when_not_monotone():
    # creeping below 1 mm/s and again in a window 2.0..2.2 mm/s
    def evaluate(speeds):
        return [{"speed": s, "ripple": 0, "creeping": s < 1e-3 or 2.0e-3 <= s < 2.2e-3} for s in speeds]

    res = bisect(evaluate, 0.5e-3, 2.75e-3, 1e-5, per_round=2)
    assert res.bracket[0] < 2.2e-3 <= res.bracket[1] and not res.monotone


def test_creeping_band_above_a_smooth_lower_end_is_found_by_the_scan():
    # creep only in 1.0 .. 2.4567 mm/s (slow feeds slide smoothly again), lo = 0.5 smooth
    def evaluate(speeds):
        return [{"speed": s, "ripple": 0, "creeping": 1.0e-3 <= s < 2.4567e-3} for s in speeds]

    res = bisect(evaluate, 0.5e-3, 5e-3, 1e-5, per_round=2)
    a, b = res.bracket
    assert a < 2.4567e-3 <= b and b - a <= 1e-5 and not res.monotone
    assert len(res.runs[2:10]) == 8  # the scan: SCAN speeds, whatever the probes per round


def test_bad_bracket_is_a_user_error():
    evaluate, _ = _synthetic(2e-3)
    with pytest.raises(UserError, match="no creeping speed"):
        bisect(evaluate, 3e-3, 5e-3, 1e-5)
    with pytest.raises(UserError, match="upper end 1.5 mm/s is creeping"):
        bisect(evaluate, 1e-3, 1.5e-3, 1e-5)


def test_rig_critical_speed_in_process_and_against_the_reference():
    # The rig's transition is sharp (ripple ~3 below, ~1e-3 above). The stiff Radau reference
    # of the same equations creeps at 34 mm/s and slides at 39 mm/s (measured once, 2.8 s;
    # too slow to repeat here), so the co-simulated V_cr must lie in between.
    res = critical_speed(RIG, 0.02, 0.06, 5e-4, param="command.slope", signal="body.v", jobs=1)
    a, b = res.bracket
    assert 0.034 < a < b < 0.039 and b - a <= 5e-4
    creeping = [r for r in res.runs if r["creeping"]]
    assert all(r["ripple"] > 1.0 for r in creeping)  # stick-slip, not a marginal ripple


def test_cli_json_shape(capsys):
    rc = main(["critical-speed", RIG, "--param", "command.slope", "--signal", "body.v",
               "--lo", "20 mm/s", "--hi", "60 mm/s", "--tol", "2 mm/s", "--jobs", "2", "--json", "--quiet"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert 34 < out["critical_speed_mm_s"] < 39
    lo, hi = out["bracket_mm_s"]
    assert hi - lo <= 2 + 1e-9 and lo < out["critical_speed_mm_s"] < hi
    assert len(out["runs"]) == 2 + PROBES * math.ceil(math.log(40 / 2) / math.log(PROBES + 1))
    assert out["engine"] == "compiled" and out["mechanism"] == "stick-slip" and out["flutter_band"] is None
    assert out["length"]["doubled"]["moved"] is False
    for r in out["runs"]:
        assert set(r) >= {"speed_mm_s", "ripple", "creeping"}
    by_speed = {r["speed_mm_s"]: r["creeping"] for r in out["runs"]}
    assert by_speed[lo] is True and by_speed[hi] is False


def test_cli_user_errors(capsys):
    assert main(["critical-speed", RIG, "--param", "command.nope", "--signal", "body.v", "--quiet"]) == 2
    assert "no parameter 'nope'" in capsys.readouterr().err
    assert main(["critical-speed", RIG, "--param", "command.slope", "--signal", "body.v",
                 "--lo", "40 mm/s", "--hi", "0.06", "--quiet"]) == 2
    assert "no creeping speed" in capsys.readouterr().err


def test_doubling_the_run_length_keeps_the_bracket():
    # the envelope criterion runs undecided speeds longer, so the first run's length must not
    # move V_cr out of its bracket (docs/critical-speed.md)
    a = critical_speed(RIG, 0.02, 0.06, 5e-4, param="command.slope", signal="body.v", jobs=1, stop=10.0,
                       auto_length=False, sliding=False)
    b = critical_speed(RIG, 0.02, 0.06, 5e-4, param="command.slope", signal="body.v", jobs=1, stop=20.0,
                       auto_length=False, sliding=False)
    assert a.bracket == b.bracket
    assert all(r["stop"] >= 10.0 for r in a.runs) and all(r["stop"] >= 20.0 for r in b.runs)


def test_the_bracket_does_not_depend_on_the_worker_count():
    # the probe speeds are a function of (lo, hi, tol, probes) only: 1, 2 and 3 workers run the
    # same speeds and find the same bracket, to the last bit
    kw = dict(param="command.slope", signal="body.v", auto_length=False, sliding=False)
    got = [critical_speed(RIG, 0.02, 0.06, 2e-3, jobs=j, **kw) for j in (1, 2, 3)]
    assert got[0].bracket == got[1].bracket == got[2].bracket
    assert [r["speed"] for r in got[0].runs] == [r["speed"] for r in got[1].runs] == [r["speed"] for r in got[2].runs]


@pytest.mark.parametrize("per_round", [1, 2, 3])
def test_probe_points_depend_on_probes_not_on_how_they_are_run(per_round):
    evaluate, calls = _synthetic(2.4567e-3)
    seen = []

    def batched(speeds):  # a pool that runs one speed at a time gives the same answers
        out = []
        for s in speeds:
            out += evaluate([s])
        seen.extend(speeds)
        return out

    a = bisect(evaluate, 1e-3, 5e-3, 1e-5, per_round)
    b = bisect(batched, 1e-3, 5e-3, 1e-5, per_round)
    assert a.bracket == b.bracket and [r["speed"] for r in a.runs] == seen


def test_run_length_from_the_linearisation(monkeypatch):
    # the slowest oscillating mode near the boundary sets the length: decaying at -0.2 1/s needs
    # 5 + E_DECAY/0.2 = 30 s -> 6 s doubled to 48 s; growing at +0.5 1/s needs 5 + 25/0.5 = 55 s -> 96 s;
    # a mode at -1e-4 1/s would need more than MAX_STOP: the length stops there and says so
    from crawlerfeed.paper import run_length as rl

    rates = {}
    monkeypatch.setattr(rl, "oscillating_rates", lambda path, v, o, p: rates[v])
    rates.update({1.0: {"stick-slip": (-0.2, 1.1), "chain": (-3.0, 295.0)}, 2.0: {"stick-slip": (-0.5, 1.1)}})
    got = rl.required_length("x", {}, "p", [1.0, 2.0], base=6.0)
    assert got["stop_s"] == 48.0 and got["needed_s"] == pytest.approx(30.0) and not got["capped"]
    assert got["slowest"]["band"] == "stick-slip" and got["slowest"]["speed_mm_s"] == 1000.0
    rates[2.0] = {"chain": (0.5, 295.0)}
    assert rl.required_length("x", {}, "p", [1.0, 2.0], base=6.0)["stop_s"] == 96.0
    rates[2.0] = {"chain": (-1e-4, 295.0)}
    got = rl.required_length("x", {}, "p", [1.0, 2.0], base=6.0)
    assert got["capped"] and got["stop_s"] <= rl.MAX_STOP < got["needed_s"]


def test_json_carries_the_linear_cross_check(capsys):
    # the rig's stick-slip is strongly subcritical: sliding is linearly stable from a few mm/s on,
    # yet the limit cycle lives up to ~36 mm/s; the cross-check must say so, not claim agreement
    rc = main(["critical-speed", RIG, "--param", "command.slope", "--signal", "body.v",
               "--lo", "1 mm/s", "--hi", "60 mm/s", "--tol", "4 mm/s", "--jobs", "1", "--json", "--quiet"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    h = out["hopf"]
    loss = [x for x in h["hopf"] if x["kind"] == "loss"]
    assert loss and max(x["speed_mm_s"] for x in loss) < 5 < 30 < out["critical_speed_mm_s"]
    assert h["agrees"] is False and "subcritical" in h["note"] and h["mechanism"] == "stick-slip"


def test_explain_judges_each_mechanism_against_its_own_band_within_the_bracket():
    from crawlerfeed.paper.critical_speed import explain

    ss = [{"band": "stick-slip", "kind": "onset", "speed_mm_s": 0.42},
          {"band": "stick-slip", "kind": "loss", "speed_mm_s": 2.41}]
    # agreement: the Hopf speed inside the simulated bracket (+- the Hopf refinement, 0.01 mm/s)
    agrees, note = explain(ss, 2.415, "stick-slip", (2.40, 2.42))
    assert agrees is True and note.endswith("agree")
    agrees, note = explain(ss, 2.49, "stick-slip", (2.48, 2.50))  # 0.08 above: no longer "agree"
    assert agrees is False and "subcritical by 0.080" in note
    assert "does not sustain" in explain(ss, 1.9, "stick-slip", (1.89, 1.91))[1]
    chain = [{"band": "chain", "kind": "onset", "speed_mm_s": 0.948}, {"band": "chain", "kind": "loss", "speed_mm_s": 1.253}]
    # a flutter boundary is judged against the chain band, not the stick-slip band
    agrees, note = explain(ss[:1] + chain, 1.25, "flutter", (1.24, 1.26))
    assert agrees is True and "chain (> 50 Hz)" in note
    agrees, note = explain(chain, 1.25, "stick-slip", (1.24, 1.26))
    assert agrees is False and "loses no stability" in note and "0.948, 1.253" in note
    assert explain(ss, 2.4, None)[0] is None


# -- the paper's drives, pinned (tests/data/critical: the parameter values when these were measured) --
PINNED = Path(__file__).parent / "data" / "critical"
DUAL, SINGLE = str(PINNED / "dual_drive.yaml"), str(PINNED / "single_drive.yaml")


def _run(path, v, stop, start="rest"):
    from crawlerfeed.paper.critical_speed import run_constant_feed

    return run_constant_feed(path, {}, "command.speed", v, stop=stop, start=start, from_speed=5e-3)


def test_runs_name_their_mechanism_and_a_short_run_misses_the_dual_drives_flutter():
    # dual at 1.0 mm/s: stick-slip at the ~1.13 Hz cycle; at 1.2 mm/s the 295 Hz chain mode grows
    # from ~1e-11 of V: 12 s from rest look smooth, 24 s flutter (measured 295.27 Hz, envelope 0.33)
    r = _run(DUAL, 1.0e-3, 6.0)
    assert r["creeping"] and r["mechanism"] == "stick-slip" and abs(r["f_dominant"] - 1.13) < 0.05
    assert _run(DUAL, 1.2e-3, 12.0)["creeping"] is False
    r = _run(DUAL, 1.2e-3, 24.0)
    assert r["creeping"] and r["mechanism"] == "flutter" and 290 < r["f_dominant"] < 300
    assert r["engine"] == "compiled"


def test_the_linearisation_asks_for_runs_long_enough_for_the_flutter():
    from crawlerfeed.paper.run_length import required_length

    got = required_length(DUAL, {}, "command.speed", [1.2e-3, 1.22e-3], base=6.0)
    # the chain pair grows at ~+2 1/s there: 5 + 25/2 s at least, so 24 s, never the 12 s that missed it
    assert got["slowest"]["band"] == "chain" and got["slowest"]["rate_per_s"] > 0
    assert got["stop_s"] >= 24.0 and not got["capped"]


def test_single_drive_is_subcritical_from_rest_against_from_sliding():
    # at 2.45 mm/s (between the Hopf speed 2.41 and V_cr from rest 2.48) the drive stick-slips
    # when started from rest and keeps sliding when started sliding
    rest, sliding = _run(SINGLE, 2.45e-3, 24.0), _run(SINGLE, 2.45e-3, 24.0, "sliding")
    assert rest["creeping"] and rest["mechanism"] == "stick-slip" and rest["start"] == "rest"
    assert sliding["creeping"] is False and sliding["start"] == "sliding"
    assert _run(SINGLE, 2.3e-3, 24.0, "sliding")["creeping"]  # below the Hopf speed sliding is unstable


EXPENSIVE = pytest.mark.skipif(not os.environ.get("CRAWLERFEED_EXPENSIVE"),
                               reason="minutes of simulation: set CRAWLERFEED_EXPENSIVE=1")


@EXPENSIVE
@pytest.mark.parametrize("path, mechanism, lo, hi", [(SINGLE, "stick-slip", 2.40, 2.55),
                                                     (DUAL, "flutter", 1.20, 1.30)])
def test_paper_drives_full_search(path, mechanism, lo, hi):
    # measured: single 2.469-2.486 (48 s; 96 s the same), stick-slip 1.13 Hz, subcritical from 2.39;
    # dual 1.238-1.256 (96 s; 192 s the same), flutter 295.6 Hz from 1.142 mm/s, Hopf 1.253 agrees
    res = critical_speed(path, 0.5e-3, 5e-3, 0.02e-3, jobs=2, hopf=True)
    out = res.as_json()
    assert lo < out["bracket_mm_s"][0] < out["bracket_mm_s"][1] < hi
    assert out["mechanism"] == mechanism and out["length"]["doubled"]["moved"] is False
    if mechanism == "flutter":
        assert out["flutter_band"]["below"] == "stick-slip" and 1.10 < out["flutter_band"]["from_mm_s"] < 1.2
        assert out["hopf"]["agrees"] is True
    else:
        assert out["flutter_band"] is None and out["subcritical"]["range_mm_s"] is not None


def test_a_growing_stick_slip_pair_needs_no_long_run(monkeypatch):
    # from rest the breakaway starts the stick-slip pair at the start-up's size: growing at
    # +0.02 1/s it is creeping at once (1 e-folding: 5 + 50 s -> 96 s), not after 25 (1255 s)
    from crawlerfeed.paper import run_length as rl

    monkeypatch.setattr(rl, "oscillating_rates", lambda path, v, o, p: {"stick-slip": (0.02, 1.17)})
    got = rl.required_length("x", {}, "p", [2.4e-3], base=6.0)
    assert got["needed_s"] == pytest.approx(55.0) and got["stop_s"] == 96.0


# -- the seeded search ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", [2.0e-3 - 3e-6, 1.2e-3, 3.3e-3])
def test_seeded_bisection_brackets_the_threshold_from_near_and_far(seed):
    # next to the threshold: the two runs seed ± tol/2 are the answer; far below or above it
    # (a subcritical boundary, a linear instability the runs do not sustain): the walk away
    # from the seed in doubling steps finds it, and quadrisection narrows it to tol
    evaluate, calls = _synthetic(2.0e-3)
    tol = 2e-5
    res = bisect(evaluate, 0.5e-3, 5e-3, tol, seed=seed)
    a, b = res.bracket
    assert a < 2.0e-3 <= b and b - a <= tol * (1 + 1e-9)
    speeds = [r["speed"] for r in res.runs]
    assert speeds[:2] == [seed - tol / 2, seed + tol / 2] and len(set(speeds)) == len(speeds)
    if abs(seed - 2.0e-3) < tol / 2:   # the full search of the same bracket takes 14 runs
        assert res.bracket == (seed - tol / 2, seed + tol / 2) and len(res.runs) == 2


def test_seeded_walk_that_finds_no_boundary_falls_back_or_says_so():
    evaluate, _ = _synthetic(2e-3)
    with pytest.raises(UserError, match="upper end 1.5 mm/s is creeping"):   # walked up to hi, still creeping
        bisect(evaluate, 1e-3, 1.5e-3, 1e-5, seed=1.2e-3)

    def band(speeds):   # creeps only in [1, 2) mm/s: walking down from 3 reaches lo = 0.5 smooth
        return [{"speed": s, "ripple": 0.0, "creeping": 1e-3 <= s < 2e-3} for s in speeds]

    res = bisect(band, 0.5e-3, 5e-3, 2e-5, seed=3e-3)   # the full scan takes over from the ends
    assert res.bracket[0] < 2e-3 <= res.bracket[1]


def test_seed_is_the_highest_loss_of_stability_unless_a_chain_band_needs_the_full_scan():
    from crawlerfeed.paper.critical_speed import seed_of

    ss = [{"band": "stick-slip", "speed": 0.6e-3, "kind": "onset"}, {"band": "stick-slip", "speed": 1.17e-3, "kind": "loss"}]
    assert seed_of({"hopf": ss}, "auto")[0] == 1.17e-3
    chain = ss + [{"band": "chain", "speed": 1.25e-3, "kind": "loss"}]
    seed, why = seed_of({"hopf": chain}, "auto")
    assert seed is None and "chain band" in why and "1.250" in why
    assert seed_of({"hopf": chain}, "seeded")[0] == 1.25e-3
    assert seed_of({"hopf": ss[:1]}, "auto")[0] is None
    with pytest.raises(UserError, match="loses stability nowhere"):
        seed_of({"hopf": []}, "seeded")
    assert seed_of({"error": "no steady state"}, "auto")[0] is None


def test_seeded_and_full_search_agree_on_the_rigs_subcritical_boundary():
    # the rig's sliding is linearly stable from ~4 mm/s, its limit cycle from rest lives up to
    # 34-39 mm/s (the Radau reference, test above): the seeded walk climbs ~30 mm/s to it
    kw = dict(param="command.slope", signal="body.v", jobs=1, sliding=False, mechanism=False)
    seeded = critical_speed(RIG, 1e-3, 60e-3, 4e-3, search="seeded", **kw)
    full = critical_speed(RIG, 1e-3, 60e-3, 4e-3, search="full", **kw)
    assert seeded.extra["search"]["kind"] == "seeded" and full.extra["search"]["kind"] == "full"
    assert seeded.extra["search"]["seed_mm_s"] < 5
    for res in (seeded, full):
        a, b = res.bracket
        assert a < 0.039 and b > 0.034 and b - a <= 4e-3 * (1 + 1e-9)


def test_seeded_search_of_the_single_drive_is_a_few_runs_either_side_of_the_hopf_speed():
    # measured: Hopf 2.4020 mm/s; 2.392 creeps (stick-slip 3.96 Hz), 2.412 settles, in 96 s runs
    # (the linearisation's length for rates -0.087 / +0.085 1/s) and again in 192 s (not repeated
    # here: 1 s more); the full search (19 runs of 192 s, 384 s the same) gave 2.395-2.405
    res = critical_speed(str(Path(__file__).parents[1] / "scenarios" / "single_drive.yaml"), 0.5e-3, 5e-3, 0.02e-3,
                         jobs=1, sliding=False, hopf=True, stop=96.0, auto_length=False)
    out = res.as_json()
    a, b = out["bracket_mm_s"]
    assert out["search"]["kind"] == "seeded" and 2.39 < a < 2.395 and 2.405 < b < 2.42
    assert out["mechanism"] == "stick-slip" and [r["stop"] for r in out["runs"]] == [96.0, 96.0] and out["hopf"]["agrees"] is True and "search started" in out["hopf"]["note"]


@pytest.mark.parametrize("speed, length", [(0.02, 6.0), (0.03, 10.0), (0.037, 5.0)])
def test_a_runs_first_seconds_judge_as_the_shorter_run(speed, length):
    # the seeded search makes the doubling check's runs first and takes the shorter runs from
    # their first half: stalled, sustained, and (0.03 at 10 s, 0.037 at 5 s) undecided runs
    # that the shorter run extends to the longer one's length; the same dict, bit for bit
    from crawlerfeed.paper.constant_runs import run_constant_feed

    kw = dict(signal="body.v")
    short = run_constant_feed(RIG, {}, "command.slope", speed, stop=length, **kw)
    both = run_constant_feed(RIG, {}, "command.slope", speed, stop=2 * length, prefix=length, **kw)
    got = both.pop("prefix_run")
    assert got is not None
    assert {k: v for k, v in got.items() if k != "wall_s"} == {k: v for k, v in short.items() if k != "wall_s"}
