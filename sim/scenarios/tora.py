"""TORA scenarios of §5.2.3: the published cascade SMC (Table 5.2), the text's own gain
formula, and the corrected design (true sliding poles placed)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from osmc.controllers.cascade_sliding_mode import CascadeSlidingModeControl
from osmc.design.cascade import CascadeSMCDesign, cascade_smc_design, surface_for_sliding_poles
from osmc.published import ch5_tora as ch5
from osmc.systems.tora import ToraCascadeForm, ToraParameters, ToraPlant, ToraTransformation
from sim.adapters.tora import ToraAdapter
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

__all__ = ["SCENARIOS", "design", "parameters"]

_WHAT = {
    "published": "cascaded SMC with Table 5.2 (M = 5, c = 21.75, 22.25, 8)",
    "text_gain": "Table 5.2 surface with the text's state-dependent gain M(x)",
    "corrected": "corrected surface (true sliding poles -2, -0.15 +- 1j) and M(x)",
}
_STATES = ToraPlant.state_names


def parameters(variant: str) -> dict[str, Parameter]:
    """The parameters of ``variant``: x0, duration, control_dt, rho and lambda of Table 5.2;
    the published variant also its constant switching gain M and surface c1..c3 (the
    others compute M(x); the corrected one places its surface's poles)."""
    t = ch5.TABLE_5_2
    out = {
        **state_parameters(_STATES, ch5.TABLE_5_1_X0),
        "duration": Parameter(ch5.FIGURE_DURATION, "s", "simulated time"),
        "control_dt": Parameter(ch5.CONTROL_DT, "s", "control period (u held over it)"),
        "rho": Parameter(t["rho"], "", "reaching margin rho of the switching gain"),
        "lam": Parameter(t["lam"], "", "proportional reaching gain lambda"),
    }
    if variant == "published":
        out["M"] = Parameter(t["M"], "", "constant switching gain (Table 5.2)")
    if variant in ("published", "text_gain"):
        for i, c in enumerate(t["c"], start=1):
            out[f"c{i}"] = Parameter(c, "", f"surface coefficient c{i} (Table 5.2)")
    return out


def design(variant: str, tora: ToraParameters, params: Mapping[str, float]) -> CascadeSMCDesign:
    """``ch5.design(variant, tora)`` with the scenario's parameter values."""
    form = ToraCascadeForm(tora, fictitious_gain=ch5.FICTITIOUS_GAIN)
    common = {
        "samples": ch5._design_samples(tora),
        "x3_box": [2.0 * math.pi],
        "lam": params["lam"],
        "rho": params["rho"],
    }
    if variant == "corrected":
        c = surface_for_sliding_poles(form, ch5.CORRECTED_POLES)
        return cascade_smc_design(
            form,
            c,
            M=None,
            bounds=ch5.text_bounds(corrected=True, params=tora),
            sliding_check="actual",
            **common,
        )
    if variant not in ("published", "text_gain"):
        raise ValueError(f"variant must be one of {ch5.VARIANTS}, got {variant!r}")
    return cascade_smc_design(
        form,
        (params["c1"], params["c2"], params["c3"]),
        M=params["M"] if variant == "published" else None,
        bounds=ch5.text_bounds(params=tora),
        **common,
    )


def _scenario(variant: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        tora = plant.params
        designed = design(variant, tora, params)
        form = ToraCascadeForm(tora, fictitious_gain=ch5.FICTITIOUS_GAIN)
        return Case(
            plant=plant,
            make_controller=lambda: CascadeSlidingModeControl(
                designed, form, ToraTransformation(tora), input_names=("v",)
            ),
            x0=initial_state(params, _STATES),
            duration=params["duration"],
            control_dt=params["control_dt"],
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
        parameters=parameters(variant),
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
