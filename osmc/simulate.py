"""The analytic backend: the reduced model integrated with the control held per period.

``simulate`` drives a :class:`~osmc.controllers.base.Controller` on a reduced model exactly
as the MuJoCo backend drives it on the rigid body: at each control instant t_k the law is
called with the state, the disturbance is sampled, both are held on [t_k, t_k + control_dt),
and the plant is integrated across the interval. Integration methods:

- ``"exact"``: linear plants only; the zero-order-hold transition matrices (matrix
  exponential), exact to rounding.
- ``"rk4"``: classical Runge-Kutta with ``integration_dt`` substeps (default: the largest
  step <= 1 ms dividing the control period); global error O(integration_dt^4).
- ``"scipy"``: ``solve_ivp`` (DOP853) restarted on each hold interval with tolerances
  ``rtol``/``atol``; the accurate reference the other two are tested against.
- ``"auto"``: ``exact`` for linear plants, ``rk4`` otherwise.

Discrete-time plants are stepped with their own map; their sample time must equal the
control period.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.integrate
import scipy.linalg
from numba import types as nt

from osmc.controllers.base import Controller, LawKernel, check_period
from osmc.design.checks import check_finite, check_positive, real_number
from osmc.disturbances import Disturbance, ZeroDisturbance
from osmc.kernels import (
    F8,
    HOLD,
    VEC,
    address,
    as_domain,
    as_hold,
    as_law,
    entry,
    kernel,
    no_rates,
    rk4_by_address,
    vector,
)
from osmc.rollout import Rollout, RolloutError, Status, collect, stack_rows
from osmc.systems.base import (
    ContinuousPlant,
    DiscretePlant,
    LinearPlant,
    RatesKernel,
    check_vector,
)

__all__ = ["METHODS", "chunks", "piece_periods", "simulate", "whole_multiple", "zoh_matrices"]

METHODS = ("auto", "exact", "rk4", "scipy")
_DEFAULT_MAX_STEP = 1e-3


def whole_multiple(name: str, value: float, unit: float, unit_name: str) -> int:
    """Return n = value / unit when it is a whole number (to 1e-9 relative), else raise:
    TypeError when ``value`` or ``unit`` is not a real number, ValueError (naming it) when
    it is not finite and > 0, or the ratio is not whole.

    A sampled-data period is part of a design: a mismatch is an error, never a rounding.
    """
    for what, v in ((name, value), (unit_name, unit)):
        if not math.isfinite(real_number(what, v)) or not v > 0.0:
            raise ValueError(f"{what} must be > 0 s and finite, got {v!r}")
    n = value / unit
    k = round(n)
    if k < 1 or abs(n - k) > 1e-9 * max(1.0, n):
        raise ValueError(
            f"{name}={value!r} s is not a whole multiple of {unit_name}={unit!r} s (ratio {n!r})"
        )
    return int(k)


def piece_periods(chunk_periods: int | None, n_periods: int) -> int:
    """The control periods of one piece of a run of ``n_periods`` (both backends' ``chunks``):
    ``chunk_periods``, at most the run (None: the whole run in one piece). ValueError for
    anything but a whole number >= 1."""
    if chunk_periods is None:
        return max(1, n_periods)
    if isinstance(chunk_periods, bool) or not (
        isinstance(chunk_periods, int) and chunk_periods >= 1
    ):
        raise ValueError(f"chunk_periods must be a whole number >= 1, got {chunk_periods!r}")
    return max(1, min(chunk_periods, n_periods))


def zoh_matrices(
    A: np.ndarray, B: np.ndarray, E: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation over ``h`` seconds: (F, G, G_d) with
    x[k+1] = F x[k] + G u[k] + G_d d[k] (Van Loan's augmented matrix exponential)."""
    if not (np.isfinite(h) and h > 0.0):
        raise ValueError(f"h must be > 0 s (the hold period), got {h!r}")
    n, m, p = A.shape[0], B.shape[1], E.shape[1]
    aug = np.zeros((n + m + p, n + m + p))
    aug[:n, :n] = A
    aug[:n, n : n + m] = B
    aug[:n, n + m :] = E
    phi = scipy.linalg.expm(aug * h)
    return phi[:n, :n], phi[:n, n : n + m], phi[:n, n + m :]


Stepper = Callable[[float, list[float], Sequence[float], Sequence[float]], list[float]]


def _hold_stepper(hold_kernel, rates, rows: np.ndarray, substeps: int, h: float) -> Stepper:
    """A hold interval by ``hold_kernel`` (signature ``osmc.kernels.HOLD``, the compiled
    loop's), called from Python: for a law written in Python on a plant with compiled rates
    (or the exact method)."""
    run = entry(hold_kernel)
    rates_at = np.array(address(rates.kernel), dtype=np.int64)
    work = np.empty(5 * len(rows) + rows.shape[1]) if rows.size else None

    def advance(t: float, xl: list[float], u: Sequence[float], d: Sequence[float]) -> list[float]:
        x = vector(xl)
        scratch = work if work is not None else np.empty(5 * len(x))
        out = np.empty(len(x))
        run(float(t), x, vector(u), vector(d), rates.p, rates_at, rows, substeps, h, scratch,
            out)  # fmt: skip
        return out.tolist()

    advance.hold = (hold_kernel, rates, rows)  # what the compiled loop runs instead
    return advance


def _rk4_stepper(plant: ContinuousPlant, h: float, substeps: int) -> Stepper:
    # Classical RK4 in plain floats, for a plant written in Python: f gets lists and may
    # return a list or an array (an array is converted once per stage); for the small plants
    # here this is several times cheaper than numpy vector arithmetic on 2- to 12-element
    # arrays. A plant with ``rates`` (plain floats, checked for its length on the first
    # call) is called directly; one with only ``f`` through a wrapper that converts its array.
    f = plant.f
    hh, h6 = 0.5 * h, h / 6.0
    n = plant.n_states

    def checked(t: float, x: list[float], u: Sequence[float], d: Sequence[float]) -> list[float]:
        k = f(t, x, u, d)
        k = k.tolist() if isinstance(k, np.ndarray) else list(k)
        if len(k) != n:  # e.g. sequence arithmetic on lists (u + d concatenates)
            raise ValueError(
                f"{type(plant).__name__}.f returned {len(k)} rates for {n} states; f must "
                "index x, u, d elementwise (the RK4 method passes lists)"
            )
        return k

    direct = type(plant).rates is not ContinuousPlant.rates
    rates = plant.rates if direct else checked
    first = [direct]

    def advance(t: float, xl: list[float], u: Sequence[float], d: Sequence[float]) -> list[float]:
        x = xl
        if first[0]:
            first[0] = False
            if len(plant.rates(t, x, u, d)) != n:
                raise ValueError(f"{type(plant).__name__}.rates must return {n} rates")
        for i in range(substeps):
            ti = t + i * h
            k1 = rates(ti, x, u, d)
            k2 = rates(ti + hh, [a + hh * b for a, b in zip(x, k1, strict=False)], u, d)
            k3 = rates(ti + hh, [a + hh * b for a, b in zip(x, k2, strict=False)], u, d)
            k4 = rates(ti + h, [a + h * b for a, b in zip(x, k3, strict=False)], u, d)
            x = [
                a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=False)
            ]
        return x

    return advance


