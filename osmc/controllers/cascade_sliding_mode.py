"""Sliding-mode control of a plant in the cascaded normal form 5.2 (eqs 5.5-5.7, 5.12-5.14).

Generic over the plant: the plant-specific parts are

- a :class:`~osmc.design.cascade.CascadeForm` (f1, f2, b, the Jacobians of f1 and, in
  Case 1, ``e4_drift``) in cascade coordinates x = [x1; x2; x3; x4];
- optionally a :class:`~osmc.design.cascade.CascadeTransformation` (re-exported here) from
  the plant's own state to x and from the
  cascade control u back to the plant's input (e.g. the TORA's 5.18); without one the plant
  state *is* x and the plant input *is* u.

Two objects:

- :class:`CascadeSlidingModeLaw`: the law alone on cascade coordinates,
  ``law(x) -> (u, s, u_eq, u_sw, M)``; for composite controllers (the quadrotor builds its
  own x from (x, y, theta, psi) and its thrust and calls this).
- :class:`CascadeSlidingModeControl`: a :class:`~osmc.controllers.base.Controller` wrapping
  the law and a transformation.

The law (errors e1 = x1, e2 = x2, e3 = f1, e4 = J1 x2 + J2 f1 + J3 x4, Ji = df1/dxi):

    Case 1: s = c1 e1 + c2 e2 + c3 e3 + e4,  s'_drift = c1 x2 + c2 f1 + c3 e4 + e4_drift(x),
            J = J3;
    Case 2: s = c1 e1 + c2 e2 + e3,  s'_drift = c1 x2 + c2 f1 + J1 x2 + J2 f1 + J3 x4 + J4 f2,
            J = J4;
    u_eq = -(J b)^-1 s'_drift                                                 (5.5, 5.12)
    u_sw = -(J b)^-1 [M(x) sign(s) + lambda s]                                 (5.6, 5.13)
    u = u_eq + u_sw,  M(x) = M_const + M_E ||E|| + M_xi ||xi(x)||              (5.7, 5.14)

(E = (e1, e2, e3) in Case 1, (e1, e2) in Case 2; sign(s) componentwise, replaced by
sat(s / epsilon) when the design has epsilon > 0.) Eq. 5.5 is garbled in the text; the
equivalent control here is derived from s' = 0 along the nominal flow, which is what the
text's s' = ... in 5.8 assumes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import types as nt

from osmc.controllers.base import CompiledController
from osmc.design.cascade import CascadeForm, CascadeSMCDesign, CascadeTransformation
from osmc.design.checks import EPS
from osmc.kernels import F8, LAW, VEC, address, as_form, as_input, as_map, entry, kernel, vector
from osmc.signals import sat, sign

__all__ = [
    "CascadeSlidingModeControl",
    "CascadeSlidingModeLaw",
    "CascadeTransformation",
    "solve_small",
]


# Singular to working precision, not exactly singular (the matrix J b is computed, so an
# exactly singular one comes out with a determinant or a pivot of rounding size):
# - 2 x 2: |a d - b c| <= DET_RTOL (|a d| + |b c|). fl(fl(a d) - fl(b c)) is off by at most
#   2u (|a d| + |b c|) (u = eps / 2), and entries that are two-term sums (J b, each off by
#   gamma_2 ~ 2u relatively) move a d and b c by 4u more: 6u = 3 eps, rounded up to
#   DET_RTOL = 4 eps.
# - n x n (n >= 3): a pivot |m_kk| <= n eps max |a_ij|: partial pivoting is backward stable,
#   A + dA with |dA| <= gamma_3n rho max |a_ij| (Higham, Theorem 9.5; the growth rho is
#   modest in practice), so a smaller pivot is rounding.
# (1 x 1: a single product has no cancellation, fl(x y) = x y (1 + d), so an entry is zero
# to working precision only when it is exactly zero, and the exact test is the conditioned
# one.)
DET_RTOL = 4.0 * EPS
_SOLVED, _SINGULAR_1, _SINGULAR_2, _SINGULAR_PIVOT = 0, 1, 2, 3


@kernel(nt.int64(VEC, VEC, VEC, VEC), inline=True)
def solve(A, y, z, work):
    """z = A^-1 y for an n x n matrix A (row-major, n = len(y)): closed forms for n = 1 and
    2, else Gaussian elimination with partial pivoting on ``work`` (n (n + 1) floats).
    Returns 0, or the code of the test that found A singular to working precision
    (``DET_RTOL`` above), with z NaN."""
    n = y.shape[0]
    if n == 1:
        if A[0] == 0.0:
            z[0] = np.nan
            return _SINGULAR_1
        z[0] = y[0] / A[0]
        return _SOLVED
    if n == 2:
        a, b, c, d = A[0], A[1], A[2], A[3]
        det = a * d - b * c
        if abs(det) <= DET_RTOL * (abs(a * d) + abs(b * c)):
            z[0] = z[1] = np.nan
            return _SINGULAR_2
        z[0] = (d * y[0] - b * y[1]) / det
        z[1] = (a * y[1] - c * y[0]) / det
        return _SOLVED
    m = n + 1
    biggest = 0.0
    for i in range(n * n):
        biggest = max(biggest, abs(A[i]))
    pivot_tol = n * EPS * biggest
    for i in range(n):
        for j in range(n):
            work[i * m + j] = A[i * n + j]
        work[i * m + n] = y[i]
    for k in range(n):
        p = k  # the first row of the largest |entry| in column k, as Python's max
        for i in range(k + 1, n):
            if abs(work[i * m + k]) > abs(work[p * m + k]):
                p = i
        if abs(work[p * m + k]) <= pivot_tol:
            z[:] = np.nan
            return _SINGULAR_PIVOT
        for j in range(m):
            work[k * m + j], work[p * m + j] = work[p * m + j], work[k * m + j]
        for i in range(k + 1, n):
            f = work[i * m + k] / work[k * m + k]
            for j in range(k, m):
                work[i * m + j] -= f * work[k * m + j]
    for i in range(n - 1, -1, -1):
        acc = 0.0
        for j in range(i + 1, n):
            acc += work[i * m + j] * z[j]
        z[i] = (work[i * m + n] - acc) / work[i * m + i]
    return _SOLVED


def solve_small(A: Sequence[Sequence[float]], y: Sequence[float]) -> tuple[float, ...]:
    """Solve A z = y for a small n x n matrix (:func:`solve`). Raises ZeroDivisionError
    when A is singular to working precision (``DET_RTOL`` above)."""
    n = len(y)
    flat = vector([float(v) for row in A for v in row])
    z = np.empty(n)
    code = solve(flat, vector(y), z, np.empty(n * (n + 1)))
    if code == _SINGULAR_1:
        raise ZeroDivisionError("singular 1 x 1 matrix in the cascade law")
    if code == _SINGULAR_2:
        (a, b), (c, d) = A
        det, bound = a * d - b * c, DET_RTOL * (abs(a * d) + abs(b * c))
        raise ZeroDivisionError(
            f"singular 2 x 2 matrix in the cascade law: det = {det!r}, expected "
            f"|det| > {bound:.3g} (4 eps (|a d| + |b c|))"
        )
    if code == _SINGULAR_PIVOT:
        tol = n * EPS * float(np.max(np.abs(flat)))
        raise ZeroDivisionError(
            f"singular matrix in the cascade law: pivot below {tol:.3g} (n eps max |a_ij|) "
            "in the elimination"
        )
    return tuple(z.tolist())


@kernel(F8(VEC, VEC, F8, VEC, VEC, VEC), inline=True)
def cascade_law(x, ev, xi_sq, p, work, g):
    """The law on cascade coordinates x (module docstring): ev = the form's terms (f1, J1,
    J2, J3, J4, b, then e4_drift or f2), xi_sq = ||xi(x)||^2 (0 unless M_xi != 0), p = (n,
    case, c1, c2, c3, M_const, M_E, M_xi, lambda, epsilon). Writes g = (s, u_eq, u_sw, M,
    u) (n, n, n, 1, n values); returns the solve's code (0: solved). Sums run as the list
    code's did: from 0, left to right."""
    n, case = int(p[0]), p[1]
    c1, c2, c3 = p[2], p[3], p[4]
    M_const, M_E, M_xi, lam, eps = p[5], p[6], p[7], p[8], p[9]
    nn = n * n
    f1, extra = ev[:n], ev[2 * n + 5 * nn - n :]
    J1, J2, J3 = ev[n : n + nn], ev[n + nn : n + 2 * nn], ev[n + 2 * nn : n + 3 * nn]
    J4, b = ev[n + 3 * nn : n + 4 * nn], ev[n + 4 * nn : n + 5 * nn]
    x1, x2, x4 = x[:n], x[n : 2 * n], x[3 * n : 4 * n]
    e4, drift, Jb, rhs = work[:n], work[n : 2 * n], work[2 * n : 2 * n + nn], work[2 * n + nn :]
    rhs, scratch = rhs[:n], rhs[n:]
    s, u_eq, u_sw, u = g[:n], g[n : 2 * n], g[2 * n : 3 * n], g[3 * n + 1 : 4 * n + 1]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += J1[i * n + j] * x2[j] + J2[i * n + j] * f1[j] + J3[i * n + j] * x4[j]
        e4[i] = acc
    e_sq = 0.0
    J = J3 if case == 1.0 else J4
    for i in range(n):
        if case == 1.0:
            s[i] = c1 * x1[i] + c2 * x2[i] + c3 * f1[i] + e4[i]
            drift[i] = c1 * x2[i] + c2 * f1[i] + c3 * e4[i] + extra[i]  # e4_drift
            e_sq += x1[i] * x1[i] + x2[i] * x2[i] + f1[i] * f1[i]
        else:
            s[i] = c1 * x1[i] + c2 * x2[i] + f1[i]
            acc = 0.0
            for j in range(n):
                acc += J4[i * n + j] * extra[j]  # J4 f2
            drift[i] = c1 * x2[i] + c2 * f1[i] + e4[i] + acc
            e_sq += x1[i] * x1[i] + x2[i] * x2[i]
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += J[i * n + k] * b[k * n + j]
            Jb[i * n + j] = acc
    M = M_const
    if M_E != 0.0:
        M += M_E * math.sqrt(e_sq)
    if M_xi != 0.0:
        M += M_xi * math.sqrt(xi_sq)
    g[3 * n] = M
    for i in range(n):
        rhs[i] = -drift[i]
    code = solve(Jb, rhs, u_eq, scratch)
    for i in range(n):
        sw = sat(s[i] / eps) if eps > 0.0 else sign(s[i])
        rhs[i] = -(M * sw + lam * s[i])
    code = max(code, solve(Jb, rhs, u_sw, scratch))
    for i in range(n):
        u[i] = u_eq[i] + u_sw[i]
    return code


