"""Double-integrator scenarios: §2.5.3 (Figs 2.3-2.5) and the discrete ODSMC of §4.2.3."""

from __future__ import annotations

from collections.abc import Mapping

from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch4_discrete as ch4
from sim.adapters.double_integrator import DoubleIntegratorAdapter
from sim.scenario import Case, Ladder, Scenario, Target, TimestepStudy

__all__ = ["SCENARIOS"]

_WHAT = {
    "optimal": "optimal control u = -Kx (eq. 2.54)",
    "smc": "conventional SMC (eq. 2.55)",
    "osmc": "optimal SMC of Table 2.1",
    "osmc_on_surface": "corrected OSMC variant (phi-rate evaluated on s = 0)",
}


def _sec_2_5_3(name: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case.of(
            plant, params, ch2.controller_factory(name, plant, params), make_disturbance=ch2.noise
        )

    return Scenario(
        name=f"double-integrator/{name.replace('_', '-')}",
        description=f"§2.5.3: {_WHAT[name]}, x(0) = (3, 0), band-limited noise |xi| < 15",
        tags=(
            "double-integrator",
            "chapter2",
            *ch2.FIGURES[name],
            "table2.2",
            "table2.3",
            "exact-twin",
        ),
        model="double_integrator",
        adapter=DoubleIntegratorAdapter,
        build=build,
        exact_twin=True,
        observables=ch2.costs,
        parameters=ch2.parameters(name),
        units=UNITS,
        target=TARGET,
        clip="track" if name == "osmc" else None,
        ladder=Ladder() if name == "osmc" else None,
        timestep=_TIMESTEP if name == "osmc" else None,
    )


def _odsmc(i: int) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case.of(
            plant,
            params,
            ch4.controller_factory(plant, params),
            make_disturbance=lambda seed: ch4.disturbance_4_38(),
            analytic_method="exact",
        )

    return Scenario(
        name=f"double-integrator/odsmc-controller{i}",
        description=f"§4.2.3: discrete ODSMC controller {i} of Table 4.1 at "
        f"T = {ch4.CONTROLLERS[i].T} s (zero-order hold), disturbance 4.38",
        tags=("double-integrator", "chapter4", *ch4.FIGURES[i], "table4.1", "exact-twin"),
        model="double_integrator",
        adapter=DoubleIntegratorAdapter,
        build=build,
        exact_twin=True,
        parameters=ch4.parameters(i),
        units=UNITS,
        target=TARGET,
    )


UNITS = {
    "x1": "m",
    "x2": "m/s",
    "u": "m/s^2",
    "xi": "m/s^2",
    "s": "m/s",
    "phi": "m/s",
    "phi_dot": "m/s^2",
    "u_eq": "m/s^2",
    "u_sw": "m/s^2",
    "d_hat": "m/s^2",
}
# x = 0: the block at rest at the origin (every chapter 2 and 4 law regulates to it). Each
# target's radius is a little larger than the body part its marker sits in, so that it
# shows around the system once the system is on target.
TARGET = Target(lambda p: (0.0, 0.0), ("block_center",), 0.12)
_TIMESTEP = TimestepStudy(
    note="OSMC of Table 2.1 with band-limited noise; RK4 integrates the held motion (a "
    "quadratic in t) exactly"
)
SCENARIOS = (
    *(_sec_2_5_3(n) for n in ch2.CONTROLLERS),
    *(_odsmc(i) for i in sorted(ch4.CONTROLLERS)),
)
