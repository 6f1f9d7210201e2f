"""The report's sweeps: the published numbers, the statistics and the convergence map."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from osmc.published.ch3_inverted_pendulum import costs as pendulum_cost
from osmc.rollout import Rollout
from sim import monte_carlo as mc
from sim.sweep import CaseSpec, run_spec

PUBLISHED = Path(__file__).resolve().parents[2] / "results" / "published.json"


def _published() -> dict[str, dict]:
    return {e["key"]: e for e in json.loads(PUBLISHED.read_text())["entries"]}


def test_ten_realisations_on_the_analytic_backend_are_the_published_tables():
    """Tables 2.2-2.3 as ``python -m sim published`` computes them (ch2.cost_study): the
    sweep's analytic values and means equal the stored ones (stored to 10 digits)."""
    published = _published()
    d = mc.tables_2_2_and_2_3(
        realisations=10, controllers=("optimal", "smc", "osmc"), backends=("analytic",), workers=2
    )
    assert d["realisations"] == {"table": 10, "large": 10}
    for name, row in d["results"]["analytic"].items():
        assert row["failed"] == []
        for table, metric in (("2.2", "I1"), ("2.3", "I2")):
            ours = row[metric]["table"]
            stored = published[f"table{table}.{name}"]["ours"]
            assert ours["values"] == pytest.approx(stored, rel=1e-9)
            assert ours["mean"] == pytest.approx(
                published[f"table{table}.{name}.mean"]["ours"], rel=1e-9
            )
            assert row[metric]["large"]["mean"] == ours["mean"]  # same ten seeds


def test_double_integrator_twin_gives_the_same_costs_on_both_backends():
    """The double integrator is an exact twin (states equal to 1e-9, test_exact_twins), so
    every realisation's I1 and I2 agree to 1e-9 relative (measured: 1e-14)."""
    d = mc.tables_2_2_and_2_3(quick=True, controllers=("osmc_on_surface",), workers=2)
    a, m = (d["results"][b]["osmc_on_surface"] for b in ("analytic", "mujoco"))
    for metric in ("I1", "I2"):
        assert m[metric]["table"]["values"] == pytest.approx(a[metric]["table"]["values"], rel=1e-9)
        # The large statistics run on the reduced model only (LARGE_BACKENDS).
        assert a[metric]["large"]["n"] == mc.QUICK_REALISATIONS and m[metric]["large"] is None


def test_pendulum_costs_are_the_scenario_cost_of_each_realisation():
    d = mc.pendulum_costs(realisations=2, approaches=("sdre",), backends=("analytic",))
    runs = [
        pendulum_cost(run_spec(CaseSpec("inverted-pendulum/sdre", "analytic", seed=s)))
        for s in range(2)
    ]
    stats = d["results"]["analytic"]["sdre"]["I_3_73"]
    assert stats["mean"] == pytest.approx(np.mean([r["I_3_73"] for r in runs]), rel=1e-15)
    assert stats["std"] == pytest.approx(np.std([r["I_3_73"] for r in runs], ddof=1), rel=1e-12)
    assert d["seeds"] == [0, 1]
    json.dumps(d, allow_nan=False)  # JSON-ready


def test_describe_student_t_up_to_30_and_normal_above():
    """Quantiles from the tables: t(0.975, 3) = 3.182446, t(0.975, 9) = 2.262157,
    z(0.975) = 1.959964."""
    s = mc.describe([1.0, 2.0, 3.0, 4.0])
    assert s["mean"] == 2.5 and s["std"] == pytest.approx(math.sqrt(5.0 / 3.0), rel=1e-15)
    assert s["q"] == pytest.approx(3.182446, abs=1e-6) and s["ci_method"] == "student-t (3 dof)"
    half = 3.182446 * math.sqrt(5.0 / 3.0) / 2.0
    assert (s["ci_low"], s["ci_high"]) == pytest.approx((2.5 - half, 2.5 + half), rel=1e-6)
    assert mc.describe(range(10))["q"] == pytest.approx(2.262157, abs=1e-6)
    big = mc.describe(range(200))
    assert big["q"] == pytest.approx(1.959964, abs=1e-6) and big["ci_method"] == "normal"
    assert big["sem"] == pytest.approx(np.std(range(200), ddof=1) / math.sqrt(200), rel=1e-12)
    one = mc.describe([3.0])
    assert one["mean"] == 3.0 and one["std"] is None and one["ci_low"] is None


def _rollout(t, x) -> Rollout:
    n = len(t) - 1
    return Rollout(
        t=t,
        x=x,
        u=np.zeros((n, 1)),
        d=np.zeros((n, 0)),
        diagnostics=np.zeros((n, 0)),
        state_names=("a", "b"),
        input_names=("u",),
        disturbance_names=(),
        diagnostic_names=(),
    )


def test_convergence_error_is_the_worst_scaled_deviation_over_the_last_window():
    t = np.linspace(0.0, 3.0, 31)
    x = np.column_stack([np.where(t < 1.9, 5.0, 0.02), np.full_like(t, 1.03)])
    conv = mc.Convergence(states=("b", "a"), target=(1.0, 0.0), tolerance=(0.1, 0.05))
    # Over [2, 3] s: |b - 1| / 0.1 = 0.3, |a| / 0.05 = 0.4 (the 5.0 before 1.9 s is out).
    assert conv.error(_rollout(t, x)) == pytest.approx(0.4, rel=1e-12)
    conv = mc.Convergence(("a",), (0.0,), (0.05,), window=1.2)
    assert conv.error(_rollout(t, x)) == pytest.approx(100.0, rel=1e-12)  # 5.0 / 0.05 in floats


def test_robustness_map_grid_and_fractions():
    """A 1 s TORA map: each cell's error is the criterion on that case's run; the fractions
    count the cells with error <= 1. The tolerance, 0.4 m over the last 0.2 s, lies between
    where the platform is after 1 s from z1(0) = 0.5 m (0.2-0.3 m) and from 1 m (0.5-0.7 m),
    so that both outcomes occur."""
    conv = mc.Convergence(states=("z1",), target=(0.0,), tolerance=(0.4,), window=0.2)
    system = mc.MapSystem(
        scenario="tora/corrected",
        initial_states=((0.5, 0.0, 0.0, 0.0), (1.0, 0.0, math.pi, 0.0)),
        duration=1.0,
        convergence=conv,
        quick_initial_states=(),
    )
    d = mc.robustness_map(systems=(system,), factors=(0.7, 1.3), workers=2)
    out = d["systems"]["tora/corrected"]
    errors = []
    for x0 in system.initial_states:
        row = []
        for f in (0.7, 1.3):
            spec = CaseSpec("tora/corrected", x0=x0, perturbation={"mass": f}, duration=1.0)
            row.append(conv.error(run_spec(spec)))
        errors.append(row)
    assert out["error"] == errors  # the same computation, bit for bit
    assert out["converged"] == [[e <= 1.0 for e in row] for row in errors]
    flat = [c for row in out["converged"] for c in row]
    assert out["fraction"] == sum(flat) / 4
    assert out["fraction_by_factor"] == [
        sum(row[j] for row in out["converged"]) / 2 for j in range(2)
    ]
    assert out["converged"] == [[True, True], [False, False]]
    assert out["state_names"] == ["z1", "z2", "theta1", "theta2"]
    json.dumps(d, allow_nan=False)