def _work(n: int) -> np.ndarray:
    return np.empty(3 * n + n * n + n * (n + 1))


class CascadeSlidingModeLaw:
    """The cascaded-form sliding-mode law on cascade coordinates (no internal state): the
    kernel :func:`cascade_law`, fed with the form's terms.

    Args:
        design: the frozen result of :func:`~osmc.design.cascade.cascade_smc_design`.
        form: the same :class:`~osmc.design.cascade.CascadeForm` the design checked.

    Calling ``law(x)`` with the 4n cascade coordinates returns ``(u, s, u_eq, u_sw, M)``:
    tuples of n floats for u, s, u_eq, u_sw and the float M(x). Raises ZeroDivisionError
    where J b is singular to working precision.
    """

    def __init__(self, design: CascadeSMCDesign, form: CascadeForm) -> None:
        if int(form.n) != design.n:
            raise ValueError(f"form.n={form.n!r} does not match the design's n={design.n!r}")
        self.form = form
        self.n = design.n
        self.case = design.case
        self.c = tuple(float(v) for v in design.c)
        self.M_const = float(design.M_const)
        self.M_E = float(design.M_E)
        self.M_xi = float(design.M_xi)
        self.lam = float(design.lam)
        self.epsilon = float(design.epsilon)
        c3 = self.c[2] if self.case == 1 else 0.0
        gains = (self.M_const, self.M_E, self.M_xi, self.lam, self.epsilon)
        self.p = vector([self.n, self.case, self.c[0], self.c[1], c3, *gains])
        self._work = _work(self.n)

    def __call__(
        self, x: Sequence[float]
    ) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], tuple[float, ...], float]:
        n = self.n
        ev = vector(self.form.evaluate(x, self.case))
        xi_sq = 0.0
        if self.M_xi != 0.0:
            xi_sq = sum(v * v for v in self.form.xi(x))
        g = np.empty(4 * n + 1)
        if entry(cascade_law)(vector(x), ev, xi_sq, self.p, self._work, g):
            solve_small(self._work[2 * n : 2 * n + n * n].reshape(n, n).tolist(), [1.0] * n)
        out = g.tolist()
        return (
            tuple(out[3 * n + 1 :]),
            tuple(out[:n]),
            tuple(out[n : 2 * n]),
            (tuple(out[2 * n : 3 * n])),
            out[3 * n],
        )


