"""Invariants of every registered scenario (like dm_control's suite_test).

Every scenario in the registry is checked here, one of one's own included (a plugin named
in ``OSMC_SCENARIOS``); the checks against the dissertation's own numbers apply to its
examples, the scenarios tagged ``chapter<N>``.
"""

from __future__ import annotations

import math
import re

import pytest

from sim.models import is_model_file, model_stems
from sim.runner import prepare, run, validate
from sim.scenarios import all_scenarios, load, names

SCENARIOS = all_scenarios()
DISSERTATION = tuple(s for s in SCENARIOS if any(t.startswith("chapter") for t in s.tags))


def test_unknown_scenario_lists_the_valid_ones():
    with pytest.raises(KeyError, match=r"valid scenarios: .*tora/published"):
        load("tora/publishd")


def test_unknown_backend_lists_the_valid_ones():
    with pytest.raises(ValueError, match="valid backends: analytic, mujoco"):
        run("tora/published", "bullet")


@pytest.mark.parametrize("sc", SCENARIOS, ids=lambda s: s.name)
def test_scenario_is_well_formed(sc):
    assert sc.model in model_stems() or is_model_file(sc.model)
    assert sc.description and sc.tags
    if sc in DISSERTATION:  # each example names the figures and tables it reproduces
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


# ------------------------------------------------------------------------- parameters


@pytest.mark.parametrize("sc", SCENARIOS, ids=lambda s: s.name)
def test_parameters_cover_the_initial_state_duration_and_the_design(sc):
    p = prepare(sc)
    names = list(sc.parameters)
    assert names[: p.case.plant.n_states] == [f"x0.{n}" for n in p.case.plant.state_names]
    assert {"duration", "control_dt"} <= set(names)
    assert len(names) > p.case.plant.n_states + 2  # at least one design parameter
    assert p.params == sc.defaults() and all(isinstance(v, float) for v in p.params.values())
    assert p.model_metadata["parameters"] == sc.defaults()
    assert all(par.description for par in sc.parameters.values())


def test_a_parameter_changes_the_case_and_the_design():
    sc = load("double-integrator/smc")
    p = prepare(sc, params={"M": "20", "x0.x1": 1.5, "duration": 2})
    assert p.params["M"] == 20.0 and p.case.x0 == (1.5, 0.0) and p.case.duration == 2.0
    assert p.case.make_controller().M == 20.0
    assert prepare(sc).case.make_controller().M == sc.parameters["M"].default == 15.0
    # The ODSMC is designed for its sampling period: control_dt redesigns it.
    odsmc = prepare("double-integrator/odsmc-controller1", params={"control_dt": 0.02})
    assert odsmc.case.control_dt == 0.02 == odsmc.case.make_controller().control_dt


def test_unknown_parameter_lists_the_valid_ones_and_bad_values_are_named():
    from sim.scenario import ParameterError, parse_assignments

    sc = load("inverted-pendulum/hjb")
    with pytest.raises(ParameterError, match=r"unknown parameter 'Mx' .* valid parameters: x0\.x1"):
        sc.resolve({"Mx": 1})
    with pytest.raises(ParameterError, match=r"parameter 'M' .*: 'abc' is not a number"):
        sc.resolve({"M": "abc"})
    with pytest.raises(ParameterError, match="not a finite number"):
        sc.resolve({"M": "nan"})
    with pytest.raises(ParameterError, match="NAME=VALUE"):
        parse_assignments(["M"])
    assert parse_assignments(["M=2", "x0.x1 = 3", "M=4"]) == {"M": "4", "x0.x1": "3"}


def test_models_dir_environment_variable_moves_where_models_load(tmp_path, monkeypatch):
    import shutil

    from sim.models import MODELS_DIR, load_model, model_stems

    monkeypatch.setenv("OSMC_MODELS_DIR", str(tmp_path))
    assert model_stems() == ()
    with pytest.raises(
        KeyError, match=rf"unknown model 'tora' in {re.escape(str(tmp_path))}.*valid models: none"
    ):
        load_model("tora")
    shutil.copytree(MODELS_DIR / "tora", tmp_path / "tora")
    assert model_stems() == ("tora",) and load_model("tora").nq == 2
    monkeypatch.setenv("OSMC_MODELS_DIR", str(tmp_path / "missing"))
    with pytest.raises(KeyError, match=r"OSMC_MODELS_DIR=.* is not a folder"):
        model_stems()


def test_case_of_and_timestep_study_name_what_is_missing_or_wrong():
    from osmc.systems.double_integrator import DoubleIntegrator
    from sim.scenario import Case, ParameterError, TimestepStudy

    with pytest.raises(ParameterError, match=r"needs the parameters x0\.x1, x0\.x2, control_dt"):
        Case.of(DoubleIntegrator(), {"duration": 1.0}, lambda: None)
    case = Case.of(
        DoubleIntegrator(), {"x0.x1": 3.0, "x0.x2": 0.0, "duration": 2.0, "control_dt": 1e-3}, None
    )
    assert (case.x0, case.duration, case.control_dt) == ((3.0, 0.0), 2.0, 1e-3)
    assert TimestepStudy().quick_timesteps == (1e-3, 5e-4, 2.5e-4)
    with pytest.raises(ValueError, match="largest first"):
        TimestepStudy(timesteps=(5e-4, 1e-3))
    with pytest.raises(ValueError, match="subset of timesteps"):
        TimestepStudy(quick_timesteps=(2e-3,))
