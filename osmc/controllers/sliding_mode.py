"""Sliding-mode control on a (possibly time-varying) surface s = C x + phi (eqs 2.17-2.20).

One law serves every single-input plant of the form x' = f(x) + B (u + xi) (Chapters 2
and 3)::

    s   = C x + phi
    u   = -(CB)^-1 [ C f(x) + phi' + M sigma_eps(s) + k s ]    (2.18, 3.5; k = 0 there)
    phi' = v(t, x, phi)   (the optimal part: LQR, minimum energy, HJB, CLF, SDRE)

The optional proportional reaching term k s (``linear_gain``, reaching law
s' = -M sigma(s) - k s) serves the yaw law 5.28 of the quadrotor. With
``surface_rate=None`` the surface is static (phi = 0): the conventional sliding-mode
control, e.g. eq. 2.55 u = -2 x2 - 15 sigma_eps(2 x1 + x2) is C = [2, 1], M = 15.
With a surface rate, ``reset`` sets phi(0) = -C x(0) so that s(0) = 0 (no reaching
phase, Theorem 2.1).

Sampled-data implementation (a decision the dissertation's continuous-time text leaves
open): at each control instant t_k the law computes v_k = v(t_k, x_k, phi_k) and holds
u_k; phi is advanced by forward Euler, phi_{k+1} = phi_k + (t_{k+1} - t_k) v_k. The
phi the plant sees is then exactly the ramp of slope v_k that u_k's equivalent part
assumed, so s stays consistent with the law across the hold; the difference from a
continuous phi is O(control_dt).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from osmc.controllers.base import CompiledController
from osmc.design.checks import as_vector, check_finite, check_non_negative, check_positive
from osmc.kernels import (
    LAW,
    NO_TERMS,
    PART,
    Terms,
    address,
    as_part,
    as_terms,
    dot,
    entry,
    kernel,
    no_terms,
    vector,
)
from osmc.signals import sat, sign

__all__ = ["LinearForm", "LinearSurfaceRate", "Part", "SlidingModeControl", "bind"]


class Part:
    """A scalar part of the law, (t, x, phi) -> value: a surface's drift C F(x) or its rate
    phi'. ``kernel`` has signature ``osmc.kernels.PART``, ``p`` its parameters, ``terms``
    the plant terms it reads. ``check(x0, t0)`` is called when the law is reset."""

    terms: Terms = NO_TERMS

    def _use(self, kernel_: Any, p: Sequence[float], terms: Terms = NO_TERMS) -> None:
        self.kernel, self.p, self.terms = kernel_, vector(p), terms
        self._entry = entry(kernel_)

    def value(self, t: float, x: Sequence[float], phi: float) -> float:
        xv = vector(x)
        return self._entry(float(t), xv, float(phi), self.terms(xv), self.p)

    def check(self, x0: Sequence[float], t0: float) -> None:
        """Refuse an initial state or time the part was not designed for (ValueError)."""


@kernel(PART)
def linear_form(t, x, phi, w, p):
    """c . x (c = p), left to right."""
    return dot(p, x)


@kernel(PART)
def linear_rate(t, x, phi, w, p):
    """phi' = k[:n] . x + k[n] phi (2.26), k = p."""
    n = p.shape[0] - 1
    return dot(p[:n], x) + p[n] * phi


class LinearForm(Part):
    """x -> c . x with the coefficients held as floats (C A x of a linear plant)."""

    def __init__(self, c: Sequence[float]) -> None:
        self.c = tuple(float(v) for v in c)
        self._use(linear_form, self.c)

    def __call__(self, x: Sequence[float]) -> float:
        return self.value(0.0, x, 0.0)


class LinearSurfaceRate(Part):
    """phi' = k[:n] . x + k[n] phi (eq. 2.26) with k = [k1, ..., kn, k_{n+1}]."""

    def __init__(self, k: Sequence[float]) -> None:
        k = tuple(float(v) for v in k)
        self.kx, self.kphi = k[:-1], k[-1]
        self._use(linear_rate, k)

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        return self.value(t, x, phi)


