"""TORA scenarios of §5.2.3: the published cascade SMC (Table 5.2), the text's own gain
formula, and the corrected design (true sliding poles placed)."""

from __future__ import annotations

from osmc.published import ch5_tora as ch5
from sim.adapters.tora import ToraAdapter
from sim.scenario import Case, Scenario

__all__ = ["SCENARIOS"]

_WHAT = {
    "published": "cascaded SMC with Table 5.2 (M = 5, c = 21.75, 22.25, 8)",
    "text_gain": "Table 5.2 surface with the text's state-dependent gain M(x)",
    "corrected": "corrected surface (true sliding poles -2, -0.15 +- 1j) and M(x)",
}


def _scenario(variant: str) -> Scenario:
    def build(plant) -> Case:
        return Case(
            plant=plant,
            make_controller=lambda: ch5.controller(variant, plant.params),
            x0=ch5.TABLE_5_1_X0,
            duration=ch5.FIGURE_DURATION,
            control_dt=ch5.CONTROL_DT,
            analytic_method="rk4",
        )

    return Scenario(
        name=f"tora/{variant.replace('_', '-')}",
        description=f"§5.2.3: {_WHAT[variant]}, Table 5.1 initial state",
        tags=("tora", "chapter5", "fig5.3", "fig5.4", "exact-twin"),
        model="tora",
        adapter=ToraAdapter,
        build=build,
        exact_twin=True,
    )


SCENARIOS = tuple(_scenario(v) for v in ch5.VARIANTS)