def _scipy_stepper(plant: ContinuousPlant, control_dt: float, rtol: float, atol: float) -> Stepper:
    def advance(t: float, xl: list[float], u: Sequence[float], d: Sequence[float]) -> list[float]:
        ua, da = np.array(u, dtype=float), np.array(d, dtype=float)
        sol = scipy.integrate.solve_ivp(
            lambda tt, xx: plant.f(tt, xx, ua, da),
            (t, t + control_dt),
            np.array(xl),
            method="DOP853",
            rtol=rtol,
            atol=atol,
        )
        if not sol.success:
            raise FloatingPointError(f"solve_ivp failed on [{t}, {t + control_dt}]: {sol.message}")
        return sol.y[:, -1].tolist()

    return advance


def _exact_rows(plant: LinearPlant, control_dt: float) -> np.ndarray:
    """[F | G | Gd] of the exact zero-order-hold step, one row per state."""
    return np.ascontiguousarray(np.hstack(zoh_matrices(*plant.matrices(), control_dt)))


def _discrete_stepper(plant: DiscretePlant) -> Stepper:
    def advance(t: float, xl: list[float], u: Sequence[float], d: Sequence[float]) -> list[float]:
        x_next = plant.step(np.array(xl), np.array(u, dtype=float), np.array(d, dtype=float))
        return np.asarray(x_next, dtype=float).tolist()

    return advance


