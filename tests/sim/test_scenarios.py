"""Invariants of every registered scenario (like dm_control's suite_test)."""

from __future__ import annotations

import math

import pytest

from sim.models import model_stems
from sim.runner import prepare, run, validate
from sim.scenarios import all_scenarios, load, names

SCENARIOS = all_scenarios()


def test_unknown_scenario_lists_the_valid_ones():
    with pytest.raises(KeyError, match=r"valid scenarios: .*tora/published"):
        load("tora/publishd")


def test_unknown_backend_lists_the_valid_ones():
    with pytest.raises(ValueError, match="valid backends: analytic, mujoco"):
        run("tora/published", "bullet")


@pytest.mark.parametrize("sc", SCENARIOS, ids=lambda s: s.name)
def test_scenario_is_well_formed(sc):
    assert sc.model in model_stems()
    assert sc.description and sc.tags
    assert any(t.startswith(("fig", "table")) for t in sc.tags), sc.tags
    p = prepare(sc)
    assert len(p.case.x0) == p.case.plant.n_states
    assert p.case.duration > 0 and p.case.control_dt > 0
    assert 0 < sc.short_duration <= p.case.duration


@pytest.mark.parametrize("sc", SCENARIOS, ids=lambda s: s.name)
def test_short_variant_runs_on_both_backends_with_the_same_signals(sc):
    comparison, rollouts = validate(sc, duration=sc.short_duration, thresholds=math.inf)
    m, a = rollouts["mujoco"], rollouts["analytic"]
    assert m.ok and a.ok, (m.message, a.message)
    assert m.state_names == a.state_names and m.input_names == a.input_names
    assert m.t[-1] == pytest.approx(sc.short_duration) == a.t[-1]
    assert comparison.n_shared_states == a.t.shape[0]  # every analytic sample is shared
    assert set(comparison.observables["a"]) == set(comparison.observables["b"])


@pytest.mark.parametrize("name", names("exact-twin"))
def test_exact_twins_give_the_same_observables(name):
    comparison, _ = validate(name, duration=load(name).short_duration)
    a, b = comparison.observables["a"], comparison.observables["b"]
    for key, value in a.items():
        assert value == pytest.approx(b[key], rel=1e-9, abs=1e-9, nan_ok=True), key
