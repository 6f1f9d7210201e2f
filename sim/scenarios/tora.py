"""TORA scenarios of §5.2.3: the published cascade SMC (Table 5.2), the text's own gain
formula, and the corrected design (true sliding poles placed); the example, its parameters
and its controller factory: :mod:`osmc.published.ch5_tora`."""

from __future__ import annotations

from collections.abc import Mapping

from osmc.published import ch5_tora as ch5
from sim.adapters.tora import ToraAdapter
from sim.scenario import Case, Ladder, Scenario, Target, TimestepStudy

__all__ = ["SCENARIOS"]

_WHAT = {
    "published": "cascaded SMC with Table 5.2 (M = 5, c = 21.75, 22.25, 8)",
    "text_gain": "Table 5.2 surface with the text's state-dependent gain M(x)",
    "corrected": "corrected surface (true sliding poles -2, -0.15 +- 1j) and M(x)",
}


def _scenario(variant: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case.of(
            plant, params, ch5.controller_factory(variant, plant, params), analytic_method="rk4"
        )

    return Scenario(
        name=f"tora/{variant.replace('_', '-')}",
        description=f"§5.2.3: {_WHAT[variant]}, Table 5.1 initial state",
        tags=("tora", "chapter5", *ch5.FIGURES[variant], "exact-twin"),
        model="tora",
        adapter=ToraAdapter,
        build=build,
        exact_twin=True,
        parameters=ch5.parameters(variant),
        units=UNITS,
        # x = 0: the platform at the spring's rest position, the rotor at angle 0 (eq. 5.17).
        target=Target(lambda p: (0.0, 0.0, 0.0, 0.0), ("platform", "rotor_com"), 0.09),
        clip="oblique" if variant == "corrected" else None,
        ladder=Ladder() if variant == "published" else None,
        timestep=_TIMESTEP if variant == "corrected" else None,
    )


UNITS = {
    "z1": "m",
    "z2": "m/s",
    "theta1": "rad",
    "theta2": "rad/s",
    "v": "N m",
    "w_z": "m/s^2",
    "w_theta": "rad/s^2",
    "s": "-",
    "u_eq": "N m",
    "u_sw": "N m",
    "u_cascade": "N m",
    "M": "N m",
}
_TIMESTEP = TimestepStudy(note="corrected cascade SMC (sign(s): a discontinuous law)")


SCENARIOS = tuple(_scenario(v) for v in ch5.VARIANTS)
