"""Inverted-pendulum scenarios of §3.6: OSMC with the HJB series, CLF and SDRE surfaces."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from osmc.controllers.nonlinear_surface import (
    HjbSeriesSurfaceRate,
    SdreSurfaceRate,
    SontagSurfaceRate,
    nonlinear_sliding_mode,
)
from osmc.controllers.sliding_mode import SlidingModeControl
from osmc.design.clf import osmc_clf
from osmc.design.hjb_series import osmc_hjb_series
from osmc.design.nonlinear_osmc import nonlinear_osmc_problem
from osmc.design.sdre import osmc_sdre
from osmc.metrics import quadratic_cost, settling_time
from osmc.published import ch3_inverted_pendulum as ch3
from sim.adapters.inverted_pendulum import InvertedPendulumAdapter
from sim.scenario import (
    Case,
    Ladder,
    Parameter,
    Scenario,
    Target,
    TimestepStudy,
    initial_state,
    state_parameters,
)

__all__ = ["PARAMETERS", "SCENARIOS", "controller_factory", "cost"]

_STATES = ("x1", "x2")
_Q = np.diag(ch3.Q)
PARAMETERS = {
    **state_parameters(_STATES, ch3.X0, ("rad", "rad/s")),
    "duration": Parameter(ch3.DURATION, "s", "simulated time"),
    "control_dt": Parameter(ch3.CONTROL_DT, "s", "control period (u held over it)"),
    "M": Parameter(ch3.M, "", "switching gain (l. 3743)"),
    "epsilon": Parameter(ch3.EPSILON, "", "boundary layer (l. 3743)"),
    "c1": Parameter(ch3.C1, "", "surface s = c1 x1 + x2 + phi (3.74)"),
    "Q11": Parameter(float(_Q[0]), "", "weight on x1^2 of the cost (3.73)"),
    "Q22": Parameter(float(_Q[1]), "", "weight on x2^2 of the cost (3.73)"),
}

_FIGS = {"hjb": (3, 4, 5, 6), "clf": (7, 8, 9, 10), "sdre": (11, 12, 13, 14)}
_WHAT = {
    "hjb": "HJB power series of order 5 (eqs 3.88-3.94)",
    "clf": "control Lyapunov function with Sontag's formula (eqs 3.95-3.100)",
    "sdre": "state-dependent Riccati equation solved online (eqs 3.101-3.104)",
}


def cost(rollout) -> dict[str, float]:
    """The cost of eq. 3.73, ∫ (x1^2 + 10 x2^2 + u^2) dt, and the settling time of x1 into
    |x1| <= 0.05 rad."""
    return {
        "I_3_73": quadratic_cost(rollout, ch3.Q, [[1.0]]),
        "x1_settling": settling_time(rollout.t, rollout.x[:, 0], band=0.05),
    }


def controller_factory(
    approach: str, pendulum, params: Mapping[str, float]
) -> Callable[[], SlidingModeControl]:
    """Fresh §3.6 controllers of ``approach`` designed on ``pendulum`` with the parameter
    values ``params`` (:data:`PARAMETERS`' names); at the defaults, ``ch3.controller``."""
    problem = nonlinear_osmc_problem(
        pendulum,
        c=[params["c1"]],
        M=params["M"],
        epsilon=params["epsilon"],
        Q=np.diag([params["Q11"], params["Q22"]]),
        xi_bound=pendulum.xi_from_torque(ch3.D_BOUND),
    )
    if approach == "hjb":
        hjb = osmc_hjb_series(problem, ch3.HJB_ORDER)
        return lambda: nonlinear_sliding_mode(problem, HjbSeriesSurfaceRate(hjb))
    if approach == "clf":
        clf = osmc_clf(problem, ch3.H, ch3.P33)
        return lambda: nonlinear_sliding_mode(problem, SontagSurfaceRate(clf))
    if approach == "sdre":
        sdre = osmc_sdre(problem)
        return lambda: nonlinear_sliding_mode(problem, SdreSurfaceRate(sdre))
    raise ValueError(f"approach must be one of {ch3.APPROACHES}, got {approach!r}")


def _scenario(approach: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case(
            plant=plant,
            make_controller=controller_factory(approach, plant, params),
            x0=initial_state(params, _STATES),
            duration=params["duration"],
            control_dt=params["control_dt"],
            make_disturbance=lambda seed: ch3.disturbance(seed, plant),
            analytic_method="rk4",
        )

    figs = (*(f"fig3.{n}" for n in _FIGS[approach]), "fig3.15")
    return Scenario(
        name=f"inverted-pendulum/{approach}",
        description=f"§3.6: OSMC with the {_WHAT[approach]}, x(0) = (pi/2, 0), noise |d| < 0.05",
        tags=("inverted-pendulum", "chapter3", *figs, "exact-twin"),
        model="inverted_pendulum",
        adapter=InvertedPendulumAdapter,
        build=build,
        exact_twin=True,
        observables=cost,
        parameters=PARAMETERS,
        units=UNITS,
        # x = 0: upright (hinge angle 0, eq. 3.70) at rest: the tip straight above the hinge.
        target=Target(lambda p: (0.0, 0.0), ("tip",), 0.018),
        clip="side" if approach == "hjb" else None,
        ladder=Ladder() if approach == "hjb" else None,
        timestep=_TIMESTEP if approach == "hjb" else None,
    )


UNITS = {
    "x1": "rad",
    "x2": "rad/s",
    "u": "rad/s^2",
    "xi": "rad/s^2",
    "d": "N m",
    "s": "rad/s",
    "phi": "rad/s",
    "phi_dot": "rad/s^2",
    "u_eq": "rad/s^2",
    "u_sw": "rad/s^2",
}
_TIMESTEP = TimestepStudy(
    note="OSMC with the HJB series surface (boundary layer, smooth in the state) and noise"
)
SCENARIOS = tuple(_scenario(a) for a in ch3.APPROACHES)
