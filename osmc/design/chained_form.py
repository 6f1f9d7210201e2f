"""Two-stage sliding-mode design for the chained form x1' = u1, x2' = u2, x3' = x2 u1,
x4' = x3 u1 (eq. 5.35, n = 4; §5.3.2, eqs 5.37-5.48, l. 6760-6947).

Stage 1 (0 <= t - t0 < T): u1 switches between -sgn x1(0) and +sgn x1(0) every Delta s
(5.37). With u1 = sigma (= +-1) held, x2..x4 form a chain of integrators in which u2
drives two layers of terminal sliding surfaces (5.38-5.43)::

    s1 = x3 + sigma c1 x4^(p1/q1)
    s2 = s1' + c2 s1^(p2/q2) = sigma x2 + c1 (p1/q1) x4^((p1-q1)/q1) x3 + c2 s1^(p2/q2)

and u2 (5.44-5.46) makes s2' = -M sgn(s2)::

    u2 = -sigma M sgn(s2) - c1 r1 [(r1 - 1) x4^(r1-2) x3^2 + x4^(r1-1) x2]
         - sigma c2 r2 s1^(r2-1) s1'              (r1 = p1/q1, r2 = p2/q2)

(5.45 for sigma = +1 and 5.46 for sigma = -1, written out; fractional powers are the real
roots, x^(a/q) = sgn(x)^a |x|^(a/q) for odd q). Stage 2 (t - t0 >= T): u1 = -k x1 (5.47),
u2 as above with sigma = sgn u1 while |u1| > epsilon, u2 = 0 inside |u1| <= epsilon (5.48).

Design decisions (the text leaves these open):

- ``dead_zone`` epsilon of 5.48 is not in Table 5.5 ("a small positive number"); it is an
  argument here, and §5.3.3's example uses 0.01 (1 % of the stage-1 |u1| = 1).
- Negative powers at zero: x4^(r1-1), x4^(r1-2) and s1^(r2-1) are unbounded at x4 = 0 and
  s1 = 0, the known singularity of terminal sliding surfaces. At a base of exactly zero the
  law takes the power as 0, the limit of every product it appears in along the ideal
  sliding motion (x4^(r1-1) x3 ~ x4^(2 r1 - 1) -> 0, s1^(r2-1) s1' ~ s1^(2 r2 - 1) -> 0).
  Away from zero the printed law is unbounded: on s1 = s2 = 0 with u1 = +1 it needs
  u2 = -(3/25) c1^3 x4^(-1/5) -> -inf as x4 -> 0 (for p1/q1 = 3/5), and where x4 crosses
  zero with x3 != 0, s2 itself is infinite. A sampled-data law cannot follow either.
- Sampled-data regularisation (optional, ``control_dt``): the bases of the negative powers
  are floored in magnitude at the level from which the ideal terminal motion
  x' = -c x^(p/q) reaches zero within ``floor_periods`` control periods,
  floor = ((q - p)/q c N control_dt)^(q/(q-p)) (x4 with c1, p1, q1; s1 with c2, p2, q2;
  N = ``floor_periods``, default 10). A sampled law needs several samples to follow a
  terminal motion; below that level the singular terms only amplify the O(control_dt)
  sampling error into spikes of u2. N = 10 is a choice: on the single-interval variant of
  §5.3.3 at 0.5-2 ms, no floor gives |u2| peaks above 1e3 (and phi past pi/2 or a residual
  |x(8 s)| above 0.5), N = 1 peaks above 100, N = 10 peaks of about 6-7 with the residual
  |x(8 s)| below M control_dt (tests pin this).
  ``control_dt=None`` gives the law as printed (no floor).

The ideal (continuous-time) motion of stage 1 is computed by :func:`ideal_interval`: with
u1 = sigma held, s2' = -M sgn(s2) exactly, so s2 is a known ramp that reaches zero at
|s2(0)|/M; (s1, x4) then obey the scalar cascade s1' = s2(t) - c2 s1^r2,
x4' = sigma s1 - c1 x4^r1, which is integrated numerically while s2 != 0 and in closed form
once each surface is reached (the finite-time formulas below 5.40). This is the oracle the
sampled-data runs converge to as the control period shrinks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import scipy.integrate

from osmc.design.checks import check_positive
from osmc.signals import odd_power, real_power

__all__ = [
    "ChainedFormSmcDesign",
    "IdealInterval",
    "chained_form_smc_design",
    "first_stage_convergence_time",
    "ideal_first_stage",
    "ideal_interval",
    "single_interval_design",
    "surfaces",
    "terminal_floor",
    "terminal_time",
]


def _check_odd_pair(name_p: str, p: int, name_q: str, q: int) -> None:
    for name, v in ((name_p, p), (name_q, q)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise ValueError(f"{name} must be an integer, got {v!r}")
        if v <= 0 or v % 2 == 0:
            raise ValueError(f"{name} must be a positive odd integer, got {v!r}")
    if not q > p:
        raise ValueError(
            f"{name_q} must exceed {name_p} (q > p > 0), got {name_p}={p}, {name_q}={q}"
        )
    if math.gcd(int(p), int(q)) != 1:
        raise ValueError(f"{name_p}={p} and {name_q}={q} must be relatively prime")


def terminal_time(c: float, p: int, q: int, x0: float) -> float:
    """The time x' = -c x^(p/q) takes from x0 to 0: q / (c (q - p)) |x0|^((q - p)/q)
    (the finite-time formula below eq. 5.40)."""
    return q / (c * (q - p)) * abs(x0) ** ((q - p) / q)


def terminal_floor(c: float, p: int, q: int, control_dt: float) -> float:
    """The |x0| from which x' = -c x^(p/q) reaches zero in exactly ``control_dt`` seconds:
    ((q - p)/q c control_dt)^(q/(q - p)) (the inverse of :func:`terminal_time`)."""
    return ((q - p) / q * c * control_dt) ** (q / (q - p))


@dataclass(frozen=True)
class ChainedFormSmcDesign:
    """Parameters of the two-stage law (Table 5.5 symbols).

    Attributes:
        switching_interval: Delta, s, the period of u1's sign changes in stage 1 (5.37).
        first_stage_duration: T, s, the length of stage 1.
        p1, q1: exponent p1/q1 of the first-layer surface (5.39-5.40); odd, q1 > p1 > 0.
        p2, q2: exponent p2/q2 of the second-layer surface (5.42-5.43); odd, q2 > p2 > 0.
        c1, c2: surface coefficients (> 0; c1 in x3-per-x4^(p1/q1) units, c2 likewise).
        switching_gain: M of 5.45-5.46 (> 0), the rate |s2'| of the reaching phase.
        second_stage_gain: k of 5.47, 1/s (> 0).
        dead_zone: epsilon of 5.48 (> 0), in u1's unit.
        control_dt: the sampling period the floors were derived for, s, or ``None`` (the
            law as printed, continuous-time, no floors).
        x4_floor, s1_floor: magnitude floors of the bases of the negative powers (0: none).
    """

    switching_interval: float
    first_stage_duration: float
    p1: int
    q1: int
    p2: int
    q2: int
    c1: float
    c2: float
    switching_gain: float
    second_stage_gain: float
    dead_zone: float
    control_dt: float | None
    x4_floor: float
    s1_floor: float

    @property
    def r1(self) -> float:
        return self.p1 / self.q1

    @property
    def r2(self) -> float:
        return self.p2 / self.q2


def chained_form_smc_design(
    *,
    switching_interval: float,
    first_stage_duration: float,
    p1: int,
    q1: int,
    p2: int,
    q2: int,
    c1: float,
    c2: float,
    switching_gain: float,
    second_stage_gain: float,
    dead_zone: float,
    control_dt: float | None = None,
    floor_periods: int = 10,
) -> ChainedFormSmcDesign:
    """Check the problem data of §5.3.2 and return the frozen design.

    Raises:
        ValueError: naming the offending value (p, q not positive odd coprime with q > p;
            a gain, Delta, T or epsilon not > 0; control_dt not > 0; floor_periods not a
            positive integer).
    """
    _check_odd_pair("p1", p1, "q1", q1)
    _check_odd_pair("p2", p2, "q2", q2)
    delta = check_positive("switching_interval (Delta of eq. 5.37, s)", switching_interval)
    t1 = check_positive("first_stage_duration (T of eq. 5.37, s)", first_stage_duration)
    c1 = check_positive("c1 (eqs 5.39-5.40)", c1)
    c2 = check_positive("c2 (eqs 5.42-5.43)", c2)
    m = check_positive("switching_gain (M of eqs 5.45-5.46)", switching_gain)
    k = check_positive("second_stage_gain (k of eq. 5.47, 1/s)", second_stage_gain)
    eps = check_positive("dead_zone (epsilon of eq. 5.48)", dead_zone)
    if control_dt is None:
        x4_floor = s1_floor = 0.0
    else:
        control_dt = check_positive("control_dt (s)", control_dt)
        if (
            isinstance(floor_periods, bool)
            or not isinstance(floor_periods, int)
            or floor_periods < 1
        ):
            raise ValueError(f"floor_periods must be a positive integer, got {floor_periods!r}")
        x4_floor = terminal_floor(c1, p1, q1, floor_periods * control_dt)
        s1_floor = terminal_floor(c2, p2, q2, floor_periods * control_dt)
    return ChainedFormSmcDesign(
        switching_interval=delta,
        first_stage_duration=t1,
        p1=int(p1),
        q1=int(q1),
        p2=int(p2),
        q2=int(q2),
        c1=c1,
        c2=c2,
        switching_gain=m,
        second_stage_gain=k,
        dead_zone=eps,
        control_dt=control_dt,
        x4_floor=x4_floor,
        s1_floor=s1_floor,
    )


# ------------------------------------------------------------------ surfaces (numpy side)
def surfaces(design: ChainedFormSmcDesign, z, sigma: float) -> tuple[float, float]:
    """(s1, s2) of eqs 5.38-5.43 at the chained state z = (x1, x2, x3, x4) for u1's sign
    ``sigma`` (+-1); the printed law's conventions (no floor)."""
    _, x2, x3, x4 = (float(v) for v in z)
    s1 = x3 + sigma * design.c1 * odd_power(x4, design.p1, design.q1)
    ds1 = sigma * x2 + design.c1 * design.r1 * real_power(x4, design.p1 - design.q1, design.q1) * x3
    return s1, ds1 + design.c2 * odd_power(s1, design.p2, design.q2)


