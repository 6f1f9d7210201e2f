"""Double-integrator scenarios: §2.5.3 (Figs 2.3-2.5) and the discrete ODSMC of §4.2.3."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from osmc.controllers.base import Controller
from osmc.controllers.discrete_sliding_mode import ReachingLawDiscreteSMC
from osmc.controllers.sliding_mode import LinearForm, LinearSurfaceRate, SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.design.lqr import lqr
from osmc.design.odsmc import odsmc_rate_bounded, sampled_pair
from osmc.design.osmc_lqr import on_surface_rate_gains, osmc_lqr
from osmc.metrics import quadratic_cost
from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch4_discrete as ch4
from sim.adapters.double_integrator import DoubleIntegratorAdapter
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

__all__ = ["SCENARIOS", "controller_2_5_3", "costs"]

_STATES = ("x1", "x2")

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


def _weights(q11: float, q22: float, r: float) -> dict[str, Parameter]:
    return {
        "Q11": Parameter(q11, "", "state weight on x1^2 of the design's cost"),
        "Q22": Parameter(q22, "", "state weight on x2^2 of the design's cost"),
        "R": Parameter(r, "", "control weight on u^2 of the design's cost"),
    }


def _parameters_2_5_3(name: str) -> dict[str, Parameter]:
    out = {
        **state_parameters(_STATES, ch2.X0),
        "duration": Parameter(ch2.DURATION, "s", "simulated time"),
        "control_dt": Parameter(ch2.CONTROL_DT, "s", "control period (u held over it)"),
    }
    q = np.diag(ch2.Q_2_53)
    weights = _weights(float(q[0]), float(q[1]), float(ch2.R_2_53[0, 0]))
    if name == "optimal":
        return {**out, **weights}
    if name == "smc":
        return {
            **out,
            "M": Parameter(ch2.SMC_M, "", "switching gain of eq. 2.55"),
            "epsilon": Parameter(ch2.EPSILON, "", "boundary layer of sigma_eps"),
            "c1": Parameter(ch2.SMC_C[0], "1/s", "surface s = c1 x1 + x2"),
        }
    return {
        **out,
        "M": Parameter(ch2.OSMC_M, "", "switching gain (Table 2.1), a design input of k1..k3"),
        "epsilon": Parameter(ch2.EPSILON, "", "boundary layer"),
        **weights,
    }


def controller_2_5_3(name: str, plant, params: Mapping[str, float]):
    """A factory of fresh §2.5.3 controllers ``name`` (one of ``ch2.CONTROLLERS``) designed
    on ``plant`` with the parameter values ``params`` (every name the scenario declares);
    at the defaults, the laws of ``ch2.controllers()``."""
    A, B, _ = plant.matrices()
    Q = np.diag([params["Q11"], params["Q22"]]) if "Q11" in params else None
    if name == "optimal":
        K = lqr(A, B, Q, np.array([[params["R"]]])).K
        return lambda: LinearStateFeedback(K)

    def sliding(C, CB, M, epsilon, rate) -> Controller:
        C = np.asarray(C, dtype=float)
        return SlidingModeControl(
            C=C, CB=CB, drift=LinearForm(C @ A), M=M, epsilon=epsilon, surface_rate=rate
        )

    eps = params["epsilon"]
    if name == "smc":
        C = np.array([params["c1"], ch2.SMC_C[1]])
        CB = float(C @ B[:, 0])
        return lambda: sliding(C, CB, params["M"], eps, None)
    d = osmc_lqr(
        A,
        B,
        ch2.OSMC_C,
        M=params["M"],
        epsilon=eps,
        Q=Q,
        R=params["R"],
        disturbance_bound=ch2.NOISE_BOUND,
    )
    k = d.k if name == "osmc" else on_surface_rate_gains(d)
    return lambda: sliding(d.C, d.CB, d.M, eps, LinearSurfaceRate(k))


def _sec_2_5_3(name: str) -> Scenario:
    def build(plant, params: Mapping[str, float]) -> Case:
        return Case(
            plant=plant,
            make_controller=controller_2_5_3(name, plant, params),
            x0=initial_state(params, _STATES),
            duration=params["duration"],
            control_dt=params["control_dt"],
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
        parameters=_parameters_2_5_3(name),
        units=UNITS,
        target=TARGET,
        clip="track" if name == "osmc" else None,
        ladder=Ladder() if name == "osmc" else None,
        timestep=_TIMESTEP if name == "osmc" else None,
    )


def _odsmc_parameters(i: int) -> dict[str, Parameter]:
    spec = ch4.CONTROLLERS[i]
    q = np.diag(ch4.Q_4_40)
    return {
        **state_parameters(_STATES, ch4.X0_4_35),
        "duration": Parameter(ch4.DURATION_FIGS_4_1_TO_4_9, "s", "simulated time"),
        "control_dt": Parameter(spec.T, "s", "sampling period T: the law is designed for it"),
        "r": Parameter(spec.r, "", "reaching-law rate, 0 < r < 1"),
        "epsilon": Parameter(spec.epsilon, "", "switching gain eps (eps T sign(s))"),
        "c1": Parameter(spec.C[0], "", "surface s = c1 x1 + c2 x2"),
        "c2": Parameter(spec.C[1], "", "surface s = c1 x1 + c2 x2"),
        "Q11": Parameter(float(q[0]), "", "state weight on x1^2 (eq. 4.40)"),
        "Q22": Parameter(float(q[1]), "", "state weight on x2^2 (eq. 4.40)"),
    }


def _odsmc_design(plant, params: Mapping[str, float]):
    """``ch4.table_4_1_design`` with the scenario's parameters, on ``plant``."""
    T = params["control_dt"]
    F, G, _ = sampled_pair(plant, T)
    return odsmc_rate_bounded(
        F,
        G,
        (params["c1"], params["c2"]),
        T=T,
        r=params["r"],
        epsilon=params["epsilon"],
        delta_d=ch4.DELTA_D_4_39,
        Q=np.diag([params["Q11"], params["Q22"]]),
    )


def _odsmc(i: int) -> Scenario:
    spec = ch4.CONTROLLERS[i]

    def build(plant, params: Mapping[str, float]) -> Case:
        design = _odsmc_design(plant, params)
        return Case(
            plant=plant,
            make_controller=lambda: ReachingLawDiscreteSMC.from_design(design),
            x0=initial_state(params, _STATES),
            duration=params["duration"],
            control_dt=params["control_dt"],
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
        parameters=_odsmc_parameters(i),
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
