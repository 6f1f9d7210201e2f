"""Double-integrator scenarios: §2.5.3 (Figs 2.3-2.5) and the discrete ODSMC of §4.2.3."""

from __future__ import annotations

from osmc.controllers.discrete_sliding_mode import ReachingLawDiscreteSMC
from osmc.metrics import quadratic_cost
from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch4_discrete as ch4
from sim.adapters.double_integrator import DoubleIntegratorAdapter
from sim.scenario import Case, Scenario

__all__ = ["SCENARIOS", "costs"]

_FIG = {"optimal": "fig2.3", "smc": "fig2.4", "osmc": "fig2.5", "osmc_on_surface": "fig2.5"}
_WHAT = {
    "optimal": "optimal control u = -Kx (eq. 2.54)",
    "smc": "conventional SMC (eq. 2.55)",
    "osmc": "optimal SMC of Table 2.1",
    "osmc_on_surface": "corrected OSMC variant (phi-rate evaluated on s = 0)",
}


def costs(rollout) -> dict[str, float]:
    """I1 and I2 of eqs 2.56-2.57 (with the 1/2; I2 over [10, 20] s) as far as the run goes."""
    end = min(ch2.DURATION, float(rollout.t[-1]))
    out = {"I1": 0.5 * quadratic_cost(rollout, ch2.Q_2_53, ch2.R_2_53, t_end=end)}
    if end > ch2.I2_START:
        out["I2"] = 0.5 * quadratic_cost(rollout, ch2.Q_2_53, t_start=ch2.I2_START, t_end=end)
    return out


def _sec_2_5_3(name: str) -> Scenario:
    def build(plant) -> Case:
        return Case(
            plant=plant,
            make_controller=lambda: ch2.controllers()[name],
            x0=ch2.X0,
            duration=ch2.DURATION,
            control_dt=ch2.CONTROL_DT,
            make_disturbance=ch2.noise,
        )

    return Scenario(
        name=f"double-integrator/{name.replace('_', '-')}",
        description=f"§2.5.3: {_WHAT[name]}, x(0) = (3, 0), band-limited noise |xi| < 15",
        tags=("double-integrator", "chapter2", _FIG[name], "table2.2", "table2.3", "exact-twin"),
        model="double_integrator",
        adapter=DoubleIntegratorAdapter,
        build=build,
        exact_twin=True,
        observables=costs,
    )


def _odsmc(i: int) -> Scenario:
    spec = ch4.CONTROLLERS[i]

    def build(plant) -> Case:
        return Case(
            plant=plant,
            make_controller=lambda: ReachingLawDiscreteSMC.from_design(ch4.table_4_1_design(i)),
            x0=ch4.X0_4_35,
            duration=ch4.DURATION_FIGS_4_1_TO_4_9,
            control_dt=spec.T,
            make_disturbance=lambda seed: ch4.disturbance_4_38(),
            analytic_method="exact",
        )

    figs = tuple(f"fig4.{n}" for n in ch4.FIGS_BY_CONTROLLER[i])
    return Scenario(
        name=f"double-integrator/odsmc-controller{i}",
        description=f"§4.2.3: discrete ODSMC controller {i} of Table 4.1 at T = {spec.T} s "
        "(zero-order hold), disturbance 4.38",
        tags=("double-integrator", "chapter4", *figs, "table4.1", "exact-twin"),
        model="double_integrator",
        adapter=DoubleIntegratorAdapter,
        build=build,
        exact_twin=True,
    )


SCENARIOS = (
    *(_sec_2_5_3(n) for n in ch2.CONTROLLERS),
    *(_odsmc(i) for i in sorted(ch4.CONTROLLERS)),
)