@njit(cache=True, inline="always")
def sliding_mode_with(terms, drift, rate, t, x, p, z, u, g):
    """u = -(CB)^-1 [C F(x) + phi' + M sigma_eps(s) + k s], s = C x + phi (2.18, 3.5),
    with the plant's ``terms`` (TERMS), the ``drift`` C F(x) and the surface ``rate``
    phi' (PART kernels, called by name: a law bound to its parts by :func:`bind`, or
    function values from their addresses: :func:`sliding_mode`).

    p = (1/CB, M, epsilon, k, moving, n, offsets of the drift's, the rate's and the terms'
    parameters and their end, C); z = (phi, t_prev, v_prev, plant terms)."""
    inv_cb, M, eps, k, moving = p[0], p[1], p[2], p[3], p[4]
    n, o_drift, o_rate, o_terms, o_end = int(p[5]), int(p[6]), int(p[7]), int(p[8]), int(p[9])
    w = z[3:]
    terms(x, p[o_terms:o_end], w)
    if moving != 0.0:
        # phi advanced by forward Euler over the last hold (module docstring)
        phi = z[0] + (t - z[1]) * z[2]
        v = rate(t, x, phi, w, p[o_rate:o_terms])
    else:
        phi = z[0]
        v = 0.0
    z[0], z[1], z[2] = phi, t, v
    s = dot(p[10 : 10 + n], x) + phi
    # sigma_eps(s) = sat(s / eps) (boundary layer), or sign(s) for eps = 0
    sw = sat(s / eps) if eps > 0.0 else sign(s)
    u_eq = -inv_cb * (drift(t, x, phi, w, p[o_drift:o_rate]) + v)
    u_sw = -inv_cb * (M * sw + k * s)
    u[0] = u_eq + u_sw
    g[0], g[1], g[2], g[3], g[4] = s, phi, v, u_eq, u_sw


@kernel(LAW)
def sliding_mode(t, x, p, z, u, g, parts):
    """:func:`sliding_mode_with` its parts at the addresses ``parts`` = (terms, drift,
    rate; the rate (0, 0) for a static surface)."""
    terms = as_terms(parts[0], parts[1])
    drift = as_part(parts[2], parts[3])
    rate = as_part(parts[4], parts[5])
    sliding_mode_with(terms, drift, rate, t, x, p, z, u, g)


_BOUND: dict[tuple, Any] = {}


def bind(law: Any, terms: Any, drift: Any, rate: Any = None) -> Any:
    """Declare ``law`` (a LAW kernel: :func:`sliding_mode_with` of these TERMS and PART
    kernels called by name, ``rate`` None for a static surface) the kernel of every
    :class:`SlidingModeControl` on these parts: the same operations as
    :func:`sliding_mode`, without its three calls by address (the parts inlined). Returns
    ``law``."""
    _BOUND[(terms, drift, rate)] = law
    return law


@kernel(PART)
def static_rate(t, x, phi, w, p):
    """The rate of a static surface, for a bound law's signature (never called)."""
    return 0.0


@kernel(LAW)
def static_sliding_mode(t, x, p, z, u, g, parts):
    """:func:`sliding_mode_with` on a linear plant's surface C x (no terms, static)."""
    sliding_mode_with(no_terms, linear_form, static_rate, t, x, p, z, u, g)


@kernel(LAW)
def linear_sliding_mode(t, x, p, z, u, g, parts):
    """:func:`sliding_mode_with` on a linear plant's surface C x + phi, phi' linear (2.26)."""
    sliding_mode_with(no_terms, linear_form, linear_rate, t, x, p, z, u, g)


bind(static_sliding_mode, no_terms, linear_form)
bind(linear_sliding_mode, no_terms, linear_form, linear_rate)


