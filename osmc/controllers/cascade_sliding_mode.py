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

from osmc.controllers.base import Controller
from osmc.design.cascade import CascadeForm, CascadeSMCDesign, CascadeTransformation
from osmc.design.checks import EPS
from osmc.signals import boundary_layer, sign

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


def solve_small(A: Sequence[Sequence[float]], y: Sequence[float]) -> tuple[float, ...]:
    """Solve A z = y for a small n x n matrix of Python floats (Gaussian elimination with
    partial pivoting; closed forms for n = 1 and 2). Raises ZeroDivisionError when A is
    singular to working precision (``DET_RTOL`` above)."""
    n = len(y)
    if n == 1:
        return (y[0] / A[0][0],)
    if n == 2:
        a, b = A[0]
        c, d = A[1]
        det = a * d - b * c
        bound = DET_RTOL * (abs(a * d) + abs(b * c))
        if abs(det) <= bound:
            raise ZeroDivisionError(
                f"singular 2 x 2 matrix in the cascade law: det = {det!r}, expected "
                f"|det| > {bound:.3g} (4 eps (|a d| + |b c|))"
            )
        return ((d * y[0] - b * y[1]) / det, (a * y[1] - c * y[0]) / det)
    M = [[float(v) for v in row] + [float(y[i])] for i, row in enumerate(A)]
    pivot_tol = n * EPS * max(abs(float(v)) for row in A for v in row)
    for k in range(n):
        p = max(range(k, n), key=lambda i: abs(M[i][k]))
        if abs(M[p][k]) <= pivot_tol:
            raise ZeroDivisionError(
                f"singular matrix in the cascade law: pivot {M[p][k]!r} at step {k}, expected "
                f"|pivot| > {pivot_tol:.3g} (n eps max |a_ij|)"
            )
        M[k], M[p] = M[p], M[k]
        for i in range(k + 1, n):
            f = M[i][k] / M[k][k]
            for j in range(k, n + 1):
                M[i][j] -= f * M[k][j]
    z = [0.0] * n
    for i in range(n - 1, -1, -1):
        z[i] = (M[i][n] - sum(M[i][j] * z[j] for j in range(i + 1, n))) / M[i][i]
    return tuple(z)