# --------------------------------------------------------------------- ideal motion
@dataclass(frozen=True)
class IdealInterval:
    """The ideal sliding motion over one interval of constant u1 = sigma (absolute times, s).

    Attributes:
        t_start, t_end: the interval (``t_end`` may be ``inf``: run to convergence).
        sigma: u1 on the interval (+-1).
        z_start, z_end: chained states (x1, x2, x3, x4) at its ends (``z_end`` at
            ``convergence_time`` when ``t_end`` is infinite).
        s1_start, s2_start: the surfaces of this interval's sigma at ``t_start``.
        reach_time: s2 reaches 0 (t_start + |s2_start| / M).
        s1_zero_time: s1 reaches 0 on s2 = 0.
        convergence_time: x4 (hence x2, x3) reaches 0 on s1 = 0.
    """

    t_start: float
    t_end: float
    sigma: float
    z_start: tuple[float, float, float, float]
    z_end: tuple[float, float, float, float]
    s1_start: float
    s2_start: float
    reach_time: float
    s1_zero_time: float
    convergence_time: float

    @property
    def converged(self) -> bool:
        return self.convergence_time <= self.t_end


_ODE_OPTIONS = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14}


def _terminal_value(x0: float, c: float, p: int, q: int, tau: float) -> float:
    """x(tau) of x' = -c x^(p/q) from x0 (closed form; 0 after the terminal time)."""
    w = abs(x0) ** ((q - p) / q) - (q - p) / q * c * tau
    return math.copysign(max(w, 0.0) ** (q / (q - p)), x0) if w > 0.0 else 0.0


