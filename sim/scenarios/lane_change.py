"""Lane-change scenario of §2.7.2: the minimum-energy OSMC steering the bicycle model.

The law is designed on the nominal lateral model (eqs 2.95-2.96) linearised from the
bicycle model whose m, I_z, a, b, g are read from the compiled MJCF; it reads (y_E, eta)
from the bicycle state. The analytic backend integrates the nonlinear bicycle model
(:class:`~osmc.systems.lane_change.LaneChangeVehicle`, RK4 at 1 ms, as the published run);
the MuJoCo backend steps the planar body with the tire law applied at its axles
(:mod:`sim.adapters.lane_change`). Figs 2.9-2.11.
"""

from __future__ import annotations

from collections.abc import Mapping

from osmc.published import ch2_lane_change as ch2
from sim.adapters.lane_change import LaneChangeAdapter
from sim.scenario import Case, Ladder, Scenario, Target, TimestepStudy

__all__ = ["SCENARIOS"]


def _build(plant, params: Mapping[str, float]) -> Case:
    return Case.of(plant, params, ch2.controller_factory(plant, params), analytic_method="rk4")


SCENARIOS = (
    Scenario(
        name="lane-change/min-energy-osmc",
        description="§2.7.2: minimum-energy OSMC lane change y_E 0 -> 5 m in 3 s at 30 m/s, "
        "planar body with the tire law (eqs 2.83-2.92) applied at the axles",
        tags=("lane-change", "chapter2", *ch2.FIGURES, "bicycle-twin"),
        model="lane_change",
        adapter=LaneChangeAdapter,
        build=_build,
        exact_twin=False,  # tire forces held over each physics step: first-order agreement
        parameters=ch2.PARAMETERS,
        units={
            "x_E": "m",
            "y_E": "m",
            "eta": "m/s",
            "theta_r": "rad",
            "U": "m/s",
            "V": "m/s",
            "r": "rad/s",
            "delta": "rad",
            "s": "m/s",
            "phi": "m/s",
            "phi_dot": "m/s^2",
            "u_eq": "rad",
            "u_sw": "rad",
        },
        # The centre y_E_final of the target lane where the manoeuvre ends, t_f at the
        # initial speed from the start (x_E + U t_f), heading along the road.
        target=Target(
            lambda p: (p["x0.x_E"] + p["x0.U"] * p["t_f"], p["y_E_final"], 0.0, p["x0.U"], 0, 0),
            ("cg",),
            0.9,
            heading=4.0,
        ),
        clip="lane",
        ladder=Ladder(
            contact="no scenario drives the wheeled car (models/car) through the lane change "
            "at 30 m/s; the twin is a planar body with the tire law applied at its axles, "
            "no MuJoCo contact"
        ),
        timestep=TimestepStudy(
            horizon=3.0,
            note="tire forces computed once per physics step and held over it (RK4's stages "
            "do not re-evaluate them)",
        ),
    ),
)