@kernel(LAW)
def cascade_sliding_mode(t, x, p, z, u, g, parts):
    """Plant state -> cascade x (parts[0:2], a MAP) -> the form's terms (parts[2:4], a
    FORM) and ||xi(x)||^2 (parts[4:6], a MAP, where M_xi != 0) -> :func:`cascade_law` ->
    the plant's input (parts[6:8], an INPUT). p = (the law's 10, offsets of the
    transformation's, the form's and their end, ...); z: scratch."""
    n, case = int(p[0]), p[1]
    o_tr, o_form, o_end = int(p[10]), int(p[11]), int(p[12])
    to_cascade = as_map(parts[0], parts[1])
    terms = as_form(parts[2], parts[3])
    to_input = as_input(parts[6], parts[7])
    nn = n * n
    xc, ev = z[: 4 * n], z[4 * n : 4 * n + 2 * n + 5 * nn]
    xi, work = z[6 * n + 5 * nn : 7 * n + 5 * nn], z[7 * n + 5 * nn :]
    to_cascade(x, p[o_tr:o_form], xc)
    terms(case, xc, p[o_form:o_end], ev)
    xi_sq = 0.0
    if p[7] != 0.0:
        as_map(parts[4], parts[5])(xc, p[o_form:o_end], xi)
        for i in range(n):
            xi_sq += xi[i] * xi[i]
    cascade_law(xc, ev, xi_sq, p[:10], work, g)
    to_input(x, xc, g[3 * n + 1 : 4 * n + 1], p[o_tr:o_form], u)