def _integrate(rhs, t_span, y0, what: str):
    def crossing(t, y):
        return y[-1]

    crossing.terminal = True
    sol = scipy.integrate.solve_ivp(rhs, t_span, y0, events=crossing, **_ODE_OPTIONS)
    if not sol.success:
        raise FloatingPointError(f"the ideal motion ({what}) failed to integrate: {sol.message}")
    if sol.t_events[0].size and sol.t_events[0][0] < t_span[1] and sol.t_events[0][0] > t_span[0]:
        raise ValueError(
            f"the ideal sliding motion reaches x4 = 0 at t = {sol.t_events[0][0]:.6g} s "
            f"({what}) before s1 = 0: s2 (x4^((p1-q1)/q1) x3) is singular there"
        )
    return sol.y[:, -1]


def ideal_interval(
    design: ChainedFormSmcDesign,
    z_start,
    sigma: float,
    *,
    t_start: float = 0.0,
    t_end: float = math.inf,
) -> IdealInterval:
    """The ideal (continuous-time) stage-1 motion from ``z_start`` with u1 = ``sigma`` held
    on [t_start, t_end] (see the module docstring).

    Raises:
        ValueError: sigma not +-1, or the motion meets the singular set x4 = 0, x3 != 0.
    """
    if sigma not in (1.0, -1.0):
        raise ValueError(f"sigma must be +1 or -1 (u1 of stage 1), got {sigma!r}")
    x1, x2, x3, x4 = (float(v) for v in z_start)
    if x4 == 0.0 and x3 != 0.0:
        raise ValueError(f"s2 is singular at x4 = 0 with x3 = {x3!r} != 0")
    d = design
    p1, q1, p2, q2 = d.p1, d.q1, d.p2, d.q2
    s1_0, s2_0 = surfaces(d, (x1, x2, x3, x4), sigma)
    duration = t_end - t_start
    t_r = abs(s2_0) / d.switching_gain
    ramp = math.copysign(d.switching_gain, s2_0)

    # Phase A: s2 ramps to zero; (s1, x4) integrated.
    tau_a = min(t_r, duration)
    if tau_a > 0.0:
        s1_a, x4_a = _integrate(
            lambda t, y: [
                s2_0 - ramp * t - d.c2 * odd_power(y[0], p2, q2),
                sigma * y[0] - d.c1 * odd_power(y[1], p1, q1),
            ],
            (0.0, tau_a),
            [s1_0, x4],
            "reaching s2 = 0",
        )
    else:
        s1_a, x4_a = s1_0, x4
    t_s = t_r + terminal_time(d.c2, p2, q2, s1_a) if t_r <= duration else math.inf

    # Phase B: s2 = 0, s1 terminal in closed form; x4 integrated.
    x4_b = x4_a
    if duration > t_r:
        tau_b = min(t_s, duration)
        if tau_b > t_r:
            (x4_b,) = _integrate(
                lambda t, y: [
                    sigma * _terminal_value(s1_a, d.c2, p2, q2, t - t_r)
                    - d.c1 * odd_power(y[0], p1, q1)
                ],
                (t_r, tau_b),
                [x4_a],
                "sliding on s2 = 0",
            )
    t_c = t_s + terminal_time(d.c1, p1, q1, x4_b) if t_s <= duration else math.inf

    # The state at the interval's end (or at convergence when t_end is infinite).
    tau = min(duration, t_c)
    if tau >= t_c:
        s1e = s2e = x4e = 0.0
    elif tau >= t_s:
        s1e, s2e = 0.0, 0.0
        x4e = _terminal_value(x4_b, d.c1, p1, q1, tau - t_s)
    elif tau >= t_r:
        s1e, s2e = _terminal_value(s1_a, d.c2, p2, q2, tau - t_r), 0.0
        x4e = x4_b
    else:
        s1e, s2e, x4e = s1_a, s2_0 - ramp * tau, x4_a
    x3e = s1e - sigma * d.c1 * odd_power(x4e, p1, q1)
    x2e = sigma * (
        s2e - d.c2 * odd_power(s1e, p2, q2) - d.c1 * d.r1 * real_power(x4e, p1 - q1, q1) * x3e
    )
    z_end = (float(x1 + sigma * tau), float(x2e), float(x3e), float(x4e))
    return IdealInterval(
        t_start=float(t_start),
        t_end=float(t_end),
        sigma=float(sigma),
        z_start=(x1, x2, x3, x4),
        z_end=z_end,
        s1_start=s1_0,
        s2_start=s2_0,
        reach_time=float(t_start + t_r),
        s1_zero_time=float(t_start + t_s),
        convergence_time=float(t_start + t_c),
    )


