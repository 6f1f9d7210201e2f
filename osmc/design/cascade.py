"""Sliding-mode control of underactuated systems in the cascaded normal form (§5.2, eqs 5.2-5.16).

The plant, in cascade coordinates x = [x1; x2; x3; x4] with every block x_i in R^n, is

    x1' = x2 + d1
    x2' = f1(x) + d2                                                         (5.2)
    x3' = x4
    x4' = f2(x) + b(x) u + d3,        u in R^n, b(x) invertible.

Error variables (l. 5700-5720): e1 = x1, e2 = x2, e3 = f1(x),
e4 = J1 x2 + J2 f1 + J3 x4 with Ji = df1/dxi (n x n), i.e. e4 = e3' along the nominal flow.

Case 1 (df1/dx4 = 0, df1/dx3 invertible): s = c1 e1 + c2 e2 + c3 e3 + e4; on s = 0 the
nominal error dynamics are E1' = A_n1 E1 with A_n1 = [[0, I, 0], [0, 0, I], [-c1 I, -c2 I,
-c3 I]] (5.9-5.10).
Case 2 (df1/dx4 invertible): s = c1 e1 + c2 e2 + e3; on s = 0, E2' = A_n2 E2 with
A_n2 = [[0, I], [-c1 I, -c2 I]] (5.15-5.16).

The law (``osmc.controllers.cascade_sliding_mode``) is u = u_eq + u_sw with
u_eq = -(J b)^-1 s'_drift (5.5, 5.12) and u_sw = -(J b)^-1 [M sign(s) + lambda s] (5.6, 5.13),
J = J3 (Case 1) or J4 (Case 2).

What the plant-specific part must supply is the :class:`CascadeForm` interface below; this
module checks it (Assumptions 1-3, the consistency of its Jacobians and of ``e4_drift`` with
finite differences) and produces the frozen :class:`CascadeSMCDesign`.

Decisions where the text is under-specified or wrong (each tested):

- **Sliding-dynamics check.** The text requires A_n Hurwitz and
  gamma = max{d1, d2, beta1 d1 + beta2 d2} < lambda_left(-A_n) (l. 5905). Its proof (5.11)
  needs gamma < lambda_min(Q) / (2 lambda_max(P)) with P A_n + A_n' P = -Q, and it claims
  that with Q = I, lambda_max(P) = 1 / (2 lambda_left(-A_n)) (l. 5993). That equality holds
  only for a *normal* A_n; for the companion matrix A_n it is false (lambda_max(P) is larger),
  so the text's condition is necessary, not sufficient. The design reports both numbers:
  ``lambda_left`` (the text's bound) and ``lyapunov_margin`` = 1 / (2 lambda_max(P)) with
  Q = I (the bound the proof actually gives), and the flags ``text_condition`` and
  ``lyapunov_condition``.
- **Actual sliding dynamics.** When the "disturbances" are known functions of the state
  (the fictitious d2 = 11 eps x3 of the TORA, l. 6170), the dynamics on s = 0 are not
  E' = A_n E but the zero dynamics of the true plant. ``CascadeForm.known_disturbance``
  lets the form say so; the design then linearises the true cascade dynamics and the
  surface at the origin and reports the eigenvalues of the true linearised sliding dynamics
  (``actual_sliding_eigenvalues``), the decisive local check.
- **Switching gain.** The text's M is state dependent,
  M = (c1 d1 + c2 d2 + c3 beta1 d1 + c3 beta2 d2) ||E1|| + beta3 (d3 + d4 ||xi(x)||) + rho
  (Case 1, l. 5925) or (c1 d1 + c2 d2 + beta1 d1 + beta2 d2) ||E2|| + beta4 (d3 + d4 ||xi||)
  + rho (Case 2, l. 6040), while its tables print a constant M next to rho (Tables 5.2, 5.4).
  The law uses M(x) = M_const + M_E ||E|| + M_xi ||xi(x)||: with a printed constant M the
  design has M_const = M, M_E = M_xi = 0 (and refuses M < rho, since the text's M is rho plus
  nonnegative terms); with ``M=None`` and :class:`DisturbanceBounds` it builds the text's
  formula, with |c_i| in place of c_i (same for the text's positive c) and the terms
  (de4/dx1) d1 + (de4/dx2) d2 of s' that the text's 5.8 omits, bounded by
  ``beta_e4_1``/``beta_e4_2`` (default 0: the text's formula exactly).
- **Positivity of c.** The text asks for positive c_i (l. 5817); positive c is necessary for
  A_n Hurwitz anyway. ``sliding_check="nominal"`` (default, the text's criterion) refuses a
  c whose A_n is not Hurwitz. Where the true sliding dynamics differ from the nominal ones
  (known disturbances) the text's criterion can be the wrong one (for the TORA no c with
  A_n1 Hurwitz gives stable true sliding dynamics); ``sliding_check="actual"`` refuses a c
  whose true linearised sliding dynamics are not Hurwitz instead, and
  :func:`surface_for_sliding_poles` places those poles (single input, Case 1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from osmc.design.checks import EPS, check_positive, is_hurwitz, numerical_rank
from osmc.kernels import INPUT, MAP, entry, kernel, vector

__all__ = [
    "CascadeForm",
    "CascadeSMCDesign",
    "CascadeTransformation",
    "DisturbanceBounds",
    "cascade_smc_design",
    "companion_from_poles",
    "error_variables",
    "linearised_cascade",
    "sliding_matrix",
    "surface_for_sliding_poles",
    "surface_rows",
    "zero_dynamics_eigenvalues",
]

Matrix = tuple[tuple[float, ...], ...]
Vector = tuple[float, ...]


# ------------------------------------------------------------------------ the interface
class CascadeForm:
    """The plant-specific part of eq. 5.2, in cascade coordinates.

    Every method takes the cascade state ``x`` as a flat sequence of 4n floats in the order
    [x1 (n), x2 (n), x3 (n), x4 (n)] and returns plain Python floats: vectors as tuples of
    n floats, n x n matrices as tuples of n row tuples. Subclasses set the class attribute
    ``n`` (the block size; the number of controls) and give:

    - ``f1(x)``: the function f1 of 5.2 (x2' = f1 + d2), n-vector;
    - ``f2(x)``: the drift f2 of x4' = f2 + b u + d3, n-vector;
    - ``b(x)``: the input matrix b (invertible), n x n;
    - ``jacobians(x)``: (J1, J2, J3, J4), Ji = df1/dxi, each n x n;
    - ``e4_drift(x)`` (Case 1 only): the time derivative of e4 = J1 x2 + J2 f1 + J3 x4
      along the nominal flow with u = 0 and no disturbance, x' = (x2, f1, x4, f2), so that
      e4' = e4_drift(x) + J3 b u. (It contains the second derivatives of f1 and J3 f2.)

    either as these methods (a form written in Python: the law then evaluates it from
    Python each period) or once, as a kernel (``osmc.kernels.FORM``, ``(case, x, p, out)``
    writing :meth:`evaluate`'s values) set with :meth:`_use`: the methods above then read
    it, and the law runs compiled.

    Optional:

    - ``known_disturbance(x)``: (d1, d2, d3), each an n-vector, when some "disturbances"
      are known functions of the state (the fictitious terms introduced to meet Assumptions
      2-3, e.g. the TORA's d2 = 11 eps x3). The design uses it only to check the true
      sliding dynamics; the law never uses it. Default ``None`` (no known part).
    - ``xi(x)``: the known vector field of Assumption 8 (``||d3|| < d3 + d4 ||xi(x)||``),
      needed only when a state-dependent switching gain with d4 > 0 is designed (for a
      compiled form: ``xi_kernel``, a ``MAP`` kernel of x, with parameters ``p``).

    The design procedure checks ``jacobians`` and ``e4_drift`` against central finite
    differences of ``f1`` and of e4 at the sample points it is given, so an inconsistent
    form is refused at design time.
    """

    n: int = 1
    kernel: Any = None
    xi_kernel: Any = None
    p: np.ndarray = np.zeros(0)

    def _use(self, kernel_: Any, p: Sequence[float], xi_kernel: Any = None) -> None:
        self.kernel, self.p, self.xi_kernel = kernel_, vector(p), xi_kernel

    def _terms(self, x: Sequence[float], case: int) -> np.ndarray:
        n = self.n
        out = np.empty(2 * n + 5 * n * n)
        entry(self.kernel)(float(case), vector(x), self.p, out)
        return out

    def _written(self, name: str) -> NotImplementedError:
        return NotImplementedError(f"{type(self).__name__} gives neither {name} nor a kernel")

    def f1(self, x: Sequence[float]) -> Vector:
        if self.kernel is None:
            raise self._written("f1(x)")
        return tuple(self._terms(x, 2)[: self.n].tolist())

    def f2(self, x: Sequence[float]) -> Vector:
        if self.kernel is None:
            raise self._written("f2(x)")
        return tuple(self._terms(x, 2)[-self.n :].tolist())

    def b(self, x: Sequence[float]) -> Matrix:
        return self.jacobians_and_b(x)[4]

    def jacobians(self, x: Sequence[float]) -> tuple[Matrix, Matrix, Matrix, Matrix]:
        return self.jacobians_and_b(x)[:4]

    def jacobians_and_b(self, x: Sequence[float]) -> tuple[Matrix, ...]:
        """(J1, J2, J3, J4, b) from the kernel."""
        if self.kernel is None:
            raise self._written("jacobians(x) and b(x)")
        n = self.n
        flat = self._terms(x, 2)[n : n + 5 * n * n].tolist()
        rows = [tuple(flat[i : i + n]) for i in range(0, 5 * n * n, n)]
        return tuple(tuple(rows[k : k + n]) for k in range(0, 5 * n, n))

    def e4_drift(self, x: Sequence[float]) -> Vector:
        if self.kernel is None:
            raise NotImplementedError(
                f"{type(self).__name__} must implement e4_drift(x) for Case 1 (df1/dx4 = 0)"
            )
        return tuple(self._terms(x, 1)[-self.n :].tolist())

    def known_disturbance(self, x: Sequence[float]) -> tuple[Vector, Vector, Vector] | None:
        del x
        return None

    def evaluate(self, x: Sequence[float], case: int) -> tuple[float, ...]:
        """What the law needs at ``x``, in one flat tuple of 2n + 5n^2 floats: f1 (n), then
        J1, J2, J3, J4 and b (n x n each, row by row), then e4_drift (Case 1) or f2 (Case
        2) (n): the kernel's values, or the methods' for a form written in Python."""
        if self.kernel is not None:
            return tuple(self._terms(x, case).tolist())
        matrices = (*self.jacobians(x), self.b(x))
        return (
            *self.f1(x),
            *(v for matrix in matrices for row in matrix for v in row),
            *(self.e4_drift(x) if case == 1 else self.f2(x)),
        )

    def xi(self, x: Sequence[float]) -> Vector:
        if self.xi_kernel is not None:
            out = np.empty(self.n)
            entry(self.xi_kernel)(vector(x), self.p, out)
            return tuple(out.tolist())
        raise NotImplementedError(
            f"{type(self).__name__} must implement xi(x) for a switching gain with d4 > 0"
        )


@kernel(MAP)
def identity_map(x, p, out):
    """out = x."""
    for i in range(x.shape[0]):
        out[i] = x[i]


@kernel(INPUT)
def identity_input(state, x, u, p, out):
    """out = u."""
    for i in range(u.shape[0]):
        out[i] = u[i]


class CascadeTransformation:
    """The plant-specific map between a plant's own coordinates and the cascade form:
    ``to_cascade(state) -> x`` (the 4n cascade coordinates) and ``to_plant_input(state, x,
    u) -> tuple`` (the plant's inputs from the cascade control u, given the plant state and
    its cascade image).

    A transformation gives both as kernels, ``cascade_kernel`` (``osmc.kernels.MAP`` of the
    plant state) and ``input_kernel`` (``INPUT``: (state, x, u, p, out)) with parameters
    ``p`` (set by :meth:`_use`), which the methods call; or overrides the methods in Python
    (the law then runs from Python). This base class is the identity, both ways.
    """

    cascade_kernel: Any = identity_map
    input_kernel: Any = identity_input
    p: np.ndarray = np.zeros(0)
    n_cascade: int | None = None  # cascade coordinates, when they are not as many as states
    n_inputs: int | None = None  # plant inputs, when they are not the n cascade controls

    def _use(self, cascade_kernel: Any, input_kernel: Any, p: Sequence[float]) -> None:
        self.cascade_kernel, self.input_kernel, self.p = cascade_kernel, input_kernel, vector(p)

    def compiled(self) -> bool:
        """Whether the maps are the kernels (not methods written in Python)."""
        base = CascadeTransformation
        return type(self).to_cascade is base.to_cascade and (
            type(self).to_plant_input is base.to_plant_input
        )

    def to_cascade(self, state: Sequence[float]) -> Sequence[float]:
        state = vector(state)
        out = np.empty(self.n_cascade or len(state))
        entry(self.cascade_kernel)(state, self.p, out)
        return tuple(out.tolist())

    def to_plant_input(
        self, state: Sequence[float], x: Sequence[float], u: Sequence[float]
    ) -> tuple[float, ...]:
        u = vector(u)
        out = np.empty(self.n_inputs or len(u))
        entry(self.input_kernel)(vector(state), vector(x), u, self.p, out)
        return tuple(out.tolist())


def error_variables(form: CascadeForm, x: Sequence[float]) -> tuple[Vector, Vector, Vector, Vector]:
    """(e1, e2, e3, e4) of l. 5700-5720 at the cascade state ``x`` (tuples of n floats)."""
    n = form.n
    x = [float(v) for v in x]
    x2, x4 = x[n : 2 * n], x[3 * n : 4 * n]
    f1 = form.f1(x)
    J1, J2, J3, _ = form.jacobians(x)
    e4 = tuple(
        sum(J1[i][j] * x2[j] + J2[i][j] * f1[j] + J3[i][j] * x4[j] for j in range(n))
        for i in range(n)
    )
    return tuple(x[:n]), tuple(x2), tuple(f1), e4


# ------------------------------------------------------------------- sliding matrices
def sliding_matrix(c: Sequence[float], n: int = 1) -> np.ndarray:
    """A_n1 (len(c) == 3, eq. 5.9) or A_n2 (len(c) == 2, eq. 5.15): the block companion
    matrix kron(A11, I_n) with A11 = [[0, 1, 0], [0, 0, 1], [-c1, -c2, -c3]] (or its 2 x 2
    analogue)."""
    c = np.asarray(c, dtype=float)
    k = c.shape[0]
    A11 = np.zeros((k, k))
    A11[:-1, 1:] = np.eye(k - 1)
    A11[-1, :] = -c
    return np.kron(A11, np.eye(n))


def companion_from_poles(poles: Sequence[complex]) -> tuple[float, ...]:
    """c = (c1, ..., ck) with det(sI - A11) = s^k + c_k s^(k-1) + ... + c1 having the given
    roots (complex poles in conjugate pairs). Raises ValueError for a pole with Re >= 0 or
    an unpaired complex pole."""
    poles = np.asarray(poles, dtype=complex)
    if poles.ndim != 1 or poles.shape[0] not in (2, 3):
        raise ValueError(f"poles must be 2 (Case 2) or 3 (Case 1) values, got {poles.tolist()}")
    if np.any(poles.real >= 0.0):
        raise ValueError(f"poles must have negative real parts, got {poles.tolist()}")
    coeffs = np.poly(poles)  # [1, a_{k-1}, ..., a_0]
    if np.max(np.abs(coeffs.imag)) > 1e-9 * max(1.0, float(np.max(np.abs(coeffs)))):
        raise ValueError(f"complex poles must come in conjugate pairs, got {poles.tolist()}")
    return tuple(float(v) for v in coeffs.real[1:][::-1])


# ------------------------------------------------------------------- bounds and result
@dataclass(frozen=True)
class DisturbanceBounds:
    """The constants of Assumptions 4-8 (l. 5740-5800), all >= 0 (dimensionless ratios of
    the disturbance norms to ||E||, except d3 which has the unit of x4').

    d1, d2: ||d1|| < d1 ||E||, ||d2|| < d2 ||E|| (E = E1 in Case 1, E2 in Case 2);
    d3, d4: ||d3|| < d3 + d4 ||xi(x)||;
    beta1, beta2: bounds on ||df1/dx1||, ||df1/dx2|| (row-sum norm);
    beta_u: beta3 (Case 1, bound on ||df1/dx3||) or beta4 (Case 2, on ||df1/dx4||);
    beta_e4_1, beta_e4_2 (Case 1 only): bounds on ||de4/dx1|| and ||de4/dx2||. The text's
        M (5.6) omits the terms (de4/dx1) d1 + (de4/dx2) d2 that the disturbances put into
        e4' (its 5.8 lists c1 d1 + c2 d2 + c3 (J1 d1 + J2 d2) + J3 d3 only); the default 0
        gives the text's M exactly, which is right when e4 depends on x3 and x4 only (the
        quadrotor) but not for the TORA (de4/dx2 = -1).
    """

    d1: float = 0.0
    d2: float = 0.0
    d3: float = 0.0
    d4: float = 0.0
    beta1: float = 0.0
    beta2: float = 0.0
    beta_u: float = 0.0
    beta_e4_1: float = 0.0
    beta_e4_2: float = 0.0

    def __post_init__(self) -> None:
        names = ("d1", "d2", "d3", "d4", "beta1", "beta2", "beta_u", "beta_e4_1", "beta_e4_2")
        for name in names:
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"DisturbanceBounds.{name} must be finite and >= 0, got {v!r}")

    def gamma(self, case: int) -> float:
        """The perturbation bound of the sliding dynamics: max{d1, d2, beta1 d1 + beta2 d2}
        (Case 1, l. 5985) or max{d1, d2} (Case 2, l. 6075)."""
        if case == 1:
            return max(self.d1, self.d2, self.beta1 * self.d1 + self.beta2 * self.d2)
        return max(self.d1, self.d2)


@dataclass(frozen=True)
class CascadeSMCDesign:
    """The frozen result of :func:`cascade_smc_design`.

    Attributes:
        case: 1 (s = c1 e1 + c2 e2 + c3 e3 + e4) or 2 (s = c1 e1 + c2 e2 + e3).
        n: block size (number of controls).
        c: surface coefficients (c1, c2, c3) or (c1, c2).
        M_const, M_E, M_xi: switching gain M(x) = M_const + M_E ||E|| + M_xi ||xi(x)||.
        rho: the reaching margin rho of the text (> 0).
        lam: the proportional reaching gain lambda (> 0).
        epsilon: boundary-layer width of sign(s) (0: the text's discontinuous sign).
        A_n: the nominal sliding matrix A_n1 or A_n2 (3n x 3n or 2n x 2n).
        eigenvalues: eigenvalues of A_n (n copies of those of A11).
        lambda_left: real part of the leftmost eigenvalue of -A_n (the text's bound).
        lyapunov_margin: 1 / (2 lambda_max(P)), P A_n + A_n' P = -I (the proof's bound).
        gamma: the perturbation bound from ``bounds`` (nan when no bounds were given).
        text_condition: gamma < lambda_left (nan-safe: False without bounds).
        lyapunov_condition: gamma < lyapunov_margin.
        actual_sliding_eigenvalues: eigenvalues of the true linearised dynamics on s = 0
            (with the form's known disturbances), or ``None`` when the form has none.
        actual_sliding_hurwitz: all of them in the open left half plane (``None`` likewise).
        min_input_singular_value: smallest singular value of J b over the checked points.
        assumption3_margin: Case 1: min x3' J3(0)^-1 f1(0, 0, x3, 0) / ||x3||^2 over the
            scanned box (> 0 shows that f1(0, 0, x3, 0) = 0 only at x3 = 0; nan when no
            box was given);
            Case 2: the largest real part of the eigenvalues of -J4(0)^-1 J3(0).
    """

    case: int
    n: int
    c: tuple[float, ...]
    M_const: float
    M_E: float
    M_xi: float
    rho: float
    lam: float
    epsilon: float
    A_n: np.ndarray
    eigenvalues: np.ndarray
    lambda_left: float
    lyapunov_margin: float
    gamma: float
    text_condition: bool
    lyapunov_condition: bool
    actual_sliding_eigenvalues: np.ndarray | None
    actual_sliding_hurwitz: bool | None
    min_input_singular_value: float
    assumption3_margin: float


# ------------------------------------------------------------------ numerical checks
def _vec(v: Sequence[float], n: int, what: str) -> np.ndarray:
    arr = np.asarray(v, dtype=float).reshape(-1)
    if arr.shape[0] != n:
        raise ValueError(f"{what} must have {n} components, got {arr.tolist()}")
    return arr


def _mat(m, n: int, what: str) -> np.ndarray:
    arr = np.asarray(m, dtype=float)
    if arr.shape != (n, n):
        raise ValueError(f"{what} must be {n} x {n}, got shape {arr.shape}")
    return arr


def _e4(form: CascadeForm, x: np.ndarray) -> np.ndarray:
    return np.asarray(error_variables(form, x.tolist())[3], dtype=float)


def _nominal_flow(form: CascadeForm, x: np.ndarray) -> np.ndarray:
    n = form.n
    f1 = _vec(form.f1(x.tolist()), n, "f1(x)")
    f2 = _vec(form.f2(x.tolist()), n, "f2(x)")
    return np.concatenate([x[n : 2 * n], f1, x[3 * n :], f2])


def _check_form_consistency(form: CascadeForm, points: np.ndarray, case: int) -> None:
    """Refuse a form whose Jacobians (and, Case 1, e4_drift) disagree with central finite
    differences of f1 (and of e4 along the nominal flow) at the given points."""
    n = form.n
    for x in points:
        J = np.hstack([_mat(Ji, n, f"J{i + 1}(x)") for i, Ji in enumerate(form.jacobians(x))])
        fd = np.zeros((n, 4 * n))
        for k in range(4 * n):
            h = 1e-6 * max(1.0, abs(x[k]))
            xp, xm = x.copy(), x.copy()
            xp[k] += h
            xm[k] -= h
            fd[:, k] = (
                _vec(form.f1(xp.tolist()), n, "f1") - _vec(form.f1(xm.tolist()), n, "f1")
            ) / (2 * h)
        err = float(np.max(np.abs(J - fd)))
        if err > 1e-5 * max(1.0, float(np.max(np.abs(fd)))):
            raise ValueError(
                f"form.jacobians(x) disagree with finite differences of f1 at x={x.tolist()} "
                f"(max error {err:.3g}): jacobians={J.tolist()}, finite differences={fd.tolist()}"
            )
        if case == 1:
            F0 = _nominal_flow(form, x)
            h = 1e-6 / max(1.0, float(np.max(np.abs(F0))))
            fd4 = (_e4(form, x + h * F0) - _e4(form, x - h * F0)) / (2 * h)
            got = _vec(form.e4_drift(x.tolist()), n, "e4_drift(x)")
            err = float(np.max(np.abs(got - fd4)))
            if err > 1e-5 * max(1.0, float(np.max(np.abs(fd4)))):
                raise ValueError(
                    f"form.e4_drift(x) disagrees with the derivative of e4 along the nominal "
                    f"flow at x={x.tolist()}: e4_drift={got.tolist()}, finite difference="
                    f"{fd4.tolist()}"
                )


def _jacobian_fd(fun, x0: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = []
    for k in range(x0.shape[0]):
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        cols.append((np.asarray(fun(xp), dtype=float) - np.asarray(fun(xm), dtype=float)) / (2 * h))
    return np.column_stack(cols)


def linearised_cascade(form: CascadeForm, *, with_known_disturbance: bool = True):
    """(A, B) of the cascade dynamics 5.2 linearised at the origin (central differences),
    with the form's known disturbances included when ``with_known_disturbance``."""
    n = form.n

    def flow(x: np.ndarray) -> np.ndarray:
        F = _nominal_flow(form, x)
        d = form.known_disturbance(x.tolist()) if with_known_disturbance else None
        if d is not None:
            F = F + np.concatenate(
                [_vec(d[0], n, "d1"), _vec(d[1], n, "d2"), np.zeros(n), _vec(d[2], n, "d3")]
            )
        return F

    zero = np.zeros(4 * n)
    A = _jacobian_fd(flow, zero)
    B = np.zeros((4 * n, n))
    B[3 * n :, :] = _mat(form.b(zero.tolist()), n, "b(0)")
    return A, B


def surface_rows(form: CascadeForm, c: Sequence[float], case: int) -> np.ndarray:
    """S (n x 4n): the surface s linearised at the origin, s ~ S x."""
    n = form.n
    c = [float(v) for v in c]

    def s_of(x: np.ndarray) -> np.ndarray:
        e1, e2, e3, e4 = (np.asarray(e) for e in error_variables(form, x.tolist()))
        if case == 1:
            return c[0] * e1 + c[1] * e2 + c[2] * e3 + e4
        return c[0] * e1 + c[1] * e2 + e3

    return _jacobian_fd(s_of, np.zeros(4 * n))


def zero_dynamics_eigenvalues(A: np.ndarray, B: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Eigenvalues of the dynamics of x' = A x + B u restricted to S x = 0 by the equivalent
    control u = -(S B)^-1 S A x (the linear sliding dynamics). Needs S B invertible."""
    return np.linalg.eigvals(_zero_dynamics_matrix(A, B, S))


def _zero_dynamics_matrix(A: np.ndarray, B: np.ndarray, S: np.ndarray) -> np.ndarray:
    """N' (A - B (S B)^-1 S A) N, N an orthonormal basis of the null space of S."""
    SB = np.atleast_2d(S @ B)
    rank = numerical_rank(SB)  # numpy's matrix_rank tolerance, S.max() max(shape) eps
    if rank < SB.shape[0]:
        raise ValueError(
            f"S B must be invertible, got S B = {SB.tolist()} of numerical rank {rank} < "
            f"{SB.shape[0]}: s does not have relative degree 1"
        )
    A_eq = A - B @ np.linalg.solve(SB, S @ A)
    N = scipy.linalg.null_space(S)
    return N.T @ A_eq @ N


def _detect_case(form: CascadeForm, points: np.ndarray, tol: float) -> tuple[int, float]:
    n = form.n
    J4_zero = True
    min_sv3, min_sv4 = math.inf, math.inf
    for x in points:
        _, _, J3, J4 = (_mat(J, n, "J") for J in form.jacobians(x.tolist()))
        if np.max(np.abs(J4)) > tol:
            J4_zero = False
        min_sv3 = min(min_sv3, float(np.min(np.linalg.svd(J3, compute_uv=False))))
        min_sv4 = min(min_sv4, float(np.min(np.linalg.svd(J4, compute_uv=False))))
    if J4_zero:
        if min_sv3 <= tol:
            raise ValueError(
                "Assumption 2 fails: df1/dx4 = 0 and df1/dx3 is singular at a checked point "
                f"(smallest singular value {min_sv3!r})"
            )
        return 1, min_sv3
    if min_sv4 <= tol:
        raise ValueError(
            "Assumption 2 fails: df1/dx4 is neither zero nor invertible at every checked point "
            f"(smallest singular value {min_sv4!r})"
        )
    return 2, min_sv4


def _assumption3(form: CascadeForm, case: int, x3_box: np.ndarray | None, tol: float) -> float:
    n = form.n
    zero = np.zeros(4 * n)
    if case == 2:
        _, _, J3, J4 = (_mat(J, n, "J") for J in form.jacobians(zero.tolist()))
        # On f1(0, 0, x3, x4) = 0: x4 = -J4^-1 J3 x3 to first order, and x3' = x4.
        A3 = -np.linalg.solve(J4, J3)
        lam3 = np.linalg.eigvals(A3)
        worst = float(np.max(lam3.real))
        if not is_hurwitz(A3, lam3):  # Re lambda < -n eps ||A3||_F (checks.py)
            raise ValueError(
                "Assumption 3 fails: on f1(0, 0, x3, x4) = 0 the dynamics x3' = x4 = "
                f"-J4^-1 J3 x3 are not asymptotically stable (max Re eigenvalue {worst!r})"
            )
        return worst
    # Case 1: f1 does not depend on x4; f1(0, 0, x3) = 0 must force x3 = 0 (then x4 = x3' = 0).
    # Sufficient test on a grid of the box: x3' J3(0)^-1 f1(0, 0, x3, 0) > 0 for x3 != 0
    # (for n = 1 it is exact: f1 / x3 keeps the sign of J3(0), so 0 is the only root).
    if x3_box is None:
        return float("nan")
    J3_0 = _mat(form.jacobians(zero.tolist())[2], n, "J3(0)")
    axes = [np.linspace(-w, w, 400 if n == 1 else 41) for w in x3_box]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    worst = math.inf
    # The grid's origin (x3 = 0 up to the rounding of linspace, |x3_i| <= 2 eps w_i) is
    # skipped: there the quotient is 0 / 0.
    origin = (2.0 * EPS * float(np.linalg.norm(x3_box))) ** 2
    for x3 in grid:
        r2 = float(x3 @ x3)
        if r2 <= origin:
            continue
        x = np.concatenate([np.zeros(2 * n), x3, np.zeros(n)])
        g = np.linalg.solve(J3_0, _vec(form.f1(x.tolist()), n, "f1"))
        worst = min(worst, float(x3 @ g) / r2)
    if not worst > tol:
        raise ValueError(
            "Assumption 3 not shown: x3' J3(0)^-1 f1(0, 0, x3, 0) is not positive on the box "
            f"|x3| <= {x3_box.tolist()} (min ratio to ||x3||^2: {worst!r}); f1(0, 0, x3, 0) "
            "may vanish away from x3 = 0"
        )
    return worst


# -------------------------------------------------------------------- the procedure
def cascade_smc_design(
    form: CascadeForm,
    c: Sequence[float],
    *,
    lam: float,
    rho: float,
    M: float | None = None,
    bounds: DisturbanceBounds | None = None,
    epsilon: float = 0.0,
    samples: Sequence[Sequence[float]] | np.ndarray = (),
    x3_box: Sequence[float] | None = None,
    sliding_check: str = "nominal",
    tol: float = 1e-9,
) -> CascadeSMCDesign:
    """Check the form and the surface of §5.2.2 and freeze the cascaded-form SMC design.

    Args:
        form: the plant's cascade normal form (:class:`CascadeForm`).
        c: surface coefficients, 3 for Case 1 (df1/dx4 = 0) or 2 for Case 2 (df1/dx4
            invertible); the case is detected from df1/dx4 at the origin and ``samples``.
        lam: lambda of u_sw (> 0).
        rho: rho of the switching gain (> 0).
        M: a constant switching gain (as the tables print it), >= rho; or ``None`` to build
            the text's state-dependent M(x) from ``bounds``.
        bounds: the constants of Assumptions 4-8; needed for ``M=None`` and for gamma and
            the two perturbation conditions (reported, not enforced).
        epsilon: boundary-layer width replacing sign(s) by sat(s / epsilon); 0 keeps sign.
        samples: cascade states (4n each) at which Assumption 2, the invertibility of J b and
            the form's Jacobians and e4_drift are checked (the origin is always checked).
        x3_box: Case 1: half widths of the box of x3 scanned for Assumption 3.
        sliding_check: ``"nominal"`` (the text's criterion): refuse a c whose A_n is not
            Hurwitz; the true sliding dynamics are reported, not enforced. ``"actual"``
            (needs ``form.known_disturbance``): refuse a c whose *true* linearised sliding
            dynamics are not Hurwitz; A_n is reported, not enforced (``lambda_left`` may
            then be <= 0 and ``lyapunov_margin`` is nan).
        tol: threshold below which a singular value or ||f1|| counts as zero.

    Raises:
        ValueError: naming the value, for bad c/gains, a failed Assumption 1-3, a singular
            J b, an inconsistent form, or a c whose sliding dynamics (nominal or actual,
            per ``sliding_check``) are not Hurwitz.
    """
    n = int(form.n)
    if n < 1:
        raise ValueError(f"form.n must be >= 1, got {form.n!r}")
    c_arr = np.asarray(c, dtype=float).reshape(-1)
    if c_arr.shape[0] not in (2, 3) or not np.all(np.isfinite(c_arr)):
        raise ValueError(f"c must be 3 (Case 1) or 2 (Case 2) finite values, got {list(c)!r}")
    if sliding_check not in ("nominal", "actual"):
        raise ValueError(f"sliding_check must be 'nominal' or 'actual', got {sliding_check!r}")
    lam = check_positive("lam (lambda)", lam)
    rho = check_positive("rho", rho)
    if not (math.isfinite(epsilon) and epsilon >= 0.0):
        raise ValueError(f"epsilon must be >= 0 (0: sign law), got {epsilon!r}")

    zero = np.zeros(4 * n)
    pts = [zero]
    for i, p in enumerate(samples):
        arr = np.asarray(p, dtype=float).reshape(-1)
        if arr.shape[0] != 4 * n or not np.all(np.isfinite(arr)):
            raise ValueError(f"samples[{i}] must be a finite cascade state of length {4 * n}")
        pts.append(arr)
    points = np.array(pts)

    # Assumption 1: the origin is an equilibrium of the undisturbed x2-equation.
    f10 = _vec(form.f1(zero.tolist()), n, "f1(0)")
    if float(np.max(np.abs(f10))) > tol:
        raise ValueError(f"Assumption 1 fails: f1(0, 0, 0, 0) = {f10.tolist()}, expected 0")

    case, _ = _detect_case(form, points, tol)
    if c_arr.shape[0] != (3 if case == 1 else 2):
        raise ValueError(
            f"c={c_arr.tolist()} has {c_arr.shape[0]} values; Case {case} "
            f"({'df1/dx4 = 0' if case == 1 else 'df1/dx4 invertible'}) needs "
            f"{3 if case == 1 else 2}"
        )
    _check_form_consistency(form, points, case)
    min_sv = math.inf
    for x in points:
        J = _mat(form.jacobians(x.tolist())[2 if case == 1 else 3], n, "J")
        Jb = J @ _mat(form.b(x.tolist()), n, "b(x)")
        min_sv = min(min_sv, float(np.min(np.linalg.svd(Jb, compute_uv=False))))
    if not min_sv > tol:
        raise ValueError(f"J b is singular at a checked point (smallest singular value {min_sv!r})")
    box = None
    if x3_box is not None:
        box = np.asarray(x3_box, dtype=float).reshape(-1)
        if box.shape[0] != n or not np.all(box > 0.0):
            raise ValueError(f"x3_box must be {n} positive half widths, got {list(x3_box)!r}")
    a3 = _assumption3(form, case, box, tol)

    # The nominal sliding dynamics (5.10 / 5.16).
    A_n = sliding_matrix(c_arr, n)
    eig = np.linalg.eigvals(A_n)
    nominal_ok = is_hurwitz(A_n, eig)  # Re lambda < -n eps ||A_n||_F (checks.py)
    if sliding_check == "nominal" and not nominal_ok:
        raise ValueError(
            f"c={c_arr.tolist()} does not make the sliding matrix A_n{case} Hurwitz: "
            f"eigenvalues {np.round(eig, 6).tolist()}"
        )
    lambda_left = float(np.min((-eig).real))
    margin = float("nan")
    if nominal_ok:
        P = scipy.linalg.solve_continuous_lyapunov(A_n.T, -np.eye(A_n.shape[0]))
        margin = 1.0 / (2.0 * float(np.max(np.linalg.eigvalsh(0.5 * (P + P.T)))))

    # The true sliding dynamics when the form declares known ("fictitious") disturbances.
    actual, actual_ok = None, None
    if form.known_disturbance(zero.tolist()) is not None:
        A, B = linearised_cascade(form)
        Z = _zero_dynamics_matrix(A, B, surface_rows(form, c_arr, case))
        actual = np.linalg.eigvals(Z)
        actual_ok = is_hurwitz(Z, actual)  # Re lambda < -n eps ||Z||_F (checks.py)
    if sliding_check == "actual":
        if actual is None:
            raise ValueError(
                "sliding_check='actual' needs a form with known_disturbance(x) (there is no "
                "true sliding dynamics other than the nominal one otherwise)"
            )
        if not actual_ok:
            raise ValueError(
                f"c={c_arr.tolist()} does not make the true linearised sliding dynamics "
                f"Hurwitz: eigenvalues {np.round(actual, 6).tolist()}"
            )

    gamma = bounds.gamma(case) if bounds is not None else float("nan")
    text_ok = bool(bounds is not None and nominal_ok and gamma < lambda_left)
    lyap_ok = bool(bounds is not None and nominal_ok and gamma < margin)

    # Switching gain.
    if M is None:
        if bounds is None:
            raise ValueError("M=None (the text's state-dependent M) needs bounds")
        # |c_i|: the text's c are positive; a c chosen for the true sliding dynamics
        # (sliding_check="actual") may not be, and the bound needs magnitudes.
        c1, c2 = abs(float(c_arr[0])), abs(float(c_arr[1]))
        k = c1 * bounds.d1 + c2 * bounds.d2
        if case == 1:
            k += abs(float(c_arr[2])) * (bounds.beta1 * bounds.d1 + bounds.beta2 * bounds.d2)
            k += bounds.beta_e4_1 * bounds.d1 + bounds.beta_e4_2 * bounds.d2
        else:
            k += bounds.beta1 * bounds.d1 + bounds.beta2 * bounds.d2
        M_const = bounds.beta_u * bounds.d3 + rho
        M_E, M_xi = k, bounds.beta_u * bounds.d4
    else:
        if not (math.isfinite(M) and M >= rho):
            raise ValueError(
                f"M must be >= rho={rho!r} (the text's M is rho plus nonnegative bound terms), "
                f"got {M!r}"
            )
        M_const, M_E, M_xi = float(M), 0.0, 0.0

    A_n.setflags(write=False)
    eig.setflags(write=False)
    if actual is not None:
        actual.setflags(write=False)
    return CascadeSMCDesign(
        case=case,
        n=n,
        c=tuple(float(v) for v in c_arr),
        M_const=float(M_const),
        M_E=float(M_E),
        M_xi=float(M_xi),
        rho=rho,
        lam=lam,
        epsilon=float(epsilon),
        A_n=A_n,
        eigenvalues=eig,
        lambda_left=lambda_left,
        lyapunov_margin=margin,
        gamma=gamma,
        text_condition=text_ok,
        lyapunov_condition=lyap_ok,
        actual_sliding_eigenvalues=actual,
        actual_sliding_hurwitz=actual_ok,
        min_input_singular_value=min_sv,
        assumption3_margin=a3,
    )


def surface_for_sliding_poles(form: CascadeForm, poles: Sequence[complex]) -> tuple[float, ...]:
    """Case 1, single input (n = 1): the c = (c1, c2, c3) that places the three poles of the
    *true* linearised sliding dynamics (the form's known disturbances included) at ``poles``.

    The zeros of the transfer function u -> s (s linearised at the origin) are the
    sliding-dynamics eigenvalues; its numerator is affine in c (s is), so matching it to
    g prod(s - p_i) is a linear system in (c, g). Raises ValueError for n != 1, a bad pole
    set, or a pole set no c reaches.
    """
    if form.n != 1:
        raise ValueError(f"surface_for_sliding_poles needs a single-input form (n = 1), n={form.n}")
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (3,):
        raise ValueError(f"poles must be 3 values (Case 1 surface), got {poles.tolist()}")
    companion_from_poles(poles)  # validates stability and conjugate pairs
    A, B = linearised_cascade(form)
    base = surface_rows(form, np.zeros(3), 1)  # the c-independent part (e4)
    rows = [surface_rows(form, np.eye(3)[i], 1) - base for i in range(3)]

    import scipy.signal  # lazily: importing it costs about 1 s

    def numerator(S: np.ndarray) -> np.ndarray:
        num, _ = scipy.signal.ss2tf(A, B, S, np.zeros((1, 1)))
        out = np.zeros(5)
        out[5 - num.shape[1] :] = num[0]
        return out

    N0 = numerator(base)
    target = np.zeros(5)
    target[1:] = np.real(np.poly(poles))  # s^3 + ..., padded to degree 4
    # sum_i c_i N_i + N0 = g target: unknowns (c1, c2, c3, g).
    Amat = np.column_stack([numerator(r) for r in rows] + [-target])
    sol, *_ = np.linalg.lstsq(Amat, -N0, rcond=None)
    resid = float(np.max(np.abs(Amat @ sol + N0)))
    if numerical_rank(Amat) < 4 or resid > 1e-8 * max(1.0, float(np.max(np.abs(N0)))):
        raise ValueError(f"no surface c places the sliding poles at {poles.tolist()}")
    return tuple(float(v) for v in sol[:3])