class SlidingModeControl(CompiledController):
    """u = -(CB)^-1 [C f(x) + phi' + M sigma_eps(s)], s = C x + phi (kernel: ``sliding_mode``).

    Args:
        C: surface coefficients (n,), with C B != 0.
        CB: the scalar C B (the plant's input direction seen by the surface).
        drift: the :class:`Part` x -> C f(x), the surface's derivative along the
            uncontrolled flow (C A x for a linear plant: ``LinearForm(C @ A)``).
        M: switching gain (> the disturbance bound times |CB|, eq. 2.18).
        epsilon: boundary-layer width (> 0); ``0`` selects the discontinuous sign law.
        surface_rate: the :class:`Part` (t, x, phi) -> phi', or ``None`` for a static surface.
        linear_gain: k >= 0 (1/s) of the proportional reaching term; part of ``u_sw``.
        input_name: name of the single control.
    """

    diagnostic_names = ("s", "phi", "phi_dot", "u_eq", "u_sw")

    def __init__(
        self,
        *,
        C: Sequence[float],
        CB: float,
        drift: Part,
        M: float,
        epsilon: float,
        surface_rate: Part | None = None,
        linear_gain: float = 0.0,
        input_name: str = "u",
    ) -> None:
        # Every number finite (TypeError for one that is not a number: osmc.design.checks).
        # An input (the designs refuse a C B that is zero to working precision,
        # osmc.design.checks.check_nonzero_product); the exact test guards 1 / CB.
        C = as_vector("C", C)
        if check_finite("CB", CB) == 0.0:
            raise ValueError("CB must be nonzero (the surface must see the input), got 0")
        check_positive("M", M)
        check_non_negative("epsilon", epsilon)  # 0: the sign law
        check_non_negative("linear_gain", linear_gain)  # 1/s
        for name, part in (("drift", drift), ("surface_rate", surface_rate)):
            if not (isinstance(part, Part) or (part is None and name == "surface_rate")):
                raise TypeError(
                    f"{name} must be a compiled part (osmc.controllers.sliding_mode.Part: "
                    f"LinearForm, a surface rate), got {type(part).__name__} {part!r}"
                )
        read = [q.terms for q in (drift, surface_rate) if q is not None and q.terms.size]
        if any(t.key != read[0].key for t in read[1:]):
            raise ValueError("drift and surface_rate read the terms of two different plants")
        plant_terms = read[0] if read else NO_TERMS
        self.linear_gain = float(linear_gain)
        self.C = tuple(float(v) for v in C)
        self.inv_CB = 1.0 / float(CB)
        self.drift = drift
        self.M = float(M)
        self.epsilon = float(epsilon)
        self.surface_rate = surface_rate
        self.input_names = (input_name,)
        rate_p = surface_rate.p if surface_rate is not None else ()
        header = [self.inv_CB, self.M, self.epsilon, self.linear_gain]
        header += [float(surface_rate is not None), len(self.C)]
        o_drift = 10 + len(self.C)
        o_rate = o_drift + len(drift.p)
        o_terms = o_rate + len(rate_p)
        o_end = o_terms + len(plant_terms.p)
        p = vector(
            [*header, o_drift, o_rate, o_terms, o_end, *self.C, *drift.p, *rate_p, *plant_terms.p]
        )
        rate = surface_rate.kernel if surface_rate is not None else None
        rate_address = address(rate) if rate is not None else (0, 0)
        parts = (*address(plant_terms.kernel), *address(drift.kernel), *rate_address)
        law = _BOUND.get((plant_terms.kernel, drift.kernel, rate), sliding_mode)
        self._use(law, p, np.zeros(3 + plant_terms.size), parts, n_x=len(self.C))

    @property
    def phi(self) -> float:
        """The surface's phi at the last call (after ``reset``: phi(0))."""
        return float(self._kernel.z[0])

    @phi.setter
    def phi(self, value: float) -> None:
        self._kernel.z[0] = value

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != len(self.C):
            raise ValueError(f"x0 must have length {len(self.C)}, got {len(x0)}")
        for part in (self.drift, self.surface_rate):
            if part is not None:
                part.check(x0, t0)
        z = self._kernel.z
        # phi(0) = -C x(0): s(0) = 0, no reaching phase (Theorem 2.1)
        z[0] = -dot(vector(self.C), vector(x0)) if self.surface_rate is not None else 0.0
        z[1] = float(t0)
        z[2] = 0.0
