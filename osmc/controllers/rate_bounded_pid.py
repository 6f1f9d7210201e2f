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

from osmc.controllers.base import Controller
from osmc.design.checks import check_finite, check_positive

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


class RateBoundedPid(Controller):
    """The rate-bounded PID of eqs 5.24-5.25 on output x[output_index], rate x[rate_index].

    Args:
        design: the gains.
        output_index, rate_index: where y and y' sit in the state.
        input_gain: x -> the divisor gain(x) of 5.24 (default 1); must not vanish.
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
        input_gain: Callable[[Sequence[float]], float] | None = None,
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
        self.u = 0.0
        self.output_error_integral = 0.0
        self.tracking_error_integral = 0.0
        self._t_prev = 0.0
        self._output_error_prev = 0.0
        self._tracking_error_prev = 0.0
        self._u_dot_prev = 0.0
        self._gains = tuple(
            float(v) for v in (self.kp, self.ki, self.kd, self.reference, self.feedforward)
        )

    def _desired(self, x: Sequence[float], i: float) -> float:
        """Eq. 5.24, divided by gain(x) where there is one."""
        kp, ki, kd, r, ff = self._gains
        u_d = kp * (r - x[self.output_index]) + ki * i - kd * x[self.rate_index] + ff
        return u_d if self.input_gain is None else u_d / self.input_gain(x)

    def desired(self, x: Sequence[float], output_error_integral: float) -> float:
        """u_d of eq. 5.24 for state x and the given ∫(r - y) dt."""
        try:
            return self._desired(x, output_error_integral)
        except ZeroDivisionError:
            raise ValueError(f"input_gain(x) vanished at x={list(x)}") from None

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != self.n_states:
            raise ValueError(f"x0 must have length {self.n_states}, got {len(x0)}")
        self.output_error_integral = 0.0
        self.tracking_error_integral = 0.0
        self.u = self.desired(x0, 0.0)  # u(0) = u_d(0), l. 6364
        self._t_prev = float(t0)
        self._output_error_prev = 0.0
        self._tracking_error_prev = 0.0
        self._u_dot_prev = 0.0

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        h = t - self._t_prev
        oei = self.output_error_integral = self.output_error_integral + h * self._output_error_prev
        tei = self.tracking_error_integral = (
            self.tracking_error_integral + h * self._tracking_error_prev
        )
        u = self.u = self.u + h * self._u_dot_prev
        output_error = self.reference - x[self.output_index]
        try:
            u_d = self._desired(x, oei)  # desired(x, oei)
        except ZeroDivisionError:
            raise ValueError(f"input_gain(x) vanished at x={list(x)}") from None
        tracking_error = u_d - u
        y = (self.k0 * tei + self.k1 * tracking_error) / self.epsilon
        u_dot = self.rate_bound * (1.0 if y > 1.0 else (-1.0 if y < -1.0 else y))  # sat, inlined
        self._t_prev = t
        self._output_error_prev = output_error
        self._tracking_error_prev = tracking_error
        self._u_dot_prev = u_dot
        return (u,), (u_d, u_dot, oei, tei)
