"""The reference solve's wall-time limit (`max_wall`) strikes wherever the solve is, its
set-up included: a SimulationError with the rows solved so far, never another exception."""

from __future__ import annotations

import pytest

import crawlerfeed as cf
from crawlerfeed.master import SimulationError

DIAGRAM = """\
experiment: {stop: 1 s, step: 1 ms}
nodes:
  force: {type: constant, parameters: {value: 2}}
  body: {type: mass, parameters: {m: 4 kg}}
connections: [force.y -> body.F]
record: [body.x, body.v]
"""


def test_a_limit_reached_in_the_solvers_set_up_is_a_simulation_error(tmp_path):
    """1 ns is over before the solver's constructor has chosen its first step (it calls the
    right-hand side): no row is solved, and the error says where the solve stood."""
    (tmp_path / "d.yaml").write_text(DIAGRAM)
    with pytest.raises(SimulationError, match=r"wall-time limit of 1e-09 s, at t = 0 s") as err:
        cf.simulate_reference(cf.load(tmp_path / "d.yaml"), max_wall=1e-9)
    assert len(err.value.result.time) == 0


def test_a_limit_past_the_end_changes_nothing(tmp_path):
    (tmp_path / "d.yaml").write_text(DIAGRAM)
    spec = cf.load(tmp_path / "d.yaml")
    free, limited = cf.simulate_reference(spec), cf.simulate_reference(spec, max_wall=600)
    assert (free.time == limited.time).all() and (free["body.x"] == limited["body.x"]).all()
