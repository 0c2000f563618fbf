"""Adaptive communication steps (crawlerfeed/run/adaptive.py) on the damped two-mass
oscillator, against the monolithic Radau reference (rtol 1e-10: its own error is far below
the 1e-4 D0 differences compared here)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from crawlerfeed.cli import main
from crawlerfeed.diagram import load_diagram
from crawlerfeed.errors import DiagramError, UserError
from crawlerfeed.master import simulate
from crawlerfeed.reference import simulate_reference
from test_master import D0, TWO_MASSES

# c = 20 N s/m: the relative motion (25.8 rad/s) decays as exp(-8.3 t), so that a step right
# for the start is needlessly small at the end, which a fixed step cannot exploit
DAMPED = TWO_MASSES.replace("k: 800.0 N/m}", "k: 800.0 N/m, c: 20 N*s/m}").replace(
    "experiment: {stop: 1 s, step: 1e-3 s, master: gauss-seidel}",
    "experiment: {stop: 2 s, step: 1e-3 s, output_interval: 0.1 s}")
BONDS = "bonds:\n  nut: {effort: spring.F -> m1.F, flow: m1.v -> spring.v1}\n"


@pytest.fixture(scope="module")
def damped(tmp_path_factory):
    path = tmp_path_factory.mktemp("adaptive") / "damped.yaml"
    path.write_text(DAMPED)
    ref = simulate_reference(load_diagram(path), rtol=1e-10, atol=1e-14)
    return path, ref


def _error(res, ref) -> float:
    """Largest position error at the rows, relative to the initial stretch D0."""
    return max(np.max(np.abs(res[s] - np.interp(res.time, ref.time, ref[s]))) for s in ("m1.x", "m2.x")) / D0


def test_adaptive_steps_reach_the_tolerance_with_fewer_steps_than_the_fixed_step(damped):
    """From a first step 100x the fixed one that reaches the accuracy (0.05 s against 5e-4 s),
    the error control at step_tol 1e-3 ends within 1e-3 D0 of the reference; the fixed step
    needs 1.25e-4 s (16000 steps) to do as well, the adaptive run about 1700 (taken + rejected)."""
    path, ref = damped
    res = simulate(load_diagram(path), step=0.05, coupling={"step_control": "error", "step_tol": 1e-3})
    ad = res.meta["adaptive"]
    e_adaptive, n_adaptive = _error(res, ref), ad["steps_taken"] + ad["steps_rejected"]
    assert e_adaptive <= 1e-3 and ad["error_estimate"] <= 1.0
    np.testing.assert_allclose(res.time, np.arange(21) * 0.1, atol=1e-12)   # rows land on the grid
    fixed = {}
    for h in (1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5):
        r = simulate(load_diagram(path), step=h)
        fixed[h] = (_error(r, ref), r.meta["steps"])
        if fixed[h][0] <= e_adaptive:
            break
    h, (e_fixed, n_fixed) = min(fixed.items())
    print(f"adaptive: error {e_adaptive:.3g} D0 in {ad['steps_taken']} steps + {ad['steps_rejected']} rejected; "
          f"fixed: error {e_fixed:.3g} D0 needs h = {h:g} s, {n_fixed} steps")
    assert e_fixed <= e_adaptive, "no fixed step of the scan reached the adaptive run's error"
    assert n_adaptive < n_fixed / 4
    assert ad["step_max_used"] > 20 * ad["step_min_used"]            # the step did adapt


def test_a_tighter_tolerance_gives_a_smaller_error(damped):
    path, ref = damped
    errors = [_error(simulate(load_diagram(path), step=0.05, coupling={"step_control": "error", "step_tol": tol}), ref)
              for tol in (1e-2, 1e-3)]
    assert errors[1] < errors[0] / 4     # first order: ten times tighter, about ten times smaller


def test_energy_control_follows_the_bond_residual(damped, tmp_path):
    path, ref = damped
    bonded = tmp_path / "bonded.yaml"
    bonded.write_text(DAMPED + BONDS)
    runs = [simulate(load_diagram(bonded), step=0.05, coupling={"step_control": "energy", "step_tol": tol})
            for tol in (3e-2, 3e-3)]
    res_e = [abs(r.meta["bonds"]["nut"]["residual"]) for r in runs]
    assert runs[1].meta["adaptive"]["steps_taken"] > runs[0].meta["adaptive"]["steps_taken"]
    assert _error(runs[1], ref) < _error(runs[0], ref) / 2 and res_e[1] < res_e[0]
    with pytest.raises(UserError, match="declares no power bonds"):
        simulate(load_diagram(path), coupling={"step_control": "energy"})


def test_a_node_that_cannot_roll_back_is_refused_by_name(damped, monkeypatch):
    d = load_diagram(damped[0])

    def no_state():
        raise NotImplementedError("no saved states")

    monkeypatch.setattr(d.nodes["spring"].block, "get_state", no_state)
    with pytest.raises(UserError, match="node 'spring' cannot roll back a step, so step_control error cannot use it"):
        simulate(d, coupling={"step_control": "error"})


def test_adaptive_refuses_extrapolation_and_the_compiled_engine(damped):
    d = load_diagram(damped[0])
    with pytest.raises(UserError, match="held inputs"):
        simulate(d, coupling={"step_control": "error", "extrapolation": 1})
    from crawlerfeed.compiled import simulate as run

    with pytest.raises(UserError, match="not step control .error.; use the python engine"):
        run(d, engine="compiled", coupling={"step_control": "error"})


def test_experiment_keys_and_the_cli(tmp_path, capsys):
    path = tmp_path / "d.yaml"
    path.write_text(DAMPED.replace("output_interval: 0.1 s}", "output_interval: 0.1 s, step_control: error, "
                                                             "step_tol: 1e-2, step_min: 1e-6 s}"))
    c = load_diagram(path).spec.coupling
    assert (c.step_control, c.step_tol, c.step_min) == ("error", 1e-2, 1e-6)
    assert main(["run", str(path), "--json", "--quiet", "--step", "0.05", "--step-tol", "1e-3"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "ok" and summary["adaptive"]["tol"] == 1e-3
    assert summary["adaptive"]["steps_taken"] > 40 and summary["steps"] == 40    # base steps of 0.05 s
    path.write_text(DAMPED.replace("output_interval: 0.1 s}", "output_interval: 0.1 s, step_control: fast}"))
    with pytest.raises(DiagramError, match=r"d.yaml:2:.*step_control 'fast': expected one of none, error, energy"):
        load_diagram(path)


def test_info_shows_the_step_control(tmp_path, capsys):
    path = tmp_path / "d.yaml"
    path.write_text(DAMPED.replace("output_interval: 0.1 s}", "output_interval: 0.1 s, step_control: energy}") + BONDS)
    assert main(["info", str(path)]) == 0
    assert "adaptive steps (energy, tolerance 0.0001)" in capsys.readouterr().out
    assert main(["info", "--json", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["coupling"]["step_control"] == "energy"