def _check_run(plant, controller: Controller, duration: float, control_dt: float, method: str):
    """The checks of a run's arguments shared by both simulators; the number of periods."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    check_period(controller, control_dt)
    n_steps = whole_multiple("duration", duration, control_dt, "control_dt")
    if len(controller.input_names) != plant.n_inputs:
        raise ValueError(
            f"controller returns {len(controller.input_names)} inputs "
            f"{controller.input_names}, the plant takes {plant.n_inputs} {plant.input_names}"
        )
    if isinstance(plant, DiscretePlant):
        if abs(plant.sample_time - control_dt) > 1e-12 * plant.sample_time:
            raise ValueError(
                f"control_dt={control_dt!r} s must equal the discrete plant's sample time "
                f"{plant.sample_time!r} s"
            )
    return n_steps


def _checked_disturbance(plant, disturbance: Disturbance | None, control_dt: float) -> Disturbance:
    if disturbance is None:
        return ZeroDisturbance(n_channels=plant.n_disturbances)
    if disturbance.n_channels != plant.n_disturbances:
        raise ValueError(
            f"disturbance has {disturbance.n_channels} channels, the plant "
            f"{type(plant).__name__} has {plant.n_disturbances} ({plant.disturbance_names})"
        )
    if disturbance.sample_time is not None:
        whole_multiple("disturbance.sample_time", disturbance.sample_time, control_dt, "control_dt")
    return disturbance


def _resolve_method(plant, method: str) -> str:
    if isinstance(plant, DiscretePlant):
        return "discrete"
    if method == "auto":
        return "exact" if isinstance(plant, LinearPlant) else "rk4"
    if method == "exact" and not isinstance(plant, LinearPlant):
        raise ValueError(f"method='exact' needs a linear plant, {type(plant).__name__} is not")
    return method


def _stepper(
    plant, method: str, control_dt: float, integration_dt: float | None, rtol: float, atol: float
) -> tuple[str, float, Stepper]:
    """(method, integration step, stepper) of a resolved method."""
    if method == "discrete":
        return "discrete", control_dt, _discrete_stepper(plant)
    if method == "exact":
        rows = _exact_rows(plant, control_dt)
        no = RatesKernel(no_rates, vector([]))
        return "exact", control_dt, _hold_stepper(exact_hold, no, rows, 1, control_dt)
    if method == "rk4":
        if integration_dt is None:
            substeps = max(1, math.ceil(control_dt / _DEFAULT_MAX_STEP - 1e-9))
        else:
            substeps = whole_multiple("control_dt", control_dt, integration_dt, "integration_dt")
        h = control_dt / substeps
        rates = plant.compiled_rates()
        if rates is not None:
            own = rates.hold if rates.hold is not None else rk4_by_address
            return "rk4", h, _hold_stepper(own, rates, np.zeros((0, 0)), substeps, h)
        return "rk4", h, _rk4_stepper(plant, h, substeps)
    return "scipy", control_dt, _scipy_stepper(plant, control_dt, rtol, atol)


def _run_metadata(plant, controller: Controller, control_dt: float, method: str, dt: float):
    """What every analytic rollout's metadata says of how it was simulated."""
    return {
        "backend": "analytic",
        "plant": type(plant).__name__,
        "controller": type(controller).__name__,
        "control_dt": control_dt,
        "method": method,
        "integration_dt": dt,
    }