class CascadeSlidingModeLaw:
    """The cascaded-form sliding-mode law on cascade coordinates (no internal state).

    Args:
        design: the frozen result of :func:`~osmc.design.cascade.cascade_smc_design`.
        form: the same :class:`~osmc.design.cascade.CascadeForm` the design checked.

    Calling ``law(x)`` with the 4n cascade coordinates (Python floats) returns
    ``(u, s, u_eq, u_sw, M)``: tuples of n floats for u, s, u_eq, u_sw and the float M(x).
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
        # One or two controls: the same law unrolled, several times cheaper than the n x n
        # list code and equal to it bit for bit (the same products summed in the same order;
        # only a zero may differ in sign, where the list code's sum() starts from the integer
        # 0), as a closure over the constants (no attribute lookups per call).
        self.fn = {1: _scalar_law, 2: _pair_law}.get(self.n, lambda law: law.__call__)(self)

    def __call__(
        self, x: Sequence[float]
    ) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], tuple[float, ...], float]:
        n, form = self.n, self.form
        r = range(n)
        x1, x2, x4 = x[:n], x[n : 2 * n], x[3 * n : 4 * n]
        f1 = form.f1(x)
        f2 = form.f2(x)
        b = form.b(x)
        J1, J2, J3, J4 = form.jacobians(x)
        e4 = [sum(J1[i][j] * x2[j] + J2[i][j] * f1[j] + J3[i][j] * x4[j] for j in r) for i in r]
        if self.case == 1:
            c1, c2, c3 = self.c
            s = [c1 * x1[i] + c2 * x2[i] + c3 * f1[i] + e4[i] for i in r]
            d4 = form.e4_drift(x)
            drift = [c1 * x2[i] + c2 * f1[i] + c3 * e4[i] + d4[i] for i in r]
            J = J3
            e_sq = sum(x1[i] ** 2 + x2[i] ** 2 + f1[i] ** 2 for i in r)
        else:
            c1, c2 = self.c
            s = [c1 * x1[i] + c2 * x2[i] + f1[i] for i in r]
            drift = [c1 * x2[i] + c2 * f1[i] + e4[i] + sum(J4[i][j] * f2[j] for j in r) for i in r]
            J = J4
            e_sq = sum(x1[i] ** 2 + x2[i] ** 2 for i in r)
        Jb = [[sum(J[i][k] * b[k][j] for k in r) for j in r] for i in r]
        M = self.M_const
        if self.M_E != 0.0:
            M += self.M_E * math.sqrt(e_sq)
        if self.M_xi != 0.0:
            M += self.M_xi * math.sqrt(sum(v * v for v in form.xi(x)))
        eps = self.epsilon
        sw = [boundary_layer(si, eps) if eps > 0.0 else sign(si) for si in s]
        u_eq = solve_small(Jb, [-d for d in drift])
        u_sw = solve_small(Jb, [-(M * sw[i] + self.lam * s[i]) for i in r])
        u = tuple(u_eq[i] + u_sw[i] for i in r)
        return u, tuple(s), u_eq, u_sw, M


def _constants(law: CascadeSlidingModeLaw) -> tuple:
    """What the unrolled laws bind once: the form's evaluate and xi, the case, c1..c3 (c3 = 0
    in Case 2) and the gains M_const, M_E, M_xi, lambda, epsilon."""
    case1 = law.case == 1
    c3 = law.c[2] if case1 else 0.0
    return (
        law.form.evaluate,
        law.form.xi,
        law.case,
        case1,
        law.c[0],
        law.c[1],
        c3,
        law.M_const,
        law.M_E,
        law.M_xi,
        law.lam,
        law.epsilon,
    )


def _scalar_law(law: CascadeSlidingModeLaw):
    """``law.fn`` for one control: the law unrolled for n = 1."""
    evaluate, xi, case, case1, c1, c2, c3, M_const, M_E, M_xi, lam, eps = _constants(law)
    with_E, with_xi, layer = M_E != 0.0, M_xi != 0.0, eps > 0.0
    sqrt = math.sqrt

    def scalar(x: Sequence[float]):
        x1, x2, _, x4 = x
        f1, J1, J2, J3, J4, b, extra = evaluate(x, case)
        e4 = J1 * x2 + J2 * f1 + J3 * x4
        if case1:
            s = c1 * x1 + c2 * x2 + c3 * f1 + e4
            drift = c1 * x2 + c2 * f1 + c3 * e4 + extra  # e4_drift
            Jb = J3 * b
            e_sq = (x1**2 + x2**2 + f1**2) if with_E else 0.0
        else:
            s = c1 * x1 + c2 * x2 + f1
            drift = c1 * x2 + c2 * f1 + e4 + J4 * extra  # f2
            Jb = J4 * b
            e_sq = (x1**2 + x2**2) if with_E else 0.0
        if Jb == 0.0:  # exact: a single product has no cancellation (DET_RTOL above)
            raise ZeroDivisionError("singular 1 x 1 matrix in the cascade law")
        M = M_const
        if with_E:
            M += M_E * sqrt(e_sq)
        if with_xi:
            M += M_xi * sqrt(sum(v * v for v in xi(x)))
        if layer:  # boundary_layer(s, eps), inlined
            sw = s / eps
            sw = 1.0 if sw > 1.0 else (-1.0 if sw < -1.0 else sw)
        else:  # sign(s), inlined
            sw = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        u_eq = -drift / Jb
        u_sw = -(M * sw + lam * s) / Jb
        return (u_eq + u_sw,), (s,), (u_eq,), (u_sw,), M

    return scalar


def _pair_law(law: CascadeSlidingModeLaw):
    """``law.fn`` for two controls: the law unrolled for n = 2, 2 x 2 solves in closed form."""
    evaluate, xi, case, case1, c1, c2, c3, M_const, M_E, M_xi, lam, eps = _constants(law)
    with_E, with_xi, layer = M_E != 0.0, M_xi != 0.0, eps > 0.0
    sqrt, det_rtol = math.sqrt, DET_RTOL

    def pair(x: Sequence[float]):
        x1a, x1b, x2a, x2b, _, _, x4a, x4b = x
        # fmt: off
        (
            fa, fb,                  # f1
            p00, p01, p10, p11,      # J1
            q00, q01, q10, q11,      # J2
            r00, r01, r10, r11,      # J3
            s00, s01, s10, s11,      # J4
            b00, b01, b10, b11,      # b
            ea, eb,                  # e4_drift (Case 1) or f2 (Case 2)
        ) = evaluate(x, case)
        # fmt: on
        e4a = (p00 * x2a + q00 * fa + r00 * x4a) + (p01 * x2b + q01 * fb + r01 * x4b)
        e4b = (p10 * x2a + q10 * fa + r10 * x4a) + (p11 * x2b + q11 * fb + r11 * x4b)
        if case1:
            sa = c1 * x1a + c2 * x2a + c3 * fa + e4a
            sb = c1 * x1b + c2 * x2b + c3 * fb + e4b
            drift_a = c1 * x2a + c2 * fa + c3 * e4a + ea  # e4_drift
            drift_b = c1 * x2b + c2 * fb + c3 * e4b + eb
            j00, j01, j10, j11 = r00, r01, r10, r11  # J = J3
            e_sq = ((x1a**2 + x2a**2 + fa**2) + (x1b**2 + x2b**2 + fb**2)) if with_E else 0.0
        else:
            sa = c1 * x1a + c2 * x2a + fa
            sb = c1 * x1b + c2 * x2b + fb
            j00, j01, j10, j11 = s00, s01, s10, s11  # J = J4; (ea, eb) = f2
            drift_a = c1 * x2a + c2 * fa + e4a + (j00 * ea + j01 * eb)
            drift_b = c1 * x2b + c2 * fb + e4b + (j10 * ea + j11 * eb)
            e_sq = ((x1a**2 + x2a**2) + (x1b**2 + x2b**2)) if with_E else 0.0
        a, bb = j00 * b00 + j01 * b10, j00 * b01 + j01 * b11  # Jb = [[a, bb], [c, dd]]
        c, dd = j10 * b00 + j11 * b10, j10 * b01 + j11 * b11
        M = M_const
        if with_E:
            M += M_E * sqrt(e_sq)
        if with_xi:
            M += M_xi * sqrt(sum(v * v for v in xi(x)))
        if layer:  # boundary_layer(s, eps), inlined
            swa, swb = sa / eps, sb / eps
            swa = 1.0 if swa > 1.0 else (-1.0 if swa < -1.0 else swa)
            swb = 1.0 if swb > 1.0 else (-1.0 if swb < -1.0 else swb)
        else:  # sign(s), inlined
            swa = 1.0 if sa > 0.0 else (-1.0 if sa < 0.0 else 0.0)
            swb = 1.0 if sb > 0.0 else (-1.0 if sb < 0.0 else 0.0)
        # solve_small's 2 x 2 closed form, inlined for both right-hand sides.
        det = a * dd - bb * c
        bound = det_rtol * (abs(a * dd) + abs(bb * c))  # solve_small's test
        if abs(det) <= bound:
            raise ZeroDivisionError(
                f"singular 2 x 2 matrix in the cascade law: det = {det!r}, expected "
                f"|det| > {bound:.3g} (4 eps (|a d| + |b c|))"
            )
        ya, yb = -drift_a, -drift_b
        eq_a, eq_b = (dd * ya - bb * yb) / det, (a * yb - c * ya) / det
        ya, yb = -(M * swa + lam * sa), -(M * swb + lam * sb)
        sw_a, sw_b = (dd * ya - bb * yb) / det, (a * yb - c * ya) / det
        return (eq_a + sw_a, eq_b + sw_b), (sa, sb), (eq_a, eq_b), (sw_a, sw_b), M

    return pair


class CascadeSlidingModeControl(Controller):
    """Controller: plant state -> cascade x -> law -> cascade u -> plant input.

    Args:
        design: the frozen cascade SMC design.
        form: the cascade form the design checked.
        transformation: the plant <-> cascade map (default: identity).
        input_names: names of the plant inputs (default ``("u",)`` for n = 1, else
            ``("u1", ..., "un")``).

    Diagnostics: s, u_eq, u_sw (each n values, named with an index when n > 1), the
    switching gain M, and the cascade control u (``u_cascade``; differs from the plant input
    when the transformation maps it, e.g. the TORA's v).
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
        # Hot path: the bound methods, looked up once.
        self._law = self.law.fn
        self._to_cascade = self.transformation.to_cascade
        self._to_plant_input = self.transformation.to_plant_input

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        del t0
        x = self.transformation.to_cascade([float(v) for v in x0])
        if len(x) != 4 * self.law.n:
            raise ValueError(
                f"x0 maps to {len(x)} cascade coordinates, the law needs {4 * self.law.n}"
            )

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        xc = self._to_cascade(x)
        u, s, u_eq, u_sw, M = self._law(xc)
        return self._to_plant_input(x, xc, u), (*s, *u_eq, *u_sw, M, *u)
