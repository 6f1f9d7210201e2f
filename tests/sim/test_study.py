"""The timestep/integrator study and the fidelity ladder (sim.study), in quick mode."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sim.comparison import compare
from sim.models import load_model
from sim.study import json_ready
from sim.study.ladder import (
    collidable_geom_pairs,
    ladder,
    prepare_rung,
    run_rung,
    rungs,
    systems,
)
from sim.study.ladder import table_markdown as ladder_table
from sim.study.timestep import (
    ERROR_FLOOR,
    convergence_order,
    plot_timestep_study,
    study_system,
)
from sim.study.timestep import table_markdown as timestep_table


@pytest.fixture(scope="module")
def pendulum_study():
    return study_system("inverted-pendulum", quick=True, repeats=1)


def test_convergence_order_of_a_known_power_law():
    h = [1e-3, 5e-4, 2.5e-4, 1.25e-4]
    o = convergence_order(h, [3.0 * v**2 for v in h])
    assert o["order"] == pytest.approx(2.0, rel=1e-12)
    assert o["halvings"] == pytest.approx([2.0, 2.0, 2.0], rel=1e-12)
    # Points at the rounding floor are left out of the fit (but keep their halvings).
    o = convergence_order(h, [1e-8, 6.25e-10, 3.9e-11, ERROR_FLOOR / 2])
    assert o["n_points"] == 3 and o["at_floor"] == [False, False, False, True]
    assert o["order"] == pytest.approx(4.0, abs=0.01)
    assert convergence_order(h, [1e-14] * 4)["order"] is None


@pytest.mark.parametrize("kind", ["closed_loop", "replay"])
def test_pendulum_orders_rk4_fourth_euler_first(pendulum_study, kind):
    """RK4 is a 4th-order method: with the control and the noise held over each 1 ms period
    the right-hand side is smooth within a step (the boundary-layer law is smooth in the
    state), so the global error is O(h^4): an order >= 3.5. MuJoCo's Euler is the
    semi-implicit (symplectic) Euler, v+ = v + h a(q, v), q+ = q + h v+, whose global error
    is O(h), like explicit Euler; implicitfast on this model (no velocity-dependent actuator
    force, the joint damping already implicit in Euler) is the same step. Order in [0.8, 1.3]."""
    orders = pendulum_study["orders"]
    assert orders["RK4"][kind]["max"]["order"] >= 3.5, orders["RK4"][kind]
    for integrator in ("Euler", "implicitfast"):
        assert 0.8 <= orders[integrator][kind]["max"]["order"] <= 1.3, orders[integrator][kind]
    # The errors themselves: RK4 at 1 ms is many orders below Euler at 0.25 ms.
    rk4 = pendulum_study["runs"]["RK4"][0]["closed_loop"]["max"]
    euler = pendulum_study["runs"]["Euler"][-1]["closed_loop"]["max"]
    assert rk4 < 1e-6 * euler


def test_double_integrator_rk4_is_exact_to_rounding():
    """The held motion of x'' = u + xi is a quadratic in t, which RK4 integrates exactly:
    the error against the exact zero-order-hold solution is rounding at every timestep, so
    no order can be measured; Euler's error is first order."""
    r = study_system("double-integrator", quick=True, repeats=1, integrators=("Euler", "RK4"))
    assert r["reference"]["method"] == "exact"
    assert all(row["closed_loop"]["max"] < ERROR_FLOOR for row in r["runs"]["RK4"])
    assert r["orders"]["RK4"]["closed_loop"]["max"]["order"] is None
    assert 0.8 <= r["orders"]["Euler"]["closed_loop"]["max"]["order"] <= 1.3