class CascadeSlidingModeControl(CompiledController):
    """Controller: plant state -> cascade x -> law -> cascade u -> plant input.

    Args:
        design: the frozen cascade SMC design.
        form: the cascade form the design checked.
        transformation: the plant <-> cascade map (default: identity).
        input_names: names of the plant inputs (default ``("u",)`` for n = 1, else
            ``("u1", ..., "un")``).

    Diagnostics: s, u_eq, u_sw (each n values, named with an index when n > 1), the
    switching gain M, and the cascade control u (``u_cascade``; differs from the plant input
    when the transformation maps it, e.g. the TORA's v). Compiled (kernel
    ``cascade_sliding_mode``) when the form and the transformation have kernels; from
    Python otherwise, through the same :func:`cascade_law`.
    """

    def __init__(
        self,
        design: CascadeSMCDesign,
        form: CascadeForm,
        transformation: CascadeTransformation | None = None,
        *,
        input_names: Sequence[str] | None = None,
    ) -> None:
        self.law = CascadeSlidingModeLaw(design, form)
        self.transformation = transformation or CascadeTransformation()
        n = design.n
        idx = [""] if n == 1 else [str(i + 1) for i in range(n)]
        self.input_names = (
            tuple(input_names) if input_names is not None else tuple(f"u{i}" for i in idx)
        )
        names = []
        for stem in ("s", "u_eq", "u_sw"):
            names += [f"{stem}{i}" for i in idx]
        names.append("M")
        names += [f"u_cascade{i}" for i in idx]
        self.diagnostic_names = tuple(names)
        tr = self.transformation
        self._python = form.kernel is None or not tr.compiled()
        if self._python:
            return
        o_tr = 13
        o_form = o_tr + len(tr.p)
        p = vector([*self.law.p, o_tr, o_form, o_form + len(form.p), *tr.p, *form.p])
        xi = form.xi_kernel if form.xi_kernel is not None else tr.cascade_kernel  # unused then
        parts = [*address(tr.cascade_kernel), *address(form.kernel), *address(xi)]
        parts += address(tr.input_kernel)
        z = np.zeros(7 * n + 5 * n * n + len(_work(n)))
        self._use(cascade_sliding_mode, p, z, parts)

    def compiled(self):
        return None if self._python else self._kernel

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        del t0
        x = self.transformation.to_cascade([float(v) for v in x0])
        if len(x) != 4 * self.law.n:
            raise ValueError(
                f"x0 maps to {len(x)} cascade coordinates, the law needs {4 * self.law.n}"
            )

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if not self._python:
            return super().__call__(t, x)
        tr = self.transformation
        xc = tr.to_cascade(x)
        u, s, u_eq, u_sw, M = self.law(xc)
        return tr.to_plant_input(x, xc, u), (*s, *u_eq, *u_sw, M, *u)
