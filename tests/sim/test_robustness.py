"""The mismatch sweep: perturbed MuJoCo physics against a closed-form perturbed model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from osmc.metrics import quadratic_cost
from osmc.published import ch2_double_integrator as ch2
from osmc.simulate import simulate
from osmc.systems.base import LinearPlant
from sim.robustness import RobustnessCase, run_case, summarise, sweep


@dataclass(frozen=True)
class HeavierBlock(LinearPlant):
    """A block of mass f kg driven by the force u + xi (N): x2' = (u + xi) / f."""

    f: float = 1.3
    state_names = ("x1", "x2")
    input_names = ("u",)
    disturbance_names = ("xi",)

    def matrices(self):
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0 / self.f]])
        return A, B, B.copy()


@pytest.mark.parametrize("factor", [0.7, 1.3])
def test_matched_mass_mismatch_equals_the_scaled_reduced_model(factor):
    """The adapter keeps the nominal 1 kg conversion, so a block of f kg sees
    x2' = (u + xi) / f: the MuJoCo I1 equals that model's exact-ZOH I1."""
    duration = 5.0
    mujoco_case = run_case(
        RobustnessCase("double-integrator/optimal", factor, seed=2, duration=duration)
    )
    ref = simulate(
        HeavierBlock(factor),
        ch2.controllers()["optimal"],
        ch2.X0,
        duration=duration,
        control_dt=ch2.CONTROL_DT,
        disturbance=ch2.noise(2),
    )
    i1 = 0.5 * quadratic_cost(ref, ch2.Q_2_53, ch2.R_2_53)
    assert mujoco_case.costs["I1"] == pytest.approx(i1, rel=1e-9)


def test_nominal_case_reproduces_the_published_realisation():
    r = run_case(RobustnessCase("double-integrator/smc", 1.0, seed=0))
    study = ch2.cost_study()
    assert r.costs["I1"] == pytest.approx(study.I1["smc"][0], rel=1e-9)
    assert r.costs["I2"] == pytest.approx(study.I2["smc"][0], rel=1e-7)


def test_summary_means_over_seeds():
    results = sweep(["inverted-pendulum/clf"], factors=(1.0,), seeds=range(2), duration=1.0)
    (row,) = summarise(results)
    values = [r.costs["I_3_73"] for r in results]
    assert row["n"] == 2 and row["I_3_73"] == pytest.approx(np.mean(values), rel=1e-15)