def _first_sign(x1_0: float) -> float:
    # sgn x1(0) of eq. 5.37; at x1(0) = 0 the text's sgn is 0 (u1 = 0, no motion of x3, x4):
    # this design takes +1 instead (u1 = -1 first), a decision the text does not cover.
    return -1.0 if x1_0 < 0.0 else 1.0


def ideal_first_stage(
    design: ChainedFormSmcDesign, z0, *, t0: float = 0.0
) -> tuple[IdealInterval, ...]:
    """The ideal motion over the whole first stage [t0, t0 + T): one :class:`IdealInterval`
    per u1 interval of eq. 5.37 (the surfaces jump when u1 changes sign)."""
    sign0 = _first_sign(float(z0[0]))
    out: list[IdealInterval] = []
    z = tuple(float(v) for v in z0)
    t, m = float(t0), 0
    t_stop = t0 + design.first_stage_duration
    while t < t_stop - 1e-12:
        sigma = -sign0 if m % 2 == 0 else sign0
        t_next = min(t0 + (m + 1) * design.switching_interval, t_stop)
        piece = ideal_interval(design, z, sigma, t_start=t, t_end=t_next)
        out.append(piece)
        z, t, m = piece.z_end, t_next, m + 1
    return tuple(out)


def first_stage_convergence_time(design: ChainedFormSmcDesign, z0) -> float:
    """The time (s, from the start) the ideal motion with u1 = -sgn x1(0) held takes to bring
    x2, x3, x4 to zero: the Delta above which the first u1 interval converges."""
    sigma = -_first_sign(float(z0[0]))
    return ideal_interval(design, z0, sigma).convergence_time


def single_interval_design(design: ChainedFormSmcDesign, z0) -> ChainedFormSmcDesign:
    """The design with Delta = T: u1 keeps its first sign over the whole first stage.

    The remark after eq. 5.46 (l. 6905-6909): "if Delta is large enough ... control inputs
    in (5.37) and (5.44) can make the states x2, ..., xn converge to zero in a finite time
    Delta". This variant keeps every gain and T of ``design`` and drops the sign changes of
    u1 within stage 1, after checking that the ideal convergence time from ``z0`` fits in T.

    Raises:
        ValueError: when T is shorter than :func:`first_stage_convergence_time`.
    """
    t_c = first_stage_convergence_time(design, z0)
    if not t_c < design.first_stage_duration:
        raise ValueError(
            f"first_stage_duration T = {design.first_stage_duration!r} s is not above the "
            f"ideal convergence time {t_c!r} s from z0 = {list(z0)}"
        )
    return replace(design, switching_interval=design.first_stage_duration)
