"""Lane-change scenario of §2.7.2: the minimum-energy OSMC steering the bicycle model.

The law is designed on the nominal lateral model (eqs 2.95-2.96) linearised from the
bicycle model whose m, I_z, a, b, g are read from the compiled MJCF; it reads (y_E, eta)
from the bicycle state. The analytic backend integrates the nonlinear bicycle model
(:class:`~osmc.systems.lane_change.LaneChangeVehicle`, RK4 at 1 ms, as the published run);
the MuJoCo backend steps the planar body with the tire law applied at its axles
(:mod:`sim.adapters.lane_change`). Figs 2.9-2.11.
"""

from __future__ import annotations

from osmc.published import ch2_lane_change as ch2
from sim.adapters.lane_change import LaneChangeAdapter
from sim.scenario import Case, Scenario

__all__ = ["SCENARIOS"]


def _build(plant) -> Case:
    designed = ch2.design(plant)
    return Case(
        plant=plant,
        make_controller=lambda: ch2.controller(plant, designed),
        x0=tuple(float(v) for v in plant.operating_point()),
        duration=ch2.T_FINAL,
        control_dt=ch2.CONTROL_DT,
        analytic_method="rk4",
    )


SCENARIOS = (
    Scenario(
        name="lane-change/min-energy-osmc",
        description="§2.7.2: minimum-energy OSMC lane change y_E 0 -> 5 m in 3 s at 30 m/s, "
        "planar body with the tire law (eqs 2.83-2.92) applied at the axles",
        tags=("lane-change", "chapter2", "fig2.9", "fig2.10", "fig2.11", "bicycle-twin"),
        model="lane_change",
        adapter=LaneChangeAdapter,
        build=_build,
        exact_twin=False,  # tire forces held over each physics step: first-order agreement
    ),
)