def _rollout(plant, controller: Controller, t, x, u, d, g, status, message, meta) -> Rollout:
    """The rollout of samples ``t``, ``x`` and intervals ``u``, ``d``, ``g`` (diagnostics)."""
    return Rollout(
        t=t,
        x=x,
        u=u,
        d=d,
        diagnostics=g,
        state_names=plant.state_names,
        input_names=plant.input_names,
        disturbance_names=plant.disturbance_names,
        diagnostic_names=controller.diagnostic_names,
        status=status,
        message=message,
        metadata=meta,
    )


def simulate(
    plant: ContinuousPlant | DiscretePlant, controller: Controller, x0: Sequence[float], **options
) -> Rollout:
    """Simulate ``controller`` on ``plant`` from ``x0``: the rollout of every piece of
    :func:`chunks` (same arguments), ``status == "completed"``.

    Raises:
        ValueError: bad arguments (each message names the parameter and value).
        RolloutError: the run stopped early (NaN, divergence, domain violation, an exception
            in the law or the plant); ``err.rollout`` holds what was recorded.
    """
    return collect(chunks(plant, controller, x0, **options))


def chunks(
    plant: ContinuousPlant | DiscretePlant,
    controller: Controller,
    x0: Sequence[float],
    *,
    duration: float,
    control_dt: float,
    disturbance: Disturbance | None = None,
    t0: float = 0.0,
    method: str = "auto",
    integration_dt: float | None = None,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    divergence_bound: float = 1e8,
    metadata: Mapping[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
    chunk_periods: int | None = None,
) -> Iterator[Rollout]:
    """Simulate ``controller`` on ``plant`` from ``x0`` for ``duration`` seconds, yielding
    the run in pieces of ``chunk_periods`` control periods (one piece when None; each
    piece's first sample is the previous one's last, :func:`osmc.rollout.join`). The
    arguments are checked here, before the first piece is asked for.

    Args:
        plant: a reduced model (continuous or discrete).
        controller: the law; reset here with ``(x0, t0)``.
        x0: initial state, length ``plant.n_states``.
        duration: simulated time, s; a whole multiple of ``control_dt``.
        control_dt: control (hold) period, s; must equal the controller's designed period
            when it has one, and the plant's sample time for a discrete plant.
        disturbance: held per control period like the control (default: zero); its
            ``sample_time``, when set, must be a whole multiple of ``control_dt``.
        t0: initial time, s.
        method: one of ``METHODS`` (see the module docstring).
        integration_dt: RK4 substep, s; ``control_dt`` must be a whole multiple of it.
        rtol, atol: tolerances of the ``"scipy"`` method.
        divergence_bound: a state component beyond this magnitude counts as divergence
            (> 0; ``inf`` for no bound, NaN is refused).
        metadata: stored with the rollout.
        progress: ``progress(fraction)`` is called every 1000 control periods.
        chunk_periods: control periods per piece.

    A run that stops early raises RolloutError from the generator, holding the piece from
    the last one yielded up to the stop.
    """
    check_positive("duration", duration)
    check_positive("control_dt", control_dt)
    check_finite("t0", t0)
    if integration_dt is not None:
        check_positive("integration_dt", integration_dt)
    check_positive("rtol", rtol)
    check_positive("atol", atol)
    if not real_number("divergence_bound", divergence_bound) > 0.0:  # inf: no bound
        raise ValueError(f"divergence_bound must be > 0 (inf: none), got {divergence_bound!r}")
    n_steps = _check_run(plant, controller, duration, control_dt, method)
    x = check_vector("x0", x0, plant.n_states)
    disturbance = _checked_disturbance(plant, disturbance, control_dt)
    used_method, used_dt, advance = _stepper(
        plant, _resolve_method(plant, method), control_dt, integration_dt, rtol, atol
    )
    chunk_periods = piece_periods(chunk_periods, n_steps)
    meta = {
        **_run_metadata(plant, controller, control_dt, used_method, used_dt),
        **(metadata or {}),
    }
    compiled = _compiled_form(plant, controller, disturbance, advance)
    if compiled is not None:
        law, hold_kernel, rates, rows = compiled
        return _compiled_chunks(
            plant,
            controller,
            law,
            hold_kernel,
            rates,
            rows,
            x.tolist(),
            substeps=round(control_dt / used_dt),
            h=used_dt,
            n_steps=n_steps,
            control_dt=control_dt,
            disturbance=disturbance,
            t0=t0,
            bound=float(divergence_bound),
            meta=meta,
            progress=progress,
            chunk_periods=chunk_periods,
        )
    return _chunks(
        plant,
        controller,
        x.tolist(),
        advance,
        n_steps=n_steps,
        control_dt=control_dt,
        disturbance=disturbance,
        t0=t0,
        bound=divergence_bound,
        meta=meta,
        progress=progress,
        chunk_periods=chunk_periods,
    )


_COMPLETED, _DIVERGED, _DOMAIN = 0, 1, 2  # how :func:`_periods` ended

_A, _M = nt.int64[::1], nt.float64[:, ::1]


@kernel(HOLD)
def exact_hold(t, x, u, d, p, rates_at, rows, substeps, h, work, x_next):
    """The exact step across one hold interval: the rows of [F | G | Gd] times (x, u, d),
    each summed from 0 as Python's sum. ``work``: n + columns of ``rows`` floats."""
    n, m, q = x.shape[0], u.shape[0], d.shape[0]
    w = work[: n + m + q]
    for c in range(n):
        w[c] = x[c]
    for c in range(m):
        w[n + c] = u[c]
    for c in range(q):
        w[n + m + c] = d[c]
    for i in range(n):
        acc = 0.0
        for c in range(n + m + q):
            acc += rows[i, c] * w[c]
        x_next[i] = acc


@kernel(
    nt.UniTuple(nt.int64, 2)(
        *(_A, _A, VEC, VEC),  # the law: address, parts, p, z
        *(_A, _A, VEC, _M),  # the hold's and the rates' addresses, rates p, exact-step rows
        *(_A, VEC),  # the plant's domain test: address, p
        *(F8, F8, nt.int64, nt.int64, nt.int64, nt.int64, F8, F8),
        *(_M, _M, _M, _M, VEC),  # D (given), X, U, G (written), the hold's work
    )
)
def _periods(
    law_at, parts, p, z, hold_at, rates_at, pp, rows, domain_at, dp,
    t0, control_dt, k0, j0, count, substeps, h, bound,
    D, X, U, G, work,
):  # fmt: skip
    """Control periods j0 .. j0 + count - 1 of a piece whose first period is k0 of the run:
    at t_k = t0 + k control_dt the law maps X[j] to U[j] and G[j], and the plant is
    integrated across the hold with U[j] and D[j] into X[j + 1] by the HOLD kernel at
    ``hold_at`` (:func:`exact_hold`: the rows of [F | G | Gd]; a plant's RK4 hold or
    ``rk4_by_address``: ``substeps`` classical RK4 steps of h, stage for stage the Python
    stepper's arithmetic). Returns (samples done, how it ended): the first sample
    beyond ``bound`` or not finite ends it as diverged, the first outside the plant's
    domain as left-domain. ``work``: at least 5 n + columns of ``rows`` floats."""
    law = as_law(law_at[0], law_at[1])
    hold = as_hold(hold_at[0], hold_at[1])
    domain = as_domain(domain_at[0], domain_at[1])
    n = X.shape[1]
    for j in range(j0, j0 + count):
        tk = t0 + control_dt * (k0 + j)
        x, u, d, x_next = X[j], U[j], D[j], X[j + 1]
        law(tk, x, p, z, u, G[j], parts)
        hold(tk, x, u, d, pp, rates_at, rows, substeps, h, work, x_next)
        for c in range(n):
            if not abs(x_next[c]) <= bound:  # also NaN
                return j + 1, _DIVERGED
        if domain_at[0] != 0 and domain(x_next, dp) != 0:  # (0: valid everywhere)
            return j + 1, _DOMAIN
    return j0 + count, _COMPLETED


_STRIDE = 10_000
"""Control periods per call of the compiled loop: between calls the run answers Ctrl-C and
reports progress (10,000 periods of a small plant take a few milliseconds)."""


def _compiled_form(plant, controller: Controller, disturbance: Disturbance, advance: Stepper):
    """(law, hold kernel, rates, exact-step rows) when the run can go compiled, else None:
    a law with a kernel, a state-independent disturbance, a domain test compiled
    (``compiled_domain``), and a hold interval by a HOLD kernel (the exact method, or RK4
    on a plant with compiled rates: the stepper's own, see :func:`_hold_stepper`)."""
    law = controller.compiled()
    hold_of = getattr(advance, "hold", None)
    if law is None or hold_of is None or disturbance.state_dependent:
        return None
    if plant.compiled_domain() is None:
        return None
    hold_kernel, rates, rows = hold_of
    return law, hold_kernel, rates, rows


def _compiled_chunks(
    plant, controller, law: LawKernel, hold_kernel, rates, rows, x0, *, substeps, h,
    n_steps, control_dt, disturbance, t0, bound, meta, progress, chunk_periods,
) -> Iterator[Rollout]:  # fmt: skip
    """:func:`_chunks` with the periods run by :func:`_periods`: the same pieces, bit for
    bit (the same operations in the same order)."""
    n_x, n_u, n_g = plant.n_states, plant.n_inputs, len(controller.diagnostic_names)
    run = entry(_periods)
    law_at = law.address
    hold_at = np.array(address(hold_kernel), dtype=np.int64)
    rates_at = np.array(address(rates.kernel), dtype=np.int64)
    domain = plant.compiled_domain()
    domain_at = np.array(domain.address, dtype=np.int64)
    controller.reset(list(x0), t0)
    x_start = np.array(x0, dtype=float)
    work = np.empty(5 * n_x + rows.shape[1])
    for k_start in range(0, n_steps, chunk_periods):
        count = min(chunk_periods, n_steps - k_start)
        t = t0 + control_dt * np.arange(k_start, k_start + count + 1)
        X = np.empty((count + 1, n_x))
        U, G = np.empty((count, n_u)), np.empty((count, n_g))
        D = np.ascontiguousarray(disturbance.schedule_array(t[:-1]), dtype=float)
        X[0] = x_start
        arrays = (t, X, U, D, G)
        done, ended = 0, _COMPLETED
        try:
            while done < count and ended == _COMPLETED:
                if progress is not None:
                    progress((k_start + done) / n_steps)
                step = min(_STRIDE, count - done)
                done, ended = run(
                    law_at, law.parts, law.p, law.z, hold_at, rates_at, rates.p, rows, domain_at,
                    domain.p, t0, control_dt, k_start, done, step, substeps, h, bound, D, X, U,
                    G, work,
                )  # fmt: skip
        except KeyboardInterrupt:
            why = f"interrupted at t={t[done]:.6g} s"
            piece = _piece(plant, controller, meta, arrays, done, Status.INTERRUPTED, why)
            raise RolloutError(why, piece, float(t[done]), X[done].copy()) from None
        if ended != _COMPLETED:
            xl = X[done].tolist()
            if ended == _DIVERGED:
                status, why = Status.DIVERGED, f"the state diverged at t={t[done]:.6g} s: x={xl}"
            else:
                status = Status.DOMAIN
                why = (
                    f"the state left the model's domain at t={t[done]:.6g} s "
                    f"({plant.domain_violation(xl)}): x={xl}"
                )
            piece = _piece(plant, controller, meta, arrays, done, status, why)
            raise RolloutError(why, piece, float(t[done]), X[done].copy())
        x_start = X[count].copy()
        yield _piece(plant, controller, meta, arrays, count)


def _piece(plant, controller, meta, arrays, j: int, status=Status.COMPLETED, message=""):
    """The rollout of the first j periods recorded in ``arrays`` (t, X, U, D, G), which it
    keeps without a copy (they are frozen here)."""
    t, X, U, D, G = arrays
    for done_array in arrays:
        done_array.setflags(write=False)
    return _rollout(
        plant, controller, t[: j + 1], X[: j + 1], U[:j], D[:j], G[:j], status, message, meta
    )


class _Record:
    """What one piece of a run records: its sample times, states from its first sample (the
    previous piece's last), and the per-period u, d and diagnostics."""

    __slots__ = ("d", "g", "t", "u", "x")

    def __init__(self, t: list[float], x0: list[float]) -> None:
        self.t = t
        self.x: list[list[float]] = [x0]
        self.u: list[Sequence[float]] = []
        self.d: list[Sequence[float]] = []
        self.g: list[Sequence[float]] = []


def _chunks(
    plant,
    controller,
    xl,
    advance,
    *,
    n_steps,
    control_dt,
    disturbance,
    t0,
    bound,
    meta,
    progress,
    chunk_periods,
) -> Iterator[Rollout]:
    n_diag, n_u, n_x = len(controller.diagnostic_names), plant.n_inputs, plant.n_states

    def build(rec: _Record, j: int, status: Status = Status.COMPLETED, message: str = ""):
        # Samples 0..j of x; intervals 0..j-1 of u, d and the diagnostics (of the piece).
        return _rollout(
            plant,
            controller,
            rec.t[: j + 1],
            stack_rows(rec.x[: j + 1], n_x),
            stack_rows(rec.u[:j], n_u),
            stack_rows(rec.d[:j], plant.n_disturbances),
            stack_rows(rec.g[:j], n_diag),
            status,
            message,
            meta,
        )

    controller.reset(list(xl), t0)
    for k_start in range(0, n_steps, chunk_periods):
        k_stop = min(k_start + chunk_periods, n_steps)
        # t[k] = t0 + k control_dt, the same floats as numpy's t0 + control_dt * arange.
        t_rec = [t0 + control_dt * k for k in range(k_start, k_stop + 1)]
        # The hot loop records into Python lists (cheaper per step than numpy row writes).
        rec = _Record(t_rec, xl)
        x_rec, u_rec, d_rec, g_rec = rec.x, rec.u, rec.d, rec.g

        def stop(j: int, status: Status, why: str, rec: _Record = rec) -> RolloutError:
            return RolloutError(why, build(rec, j, status, why), rec.t[j], np.array(rec.x[j]))

        # A disturbance that ignores the state is read from its schedule (one list lookup).
        schedule = None if disturbance.state_dependent else disturbance.schedule(t_rec[:-1])
        try:
            for j in range(k_stop - k_start):
                if progress is not None and not (k_start + j) % 1000:
                    progress((k_start + j) / n_steps)
                tk = t_rec[j]
                try:
                    u, diag = controller(tk, xl)
                    d = disturbance(tk, xl) if schedule is None else schedule[j]
                except Exception as exc:
                    why = (
                        f"the controller raised at t={tk:.6g} s, x={xl}: "
                        f"{type(exc).__name__}: {exc}"
                    )
                    raise stop(j, Status.FAILED, why) from exc
                if len(diag) != n_diag or len(u) != n_u:
                    raise stop(
                        j,
                        Status.FAILED,
                        f"{type(controller).__name__} returned {len(u)} "
                        f"inputs and {len(diag)} diagnostics, expected {n_u} and {n_diag}",
                    )
                u_rec.append(u)
                d_rec.append(d)
                g_rec.append(diag)
                try:
                    x_next = advance(tk, xl, u, d)
                except (FloatingPointError, ValueError, ZeroDivisionError, OverflowError) as exc:
                    raise stop(
                        j,
                        Status.FAILED,
                        f"the plant failed on [{tk:.6g}, {tk + control_dt:.6g}] s from x={xl}: "
                        f"{exc}",
                    ) from exc
                x_rec.append(x_next)
                xl = x_next
                for v in xl:
                    if not abs(v) <= bound:  # also catches NaN
                        raise stop(
                            j + 1,
                            Status.DIVERGED,
                            f"the state diverged at t={t_rec[j + 1]:.6g} s: x={xl}",
                        )
                why = plant.domain_violation(xl)
                if why is not None:
                    raise stop(
                        j + 1,
                        Status.DOMAIN,
                        f"the state left the model's domain at t={t_rec[j + 1]:.6g} s ({why}): "
                        f"x={xl}",
                    )
        except KeyboardInterrupt:
            j = len(x_rec) - 1  # intervals completed
            raise stop(j, Status.INTERRUPTED, f"interrupted at t={t_rec[j]:.6g} s") from None
        yield build(rec, k_stop - k_start)
