"""PID on one output with a rate-bounded actuator command (eqs 5.24-5.25, 5.27).

The law (written for the quadrotor's thrust, usable for any scalar output y with rate y')::

    u_d  = [kp (r - y) + ki ∫(r - y) dt - kd y' + feedforward] / gain(x)        (5.24)
    u'   = k sat( [k0 ∫(u_d - u) dt + k1 (u_d - u)] / eps )                      (5.25)
    u(0) = u_d(0)      (l. 6364: no reaching phase)

so that |u'| <= k (5.27). For the quadrotor's altitude y = z, r = z_d, feedforward = g and
gain(x) = cos(theta) cos(psi).

Sampled-data implementation (the continuous-time text leaves it open): the three internal
states (∫(r - y), ∫(u_d - u) and u itself) are advanced by forward Euler from the previous
control instant, with the integrands and u' computed there; the command u held over
[t_k, t_k+1) is u_k. The difference from the continuous law is O(control_dt) and |u'| <= k
holds exactly (|u_{k+1} - u_k| <= k h).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numba import types as nt

from osmc.controllers.base import CompiledController
from osmc.controllers.sliding_mode import Part
from osmc.design.checks import check_finite, check_positive
from osmc.kernels import F8, LAW, VEC, address, as_part, entry, kernel, vector
from osmc.signals import sat

__all__ = ["RateBoundedPid", "RateBoundedPidDesign", "rate_bounded_pid_design"]


@dataclass(frozen=True)
class RateBoundedPidDesign:
    """Gains of eqs 5.24-5.25 and the poles they give.

    Attributes:
        kp, ki, kd: PID gains on the output error (kz1, kz2, kz3 of 5.24), 1/s^2, 1/s^3, 1/s.
        rate_bound: k of 5.25, the bound on |u'| (units of u per second).
        k0, k1: integral and proportional gains of the rate loop (1/s, 1).
        epsilon: eps of 5.25, the linear band of sat (units of u per second times 1/k).
        reference: r, the set point of the output.
        feedforward: added to the PID sum before the division by gain(x) (g for the thrust).
        output_poles: roots of s^3 + kd s^2 + kp s + ki, the output loop for u = u_d and
            gain = 1 (linear regime of 5.24 on a double integrator y'' = u - feedforward).
        rate_loop_poles: roots of s^2 + (k k1/eps) s + k k0/eps, the tracking loop
            u -> u_d inside the linear band of sat.
    """

    kp: float
    ki: float
    kd: float
    rate_bound: float
    k0: float
    k1: float
    epsilon: float
    reference: float
    feedforward: float
    output_poles: np.ndarray
    rate_loop_poles: np.ndarray


def rate_bounded_pid_design(
    *,
    kp: float,
    ki: float,
    kd: float,
    rate_bound: float,
    k0: float,
    k1: float,
    epsilon: float,
    reference: float = 0.0,
    feedforward: float = 0.0,
) -> RateBoundedPidDesign:
    """Check the gains of eqs 5.24-5.25 (all > 0, l. 6353) and compute the linear-regime
    poles. Refuses gains whose output loop s^3 + kd s^2 + kp s + ki is not Hurwitz
    (Routh: kd kp > ki)."""
    gains = {
        "kp": kp,
        "ki": ki,
        "kd": kd,
        "rate_bound": rate_bound,
        "k0": k0,
        "k1": k1,
        "epsilon": epsilon,
    }
    for name, value in gains.items():
        check_positive(name, value)
    check_finite("reference", reference)
    check_finite("feedforward", feedforward)
    if not kd * kp > ki:
        raise ValueError(
            f"kd * kp = {kd * kp!r} must exceed ki = {ki!r} for the PID loop "
            "s^3 + kd s^2 + kp s + ki to be Hurwitz"
        )
    output_poles = np.roots([1.0, kd, kp, ki])
    rate_loop_poles = np.roots([1.0, rate_bound * k1 / epsilon, rate_bound * k0 / epsilon])
    return RateBoundedPidDesign(
        kp=float(kp),
        ki=float(ki),
        kd=float(kd),
        rate_bound=float(rate_bound),
        k0=float(k0),
        k1=float(k1),
        epsilon=float(epsilon),
        reference=float(reference),
        feedforward=float(feedforward),
        output_poles=output_poles,
        rate_loop_poles=rate_loop_poles,
    )


@kernel(F8(VEC, F8, F8, VEC), inline=True)
def desired(x, i, gain, p):
    """u_d of eq. 5.24: [kp (r - y) + ki i - kd y' + feedforward] / gain; p = (kp, ki,
    kd, r, feedforward, k0, k1, epsilon, k, output index, rate index, gain part?)."""
    kp, ki, kd, r, ff = p[0], p[1], p[2], p[3], p[4]
    y, y_rate = x[int(p[9])], x[int(p[10])]
    return (kp * (r - y) + ki * i - kd * y_rate + ff) / gain


@kernel(nt.void(F8, VEC, F8, VEC, VEC, VEC, VEC), inline=True)
def pid_step(t, x, gain, p, z, u, g):
    """One sample of 5.24-5.25 with gain(x) given: z = (u, ∫(r - y), ∫(u_d - u), t_prev,
    previous output error, previous tracking error, previous u'), advanced by forward Euler
    (module docstring); u = (u,), g = (u_d, u', ∫(r - y), ∫(u_d - u))."""
    h = t - z[3]
    oei = z[1] = z[1] + h * z[4]
    tei = z[2] = z[2] + h * z[5]
    u_now = z[0] = z[0] + h * z[6]
    output_error = p[3] - x[int(p[9])]
    u_d = desired(x, oei, gain, p)
    tracking_error = u_d - u_now
    k0, k1, eps, rate_bound = p[5], p[6], p[7], p[8]
    u_dot = rate_bound * sat((k0 * tei + k1 * tracking_error) / eps)
    z[3], z[4], z[5], z[6] = t, output_error, tracking_error, u_dot
    u[0] = u_now
    g[0], g[1], g[2], g[3] = u_d, u_dot, oei, tei


@kernel(LAW)
def rate_bounded_pid(t, x, p, z, u, g, parts):
    """:func:`pid_step` with gain(x) from the part parts[0:2] (parameters p[12:]), or 1."""
    gain = 1.0
    if p[11] != 0.0:
        gain = as_part(parts[0], parts[1])(t, x, 0.0, z[7:], p[12:])
    pid_step(t, x, gain, p, z, u, g)


class RateBoundedPid(CompiledController):
    """The rate-bounded PID of eqs 5.24-5.25 on output x[output_index], rate x[rate_index]
    (kernel ``pid_step``).

    Args:
        design: the gains.
        output_index, rate_index: where y and y' sit in the state.
        input_gain: x -> the divisor gain(x) of 5.24 (default 1); must not vanish. A
            :class:`~osmc.controllers.sliding_mode.Part` (its value at (0, x, 0)) runs
            compiled; a Python callable makes the law run from Python.
        n_states: the length of the state the law reads (checked by ``reset``).
        input_name: name of the single control.

    Attributes (internal states, set by ``reset`` and advanced by the call):
        u: the rate-bounded command (held on the current interval).
        output_error_integral: ∫(r - y) dt.
        tracking_error_integral: ∫(u_d - u) dt.
    """

    diagnostic_names = ("u_d", "u_dot", "output_error_integral", "tracking_error_integral")

    def __init__(
        self,
        design: RateBoundedPidDesign,
        *,
        output_index: int,
        rate_index: int,
        n_states: int,
        input_gain: Part | Callable[[Sequence[float]], float] | None = None,
        input_name: str = "u",
    ) -> None:
        for name, idx in (("output_index", output_index), ("rate_index", rate_index)):
            if isinstance(idx, bool) or not isinstance(idx, int | np.integer):
                raise TypeError(f"{name} must be an int, got {type(idx).__name__} {idx!r}")
            if not 0 <= idx < n_states:
                raise ValueError(f"{name} must be in [0, {n_states}), got {idx!r}")
        self.design = design
        self.kp, self.ki, self.kd = design.kp, design.ki, design.kd
        self.rate_bound, self.k0, self.k1 = design.rate_bound, design.k0, design.k1
        self.epsilon = design.epsilon
        self.reference, self.feedforward = design.reference, design.feedforward
        self.output_index, self.rate_index = int(output_index), int(rate_index)
        self.n_states = int(n_states)
        self.input_gain = input_gain
        self.input_names = (input_name,)
        part = input_gain if isinstance(input_gain, Part) else None
        gains = (self.kp, self.ki, self.kd, self.reference, self.feedforward, self.k0, self.k1)
        head = [*gains, self.epsilon, self.rate_bound, self.output_index, self.rate_index]
        p = vector([*head, float(input_gain is not None), *(part.p if part else ())])
        size = part.terms.size if part else 0
        parts = address(part.kernel) if part else ()
        self._use(rate_bounded_pid, p, np.zeros(7 + size), parts, n_x=self.n_states)

    def compiled(self):
        python_gain = self.input_gain is not None and not isinstance(self.input_gain, Part)
        return None if python_gain else self._kernel

    @property
    def u(self) -> float:
        return float(self._kernel.z[0])

    @u.setter
    def u(self, value: float) -> None:
        self._kernel.z[0] = value

    @property
    def output_error_integral(self) -> float:
        return float(self._kernel.z[1])

    @property
    def tracking_error_integral(self) -> float:
        return float(self._kernel.z[2])

    def _gain(self, x: Sequence[float]) -> float:
        gain = self.input_gain
        if gain is None:
            return 1.0
        value = gain.value(0.0, x, 0.0) if isinstance(gain, Part) else float(gain(x))
        if value == 0.0:
            raise ValueError(f"input_gain(x) vanished at x={list(x)}")
        return value

    def desired(self, x: Sequence[float], output_error_integral: float) -> float:
        """u_d of eq. 5.24 for state x and the given ∫(r - y) dt."""
        return desired(vector(x), float(output_error_integral), self._gain(x), self._kernel.p)

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != self.n_states:
            raise ValueError(f"x0 must have length {self.n_states}, got {len(x0)}")
        z = self._kernel.z
        z[:7] = 0.0
        z[0] = self.desired(x0, 0.0)  # u(0) = u_d(0), l. 6364
        z[3] = float(t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        k, u, g = self._kernel, self._u, self._g
        entry(pid_step)(float(t), vector(x), self._gain(x), k.p, k.z, u, g)
        return (float(u[0]),), tuple(g.tolist())