def test_timestep_outputs_are_json_tables_and_plots(pendulum_study, tmp_path):
    result = {
        "quick": True,
        "integrators": ["Euler", "implicitfast", "RK4"],
        "error_floor": ERROR_FLOOR,
        "systems": {"inverted-pendulum": pendulum_study},
    }
    json.dumps(result, allow_nan=False)
    table = timestep_table(result)
    assert table.count("| inverted-pendulum |") == 3 and "| RK4 | 0.25 |" in table
    paths = plot_timestep_study(result, tmp_path)
    assert [p.name for p in paths] == ["timestep_error.png", "timestep_cost.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


# ------------------------------------------------------------------------------ ladder
P = "inverted-pendulum/hjb"


def test_pendulum_first_mujoco_rung_equals_the_analytic_rollout():
    """The exact twin on RK4 at 1 ms against the analytic RK4 at 1 ms: the same method on
    the same equations, so they differ by accumulated rounding only (measured 4e-16), well
    under 1e-9; the torque never reaches the ctrlrange, so turning it off changes nothing."""
    reduced = run_rung(f"{P}@reduced", 1.0)
    rigid = run_rung(f"{P}@rigid", 1.0)
    c = compare(rigid, reduced, thresholds=1e-9)
    assert c.n_shared_states == 1001
    for s in reduced.state_names:
        assert c[s].max_abs < 1e-9, (s, c[s])
    assert math.isnan(c.time_to_divergence)


def test_limits_rung_equals_the_rigid_rung_when_the_ctrlrange_is_never_reached():
    rigid = run_rung(f"{P}@rigid", 1.0)
    limits = run_rung(f"{P}@limits", 1.0)
    lo, hi = load_model("inverted_pendulum").actuator_ctrlrange[0]
    for r in (rigid, limits):
        ctrl = r.channels["ctrl_applied"][:, 0]
        assert lo < ctrl.min() and ctrl.max() < hi  # strictly inside: no clamping
    assert np.array_equal(rigid.channels["ctrl_applied"], limits.channels["ctrl_applied"])
    assert np.array_equal(rigid.x, limits.x)


def test_rigid_rung_turns_the_limits_off_on_a_copy():
    p = prepare_rung(f"{P}@rigid")
    assert not p.model.actuator_ctrllimited.any()
    assert p.nominal.actuator_ctrllimited.all()
    assert load_model("inverted_pendulum").actuator_ctrllimited.all()
    assert prepare_rung(f"{P}@limits").model.actuator_ctrllimited.all()
    mismatch = prepare_rung(f"{P}@mismatch")
    assert mismatch.model.body("pole").mass[0] == pytest.approx(
        1.15 * mismatch.nominal.body("pole").mass[0]
    )


def test_unknown_rung_lists_the_valid_ones():
    with pytest.raises(KeyError, match=r"unknown rung 'inverted-pendulum/hjb@nope'.*valid rungs"):
        run_rung(f"{P}@nope")
    with pytest.raises(KeyError) as info:
        run_rung("quadrotor/published@limit")
    assert "quadrotor/published@limits" in str(info.value)
    assert all(name in str(info.value) for name in rungs()[0])
    with pytest.raises(KeyError, match="does not apply: no contact"):
        run_rung(f"{P}@contact")


def test_contact_rungs_skipped_exactly_where_no_geom_can_collide():
    found, skipped = rungs()
    for system, scenario in systems().items():
        p = prepare_rung(f"{scenario}@limits")
        has_contact = f"{scenario}@contact" in found
        assert has_contact == (system == "dubins-car")
        assert (collidable_geom_pairs(p.model) > 0) == has_contact, system
        assert has_contact != (f"{scenario}@contact" in skipped)


def test_ladder_of_one_system_is_json_ready_with_a_table():
    r = ladder("inverted-pendulum", quick=True)
    json.dumps(r, allow_nan=False)
    rows = {row["rung"]: row for row in r["systems"]["inverted-pendulum"]["rungs"]}
    assert list(rows) == ["reduced", "rigid", "limits", "contact", "mismatch"]
    assert "skipped" in rows["contact"]
    assert rows["rigid"]["vs_reduced"]["max"] < 1e-9
    assert rows["limits"]["vs_previous"]["max"] == 0.0  # bits: limits that never bind, same path
    # Mass and inertia x1.15 leave m g l / J but not beta / J or 1 / J: a visible difference.
    assert rows["mismatch"]["vs_previous"]["max"] > 1e-3
    assert rows["mismatch"]["observables"]["I_3_73"] != rows["limits"]["observables"]["I_3_73"]
    table = ladder_table(r)
    assert "| contact | skipped: no contact" in table and "| mismatch |" in table
    with pytest.raises(KeyError, match="valid systems"):
        ladder("pendulum")


def test_json_ready_replaces_non_finite_numbers():
    out = json_ready({"a": (np.float64(1.5), math.nan), "b": [math.inf, np.int64(2)]})
    assert out == {"a": [1.5, None], "b": [None, 2]}
