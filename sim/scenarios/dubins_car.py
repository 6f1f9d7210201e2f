"""Dubins-car scenarios of §5.3.3 on the wheeled car: the published two-stage chained-form
SMC (Table 5.5) and the corrected single-interval variant.

The controllers are built from the reduced plant read from the compiled model (the
wheelbase enters the chained-form transformation and the input change); both start the
car at rest at (x, y, theta, phi) = (3, 1, 0, 0) and run 8 s at a 1 ms control period.
The twin is not exact: eq. 5.36 is the no-slip, instant-speed limit of the wheeled car;
:mod:`sim.study.car_twin` measures what separates them.
"""

from __future__ import annotations

from collections.abc import Mapping

from osmc.published import ch5_dubins_car as ch5
from sim.adapters.car import CarAdapter
from sim.scenario import Case, Ladder, Scenario, Target, TimestepStudy

__all__ = ["SCENARIOS"]

_WHAT = {
    "published": "two-stage chained-form SMC with Table 5.5 as printed (Delta = 2 s, T = 4 s)",
    "single_interval": "corrected variant: Table 5.5 gains, Delta = T = 4 s, negative powers "
    "floored for the 1 ms period",
}


def _scenario(variant: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case.of(
            plant, params, ch5.controller_factory(variant, plant, params), analytic_method="rk4"
        )

    return Scenario(
        name=f"dubins-car/{variant.replace('_', '-')}",
        description=f"§5.3.3: {_WHAT[variant]}, from rest at (3, 1, 0, 0)",
        tags=("dubins-car", "chapter5", *ch5.FIGURES[variant]),
        model="car",
        adapter=CarAdapter,
        build=build,
        short_duration=1.0,
        parameters=ch5.parameters(variant),
        units=UNITS,
        # The origin, heading 0, the wheels straight (the chained-form SMC's goal, §5.3.3).
        target=Target(lambda p: (0.0, 0.0, 0.0, 0.0), ("rear_axle",), 0.08, heading=0.8),
        clip="oblique" if variant == "published" else None,
        ladder=_LADDER if variant == "published" else None,
        timestep=_TIMESTEP if variant == "single_interval" else None,
    )


UNITS = {
    "x": "m",
    "y": "m",
    "theta": "rad",
    "phi": "rad",
    "v1": "m/s",
    "v2": "rad/s",
    "s1": "-",
    "s2": "-",
}
# The only twin with contacts, and no contact-free variant: its wheels carry it. Its rigid
# and limits rungs run the wheeled car with MuJoCo's noslip solver (the closest the model
# allows to its no-slip ideal); its contact rung is MuJoCo's own soft contact (noslip off).
_LADDER = Ladder(noslip=True, contact=None)
_TIMESTEP = TimestepStudy(
    horizon=1.0,
    quick_horizon=0.25,
    timesteps=(5e-4, 2.5e-4, 1.25e-4),
    quick_timesteps=(5e-4, 2.5e-4, 1.25e-4),
    note="wheeled car in contact; h <= 0.5 ms keeps the contacts' solref time constant "
    "(1 ms) above MuJoCo's 2 h floor; the chained-form law switches on sign(s2) "
    "(a discontinuous law) and has fractional powers",
)
SCENARIOS = tuple(_scenario(v) for v in ch5.VARIANTS)
