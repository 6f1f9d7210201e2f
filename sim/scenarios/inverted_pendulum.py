"""Inverted-pendulum scenarios of §3.6: OSMC with the HJB series, CLF and SDRE surfaces."""

from __future__ import annotations

from osmc.metrics import quadratic_cost, settling_time
from osmc.published import ch3_inverted_pendulum as ch3
from sim.adapters.inverted_pendulum import InvertedPendulumAdapter
from sim.scenario import Case, Scenario

__all__ = ["SCENARIOS", "cost"]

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


def _scenario(approach: str) -> Scenario:
    def build(plant) -> Case:
        return Case(
            plant=plant,
            make_controller=lambda: ch3.controller(approach, plant),
            x0=ch3.X0,
            duration=ch3.DURATION,
            control_dt=ch3.CONTROL_DT,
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
    )


SCENARIOS = tuple(_scenario(a) for a in ch3.APPROACHES)
