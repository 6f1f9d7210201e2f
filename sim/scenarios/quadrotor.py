"""Quadrotor scenarios of §5.2.4: the published flight controller (thrust PID 5.24-5.25, yaw
SMC 5.28, cascaded SMC Case 1 after 5.31, Table 5.4) from the Table 5.3 initial state, for
the 50 s of Figs 5.6-5.9, on the reduced model and on the rigid-body twin.

- ``quadrotor/published``: as printed; rotor forces of either sign (the reduced model's, and
  the MJCF's wide ctrlrange).
- ``quadrotor/nonnegative-thrust``: the same controller behind fixed-pitch rotors that can
  only push, 0 <= F_i <= F_max (F_max the rotors' ctrlrange, 100 N): its u is replaced by the
  inputs of the clipped forces (``limit_rotor_forces``) before either backend sees it, so
  both backends fly the same limited rotors (MuJoCo's ctrlrange never clamps on top) and
  their difference is again the rigid body's alone. The limits are the twin's, not the
  example's: §5.2.4's reduced model takes rotor forces of either sign, and F_max is read
  from the MJCF (:class:`RotorLimitedControl` wraps the published controller).

Neither is an exact twin: the reduced model drops the gyroscopic coupling, the Euler-angle
kinematics and the body-rate placement of the rotational drag (models/quadrotor/README.md).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from osmc.controllers.base import CompiledController, Controller
from osmc.kernels import LAW, as_law, kernel, vector
from osmc.published import ch5_quadrotor as ch5
from osmc.systems.quadrotor import (
    QuadrotorParameters,
    forces_to_inputs,
    inputs_to_forces,
    mixing,
    unmixing,
)
from sim.adapters.quadrotor import QuadrotorAdapter
from sim.models import load_model
from sim.scenario import Case, Ladder, Scenario, Target, TimestepStudy

__all__ = ["SCENARIOS", "RotorLimitedControl"]

UNITS = {
    **{n: "m" for n in ("x", "y", "z")},
    **{n: "rad" for n in ("theta", "psi", "phi")},
    **{f"{n}_dot": "m/s" for n in ("x", "y", "z")},
    **{f"{n}_dot": "rad/s" for n in ("theta", "psi", "phi")},
    "u1": "m/s^2",
    "u1_d": "m/s^2",
    **{n: "rad/s^2" for n in ("u2", "u3", "u4")},
    **{f"F{i}": "N" for i in range(1, 5)},
    **{f"F{i}_applied": "N" for i in range(1, 5)},
    "s_phi": "rad/s",
    "s1": "-",
    "s2": "-",
}
# Hover at (0, 0, z_d) with yaw phi_d (Table 5.4; osmc.published.ch5_quadrotor's targets),
# the arrow along the body x axis at that yaw.
TARGET = Target(
    lambda p: (0.0, 0.0, p["z_d"], 0.0, 0.0, p["phi_d"], *(0.0,) * 6),
    ("quadrotor",),
    0.1,
    heading=0.4,
)
_TAGS = ("quadrotor", "chapter5", *ch5.FIGURES, "rigid-body")


@kernel(LAW)
def rotor_limited(t, x, p, z, u, g, parts):
    """The inner law (parts[:2], its parameters p[23:], its parts parts[2:]), its rotor
    forces (the inverse of 5.21) clipped to [p[1], p[2]] N, and u the inputs (5.21) of the
    clipped forces; g = (the inner law's, then the applied forces). p = (inner diagnostics,
    lower, upper, the unmixing (4) and mixing (16) parameters, ...)."""
    n_g, lower, upper = int(p[0]), p[1], p[2]
    inner = as_law(parts[0], parts[1])
    inner(t, x, p[23:], z, u, g[:n_g], parts[2:])
    F = g[n_g : n_g + 4]
    inputs_to_forces(u, p[3:7], F)
    for i in range(4):  # np.clip(F, lower, upper): NaN stays NaN
        v = lower if F[i] < lower else F[i]
        F[i] = upper if v > upper else v
    forces_to_inputs(F, p[7:23], u)
    inputs_to_forces(u, p[3:7], F)  # the forces of the inputs the plant receives


class RotorLimitedControl(CompiledController):
    """``inner`` behind rotors whose forces are clipped to [lower, upper] N (kernel
    ``rotor_limited`` around a compiled inner law).

    Returns the inputs (5.21) of the clipped forces; the diagnostics are the inner law's
    (its F1..F4 are the commanded forces) followed by the applied forces F1_applied..F4_applied.
    The inner law is not told (no anti-windup): this is the printed law on real rotors.
    """

    def __init__(
        self,
        inner: Controller,
        params: QuadrotorParameters,
        *,
        lower: float = 0.0,
        upper: float = float("inf"),
    ) -> None:
        if not lower < upper:
            raise ValueError(f"lower={lower!r} N must be below upper={upper!r} N")
        self.inner = inner
        self.params = params
        self.lower, self.upper = float(lower), float(upper)
        self.input_names = inner.input_names
        self.diagnostic_names = (*inner.diagnostic_names, *(f"F{i}_applied" for i in range(1, 5)))
        self.control_dt = inner.control_dt
        inside = inner.compiled()
        if inside is None:
            raise TypeError(f"RotorLimitedControl needs a compiled law, got {type(inner).__name__}")
        head = [len(inner.diagnostic_names), self.lower, self.upper]
        p = vector([*head, *unmixing(params), *mixing(params), *inside.p])
        self._use(rotor_limited, p, inside.z, [*inside.address, *inside.parts])

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.inner.reset(x0, t0)


def _case(plant, params: Mapping[str, float], make: Callable[[], Controller]) -> Case:
    return Case.of(plant, params, make, analytic_method="rk4")


def _published(plant, params: Mapping[str, float]) -> Case:
    return _case(plant, params, ch5.controller_factory(plant, params))


def _nonnegative_thrust(plant, params: Mapping[str, float]) -> Case:
    _, upper = QuadrotorAdapter.rotor_force_range(load_model("quadrotor"))
    published = ch5.controller_factory(plant, params)  # designed once per scenario
    return _case(
        plant,
        params,
        lambda: RotorLimitedControl(published(), plant.params, lower=0.0, upper=upper),
    )


SCENARIOS = (
    Scenario(
        name="quadrotor/published",
        description="§5.2.4: thrust PID, yaw SMC and cascaded SMC (Table 5.4) from the "
        "Table 5.3 initial state, rotor forces of either sign",
        tags=_TAGS,
        model="quadrotor",
        adapter=QuadrotorAdapter,
        build=_published,
        short_duration=5.0,
        parameters=ch5.PARAMETERS,
        units=UNITS,
        target=TARGET,
        clip="overview",
        ladder=Ladder(),
        timestep=TimestepStudy(note="free body: thrust PID, yaw SMC and cascaded SMC of Table 5.4"),
    ),
    Scenario(
        name="quadrotor/nonnegative-thrust",
        description="§5.2.4 controller on fixed-pitch rotors (F_i >= 0, clipped)",
        tags=(*_TAGS, "actuator-limits"),
        model="quadrotor",
        adapter=QuadrotorAdapter,
        build=_nonnegative_thrust,
        short_duration=5.0,  # before the loss of the vehicle at about 6.5 s
        parameters=ch5.PARAMETERS,
        units=UNITS,
        target=TARGET,
    ),
)
