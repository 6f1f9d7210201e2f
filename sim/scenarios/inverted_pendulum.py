"""Inverted-pendulum scenarios of §3.6: OSMC with the HJB series, CLF and SDRE surfaces;
the example, its parameters and its controller factory:
:mod:`osmc.published.ch3_inverted_pendulum`."""

from __future__ import annotations

from collections.abc import Mapping

from osmc.published import ch3_inverted_pendulum as ch3
from sim.adapters.inverted_pendulum import InvertedPendulumAdapter
from sim.scenario import Case, Ladder, Scenario, Target, TimestepStudy

__all__ = ["SCENARIOS"]

_WHAT = {
    "hjb": "HJB power series of order 5 (eqs 3.88-3.94)",
    "clf": "control Lyapunov function with Sontag's formula (eqs 3.95-3.100)",
    "sdre": "state-dependent Riccati equation solved online (eqs 3.101-3.104)",
}


def _scenario(approach: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case.of(
            plant,
            params,
            ch3.controller_factory(approach, plant, params),
            make_disturbance=lambda seed: ch3.disturbance(seed, plant),
            analytic_method="rk4",
        )

    return Scenario(
        name=f"inverted-pendulum/{approach}",
        description=f"§3.6: OSMC with the {_WHAT[approach]}, x(0) = (pi/2, 0), noise |d| < 0.05",
        tags=("inverted-pendulum", "chapter3", *ch3.FIGURES[approach], "exact-twin"),
        model="inverted_pendulum",
        adapter=InvertedPendulumAdapter,
        build=build,
        exact_twin=True,
        observables=ch3.costs,
        parameters=ch3.PARAMETERS,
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
