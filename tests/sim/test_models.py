"""Every MJCF model: compiles, steps under random controls without a warning, is named."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim import models
from sim.models import load_model, model_stems
from sim.perturb import parse_perturbation, perturb_model

STEMS = model_stems()


def test_there_are_models():
    assert {"double_integrator", "inverted_pendulum", "tora"} <= set(STEMS)


@pytest.mark.parametrize("stem", STEMS)
@pytest.mark.parametrize("scene", [False, True])
def test_model_steps_one_second_under_random_controls_without_warnings(stem, scene):
    model = load_model(stem, scene=scene)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(3)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    n = round(1.0 / model.opt.timestep)
    for _ in range(n):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    counts = {
        name: data.warning[int(v)].number
        for name, v in mujoco.mjtWarning.__members__.items()
        if name != "mjNWARNING"
    }
    assert sum(counts.values()) == 0, counts
    assert data.time == pytest.approx(1.0)


@pytest.mark.parametrize("stem", STEMS)
def test_scene_has_two_named_cameras_and_an_equilibrium_keyframe(stem):
    model = load_model(stem, scene=True)
    names = [model.camera(i).name for i in range(model.ncam)]
    assert len(names) >= 2 and all(names), names
    assert model.nkey >= 1 and model.key(0).name


def test_unknown_model_lists_the_valid_ones():
    with pytest.raises(KeyError, match=r"valid models: .*tora"):
        load_model("toar")


def test_a_model_that_fails_to_compile_names_the_file(tmp_path, monkeypatch):
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "broken.xml").write_text("<mujoco><worldbody><body></mujoco>")
    monkeypatch.setattr(models, "MODELS_DIR", tmp_path)
    with pytest.raises(ValueError, match=r"broken\.xml: XML parse error"):
        load_model("broken")


def test_matched_mass_perturbation_scales_mass_and_inertia():
    nominal = load_model("inverted_pendulum")
    pert = perturb_model(nominal, {"mass": 1.3})
    b = nominal.body("pole").id
    assert pert.body_mass[b] == pytest.approx(1.3 * nominal.body_mass[b], rel=1e-15)
    assert np.allclose(pert.body_inertia[b], 1.3 * nominal.body_inertia[b], rtol=1e-15)
    assert nominal.body_mass[b] == pytest.approx(0.1)  # the nominal model is untouched


@pytest.mark.parametrize(
    ("spec", "error", "match"),
    [
        ({"mass": -0.3}, ValueError, "not physical"),
        ({"mass": 0.0}, ValueError, "not physical"),
        ({"mas": 1.1}, KeyError, "valid keys: mass"),
        ({"body.nope.mass": 1.1}, KeyError, "Invalid name 'nope'"),
        ({"joint.hinge.friction": 1.1}, KeyError, "element keys"),
    ],
)
def test_bad_perturbations_are_refused(spec, error, match):
    with pytest.raises(error, match=match):
        perturb_model(load_model("inverted_pendulum"), spec)


def test_parse_perturbation():
    assert parse_perturbation(["mass=1.3", "joint.hinge.damping=0.5"]) == {
        "mass": 1.3,
        "joint.hinge.damping": 0.5,
    }
    with pytest.raises(ValueError, match="KEY=FACTOR"):
        parse_perturbation(["mass"])
