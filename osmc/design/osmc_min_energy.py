"""Minimum-energy optimal sliding-mode control with a fixed terminal state (§2.7.1).

Problem (eqs 2.62-2.67): with the boundary-layer law (2.20) on x' = Ax + Bu, the augmented
state z = [x; phi] obeys z' = Abar z + Bbar v (2.21, :func:`~osmc.design.sliding_surface.
augmented_system`). Find the surface rate v = phi' on [t0, t_f] that minimises the control
energy (1/2) ∫ u^2 dt = (1/2) ∫ (z' Q~ z + 2 z' N~ v + R~ v^2) dt (2.62-2.63) and steers z
from z(t0) = [x0; -C x0] (so s(t0) = 0, Theorem 2.1) to z(t_f) = z_f = [x_f; -C x_f].

The procedure as printed (eqs 2.72-2.81) forms the (2n+2)-dimensional Hamiltonian system
w' = W w of (z, p), its fundamental matrix Psi(t, t0) = exp[W (t - t0)], and solves
Psi12(t_f, t0) p(t0) = z_f - Psi11(t_f, t0) z0 for the initial costate. It is ill-posed
in two ways (:func:`min_energy_osmc_fundamental` implements it as printed, where it can):

1. Psi12(t_f, t0) is singular for every C, M, epsilon. The switching function s = C x +
   phi obeys s' = -(M/epsilon) s whatever v is (s' = C(Ax + Bu) + v with u of 2.20), so
   the mode s of Abar (left eigenvector [C, 1], eigenvalue -M/epsilon) is uncontrollable
   from v: the controllability matrix of (Abar, Bbar) has rank n, not n + 1, and so has
   Psi12 (e^{F T} times a controllability Gramian of (F, Bbar), F = Abar - Bbar C_hat,
   whose controllable part is that of (Abar, Bbar)). Theorem 2.8's hypothesis
   never holds. The terminal state is nevertheless reachable (s(t0) = 0 keeps s = 0),
   and the extremal v is unique: costates in the null space of Psi12 do not change
   Bbar' p(t). We solve 2.77 with the rank-n pseudo-inverse.
2. The Hamiltonian contains exp[+(M/epsilon)(t - t0)] (the costate of the fast s mode):
   Psi overflows or loses all digits once (M/epsilon)(t_f - t0) reaches a few tens (the
   lane change, M/epsilon = 150 over 3 s, has exp(450)).

The well-conditioned equivalent (:func:`min_energy_osmc`, the form every controller uses):
since s = 0 throughout, phi = -C x, and u and v are in one-to-one correspondence for a
given z (u = -(CB)^-1 (C_hat z + v)), the problem is exactly the classical minimum-energy
transfer of x' = Ax + Bu from x0 to x_f, solved by the controllability Gramian::

    W_c = ∫_0^T e^{A s} B B' e^{A' s} ds,   T = t_f - t0
    lam = W_c^-1 (x_f - e^{A T} x0)
    u*(t) = B' e^{A'(t_f - t)} lam,   x*(t) = e^{A tau} x0 + W_c(tau) e^{A'(t_f - t)} lam
    v*(t) = -CB u*(t) - CA x*(t),     phi*(t) = -C x*(t),   tau = t - t0

with the minimum energy (1/2) lam' W_c lam. No exponential of the fast mode appears, and
W_c is computed by scaling and doubling (W(2h) = W(h) + e^{Ah} W(h) e^{A'h}) from a short
Van Loan step. The two forms agree wherever the printed one computes (tested).

v*(t) is the open-loop optimal surface rate of eq. 2.81: a function of time for the design's
boundary conditions. Because s = C x + phi*(t), the sliding-mode law (2.20) then makes
C x track C x*(t) on any plant (robustly, in the matched channel); on the nominal plant
the closed loop reproduces x*(t) and u*(t) exactly. For t >= t_f the surface is frozen
(v = 0, phi = -C x_f): the sliding mode then holds C x at C x_f.

For the controller's hot path, v* is tabulated as local Taylor polynomials: at anchors
t_j spaced h apart, v*(t_j + d) = sum_k v^(k)(t_j) d^k / k!, |d| <= h/2, the derivatives
exact from the linear system (x*, p)' = H (x*, p), H = [[A, BB'], [0, -A']], p = e^{A'(t_f - t)}
lam (v^(k) = h' H^k (x*, p)). With ||A|| h <= 1/2 and order 16 the truncation error is
below 1e-22 of the state's scale: exact to rounding, for any A (defective ones included).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from osmc.design.checks import as_matrix, check_controllable
from osmc.design.sliding_surface import AugmentedSystem, augmented_system
from osmc.systems.base import check_vector

__all__ = [
    "FundamentalMatrixSolution",
    "MinEnergyOsmcDesign",
    "controllability_gramian",
    "min_energy_osmc",
    "min_energy_osmc_fundamental",
    "sampled_data_terminal_error",
]

_TAYLOR_ORDER = 16
_TAYLOR_STEP_NORM = 0.5  # ||A|| * anchor spacing


def _pair(A, B) -> tuple[np.ndarray, np.ndarray]:
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    B = as_matrix("B", np.reshape(np.asarray(B, dtype=float), (-1, 1)), (n, 1))
    return A, B


def controllability_gramian(A, B, T: float) -> np.ndarray:
    """W_c(T) = ∫_0^T e^{As} B B' e^{A's} ds (n, n), by a Van Loan step and doubling.

    The step h = T / 2^k has ||A|| h <= 1/8, where the block exponential
    exp([[-A, BB'], [0, A']] h) is well conditioned; then W(2h) = W(h) + e^{Ah} W(h) e^{A'h}.
    No exponential of -A over the whole horizon is formed (fast stable modes do not
    overflow).
    """
    A, B = _pair(A, B)
    if not (math.isfinite(T) and T >= 0.0):
        raise ValueError(f"T must be a finite time >= 0 s, got {T!r}")
    n = A.shape[0]
    if T == 0.0:
        return np.zeros((n, n))
    norm = float(np.linalg.norm(A, 2))
    k = max(0, math.ceil(math.log2(max(norm * T, 1e-300) / 0.125))) if norm > 0 else 0
    h = T / 2.0**k
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -A
    block[:n, n:] = B @ B.T
    block[n:, n:] = A.T
    E = scipy.linalg.expm(block * h)
    e_A = E[n:, n:].T  # e^{A h}
    W = e_A @ E[:n, n:]  # Van Loan: e^{Ah} ∫_0^h e^{-A(h-s)} BB' e^{A's} ds
    for _ in range(k):
        W = W + e_A @ W @ e_A.T
        e_A = e_A @ e_A
    return 0.5 * (W + W.T)


def _costate(A: np.ndarray, lam: np.ndarray, T: float, tau: float) -> np.ndarray:
    """p = e^{A'(T - tau)} lam."""
    return scipy.linalg.expm(A.T * (T - tau)) @ lam


def _state(A, B, x0, lam, T: float, tau: float) -> np.ndarray:
    """x*(tau) = e^{A tau} x0 + W_c(tau) e^{A'(T - tau)} lam."""
    W = controllability_gramian(A, B, tau)
    return scipy.linalg.expm(A * tau) @ x0 + W @ _costate(A, lam, T, tau)


@dataclass(frozen=True)
class MinEnergyOsmcDesign:
    """The minimum-energy optimal sliding surface of §2.7.1 (well-conditioned form).

    Attributes (n states, times in s):
        A (n, n), B (n, 1): the nominal plant x' = Ax + Bu (+ a matched disturbance).
        C (n,): surface row, s = C x + phi; M, epsilon: the law's gain and boundary layer.
        t0, t_f: the horizon; x0 (n,), x_f (n,): the boundary conditions.
        augmented: eqs 2.21/2.23 for (A, B, C, M, epsilon) with Q = 0, R = 1 (eq. 2.62).
        z0, z_f (n+1,): [x0; -C x0] and [x_f; -C x_f].
        gramian (n, n): W_c(t_f - t0); multiplier (n,): lam = W_c^-1 (x_f - e^{AT} x0).
        energy: the minimum of (1/2) ∫ u^2 dt, = (1/2) lam' W_c lam (units of u^2 s).
        hamiltonian (2n, 2n): H of (x*, p)' = H (x*, p).
        taylor_spacing: h, s; taylor_coefficients (n_anchors, order+1): row j holds
            v^(k)(t0 + j h) / k! for k = 0..order (module docstring).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    M: float
    epsilon: float
    t0: float
    t_f: float
    x0: np.ndarray
    x_f: np.ndarray
    augmented: AugmentedSystem
    z0: np.ndarray
    z_f: np.ndarray
    gramian: np.ndarray
    multiplier: np.ndarray
    energy: float
    hamiltonian: np.ndarray
    taylor_spacing: float
    taylor_coefficients: np.ndarray

    @property
    def CB(self) -> float:
        return float(self.C @ self.B[:, 0])

    def _tau(self, t: float) -> float:
        tau = float(t) - self.t0
        if tau < 0.0 or tau > self.t_f - self.t0:
            raise ValueError(f"t must lie in [t0, t_f] = [{self.t0}, {self.t_f}] s, got {t!r}")
        return tau

    def costate(self, t: float) -> np.ndarray:
        """p(t) = e^{A'(t_f - t)} lam (n,), so that u*(t) = B' p(t)."""
        return _costate(self.A, self.multiplier, self.t_f - self.t0, self._tau(t))

    def control(self, t: float) -> float:
        """u*(t), the minimum-energy plant input."""
        return float(self.B[:, 0] @ self.costate(t))

    def state(self, t: float) -> np.ndarray:
        """x*(t) (n,), the optimal trajectory."""
        return _state(self.A, self.B, self.x0, self.multiplier, self.t_f - self.t0, self._tau(t))

    def surface(self, t: float) -> float:
        """phi*(t) = -C x*(t)."""
        return float(-self.C @ self.state(t))

    def surface_rate(self, t: float) -> float:
        """v*(t) = phi*'(t) = -CB u*(t) - CA x*(t) (eq. 2.81 in the Gramian form)."""
        return float(-self.CB * self.control(t) - (self.C @ self.A) @ self.state(t))

    def augmented_state(self, t: float) -> np.ndarray:
        """z*(t) = [x*(t); phi*(t)] (n+1,)."""
        x = self.state(t)
        return np.append(x, -self.C @ x)

    def surface_rate_taylor(self, t: float) -> float:
        """v*(t) from the Taylor table (what the controller evaluates), numpy-free."""
        tau = self._tau(t)
        h = self.taylor_spacing
        j = min(int(tau / h + 0.5), self.taylor_coefficients.shape[0] - 1)
        d = tau - j * h
        acc = 0.0
        for c in self.taylor_coefficients[j, ::-1]:
            acc = acc * d + float(c)
        return acc


def _check_horizon(t0: float, t_f: float) -> tuple[float, float]:
    t0, t_f = float(t0), float(t_f)
    if not math.isfinite(t0):
        raise ValueError(f"t0 must be finite, got {t0!r}")
    if not (math.isfinite(t_f) and t_f > t0):
        raise ValueError(f"t_f must be > t0 = {t0!r} s, got t_f = {t_f!r}")
    return t0, t_f


def min_energy_osmc(
    A,
    B,
    C,
    M: float,
    epsilon: float,
    *,
    x0,
    x_f,
    t_f: float,
    t0: float = 0.0,
    taylor_order: int = _TAYLOR_ORDER,
) -> MinEnergyOsmcDesign:
    """Design the minimum-energy optimal sliding surface (Gramian form, module docstring).

    Args:
        A (n, n), B (n, 1): nominal plant; (A, B) must be controllable.
        C (n,): surface row with C B != 0; M > 0, epsilon > 0: the law 2.20's gain and
            boundary layer (they shape Abar but not the optimal x*, u*).
        x0, x_f (n,): initial and terminal states; t_f > t0: the terminal time, s.
        taylor_order: order of the hot-path Taylor table (>= 8).

    Raises:
        ValueError: t_f <= t0, an uncontrollable pair, a Gramian singular to working
            precision over the horizon, bad shapes or gains (each names the value).
    """
    A, B = _pair(A, B)
    n = A.shape[0]
    C = np.asarray(C, dtype=float).reshape(-1)
    if C.shape != (n,):
        raise ValueError(f"C must have length {n}, got shape {C.shape}")
    t0, t_f = _check_horizon(t0, t_f)
    x0 = check_vector("x0", x0, n)
    x_f = check_vector("x_f", x_f, n)
    if not (isinstance(taylor_order, int) and taylor_order >= 8):
        raise ValueError(f"taylor_order must be an int >= 8, got {taylor_order!r}")
    check_controllable(A, B)
    aug = augmented_system(A, B, C, M, epsilon, Q=None, R=1.0)  # eq. 2.62: Q = 0, R = 1
    T = t_f - t0
    W = controllability_gramian(A, B, T)
    cond = float(np.linalg.cond(W))
    if not cond < 1e12:
        raise ValueError(
            f"the controllability Gramian over t_f - t0 = {T!r} s is singular to working "
            f"precision (condition number {cond:.3g}): the pair is nearly uncontrollable"
        )
    gap = x_f - scipy.linalg.expm(A * T) @ x0
    lam = scipy.linalg.solve(W, gap, assume_a="pos")
    energy = 0.5 * float(lam @ W @ lam)

    H = np.zeros((2 * n, 2 * n))
    H[:n, :n] = A
    H[:n, n:] = B @ B.T
    H[n:, n:] = -A.T
    CB = float(C @ B[:, 0])
    row = np.concatenate([-(C @ A), -CB * B[:, 0]])  # v = row . (x, p)

    n_int = max(1, math.ceil(float(np.linalg.norm(A, 2)) * T / _TAYLOR_STEP_NORM))
    h = T / n_int
    coeffs = _taylor_table(A, B, x0, lam, H, row, h, n_int, taylor_order)
    return MinEnergyOsmcDesign(
        A=A,
        B=B,
        C=C,
        M=float(M),
        epsilon=float(epsilon),
        t0=t0,
        t_f=t_f,
        x0=x0,
        x_f=x_f,
        augmented=aug,
        z0=np.append(x0, -C @ x0),
        z_f=np.append(x_f, -C @ x_f),
        gramian=W,
        multiplier=lam,
        energy=energy,
        hamiltonian=H,
        taylor_spacing=h,
        taylor_coefficients=coeffs,
    )


def _taylor_table(A, B, x0, lam, H, row, h: float, n_int: int, order: int) -> np.ndarray:
    """Rows j = 0..n_int: v^(k)(t0 + j h) / k!, k = 0..order (module docstring).

    The anchor states come from one exponential e^{Ah} and one short Gramian W(h):
    e^{A jh} by powers, W(jh) by W((j+1)h) = W(h) + e^{Ah} W(jh) e^{A'h} (only forward
    powers of e^{Ah}: no growing exponential of a stable A), p_j = (e^{A'h})^(n_int-j) lam.
    """
    n = A.shape[0]
    E = scipy.linalg.expm(A * h)
    W_h = controllability_gramian(A, B, h)
    x_free = [x0]
    W = [np.zeros((n, n))]
    for _ in range(n_int):
        x_free.append(E @ x_free[-1])
        W.append(W_h + E @ W[-1] @ E.T)
    p = [lam]
    for _ in range(n_int):
        p.append(E.T @ p[-1])
    p.reverse()  # p[j] = e^{A'(T - jh)} lam
    coeffs = np.empty((n_int + 1, order + 1))
    for j in range(n_int + 1):
        w = np.concatenate([x_free[j] + W[j] @ p[j], p[j]])
        factorial = 1.0
        for k in range(order + 1):
            if k > 0:
                w = H @ w
                factorial *= k
            coeffs[j, k] = float(row @ w) / factorial
    return coeffs


# --------------------------------------------------------------------------------------
# The procedure as printed (eqs 2.72-2.81)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FundamentalMatrixSolution:
    """Eqs 2.73-2.81 evaluated as printed (with the rank-n pseudo-inverse of Psi12).

    Attributes (m = n + 1):
        W (2m, 2m): the Hamiltonian matrix of eq. 2.73.
        psi_f (2m, 2m): Psi(t_f, t0) = exp[W (t_f - t0)] (eq. 2.74).
        psi12_singular_values (m,): of Psi12(t_f, t0); the last is zero in exact arithmetic.
        psi12_rank: n, the rank used (the controllable dimension of (Abar, Bbar)).
        p0 (m,): the minimum-norm initial costate solving eq. 2.77.
        terminal_residual: ||Psi12 p0 - (z_f - Psi11 z0)|| / (||z_f|| + ||Psi11 z0||).
        t0, z0 (m,), augmented: the problem data.
    """

    W: np.ndarray
    psi_f: np.ndarray
    psi12_singular_values: np.ndarray
    psi12_rank: int
    p0: np.ndarray
    terminal_residual: float
    t0: float
    z0: np.ndarray
    augmented: AugmentedSystem

    def augmented_state_costate(self, t: float) -> np.ndarray:
        """[z*(t); p*(t)] = Psi(t, t0) [z0; p0] (eq. 2.76)."""
        return scipy.linalg.expm(self.W * (float(t) - self.t0)) @ np.concatenate([self.z0, self.p0])

    def surface_rate(self, t: float) -> float:
        """v*(t) = -R~^-1 [N~' z*(t) + Bbar' p*(t)] (eqs 2.72, 2.81)."""
        m = self.z0.shape[0]
        w = self.augmented_state_costate(t)
        aug = self.augmented
        return float(-(aug.N_bar[:, 0] @ w[:m] + aug.B_bar[:, 0] @ w[m:]) / aug.R_bar[0, 0])


def min_energy_osmc_fundamental(
    A,
    B,
    C,
    M: float,
    epsilon: float,
    *,
    x0,
    x_f,
    t_f: float,
    t0: float = 0.0,
    rtol: float = 1e-8,
) -> FundamentalMatrixSolution:
    """The printed procedure (eqs 2.72-2.81), for comparison with :func:`min_energy_osmc`.

    Raises:
        ValueError: bad input (as :func:`min_energy_osmc`), or the fundamental matrix is
            not finite, or eq. 2.77 cannot be solved to ``rtol`` (the printed form has lost
            its digits: (M/epsilon)(t_f - t0) too large; the message gives it).
    """
    A, B = _pair(A, B)
    n = A.shape[0]
    t0, t_f = _check_horizon(t0, t_f)
    x0 = check_vector("x0", x0, n)
    x_f = check_vector("x_f", x_f, n)
    check_controllable(A, B)
    aug = augmented_system(A, B, C, M, epsilon, Q=None, R=1.0)
    Cv = np.asarray(C, dtype=float).reshape(-1)
    m = n + 1
    R_inv = 1.0 / aug.R_bar[0, 0]
    Ab, Bb, Qt, Nt = aug.A_bar, aug.B_bar, aug.Q_bar, aug.N_bar
    W = np.block(
        [
            [Ab - R_inv * Bb @ Nt.T, -R_inv * Bb @ Bb.T],
            [-Qt + R_inv * Nt @ Nt.T, -Ab.T + R_inv * Nt @ Bb.T],
        ]
    )
    z0 = np.append(x0, -Cv @ x0)
    z_f = np.append(x_f, -Cv @ x_f)
    gT = (M / epsilon) * (t_f - t0)
    with np.errstate(all="ignore"):
        psi = scipy.linalg.expm(W * (t_f - t0))
    if not np.all(np.isfinite(psi)):
        raise ValueError(
            f"the fundamental matrix exp[W (t_f - t0)] of eq. 2.74 overflows: "
            f"(M/epsilon)(t_f - t0) = {gT:.6g}; use min_energy_osmc (the Gramian form)"
        )
    P11, P12 = psi[:m, :m], psi[:m, m:]
    rhs = z_f - P11 @ z0
    U_, sv, Vt = np.linalg.svd(P12)
    rank = n  # (Abar, Bbar) has exactly n controllable directions (module docstring, 1)
    p0 = Vt[:rank].T @ ((U_[:, :rank].T @ rhs) / sv[:rank])
    scale = float(np.linalg.norm(z_f) + np.linalg.norm(P11 @ z0))
    residual = float(np.linalg.norm(P12 @ p0 - rhs)) / max(scale, 1e-300)
    if not residual <= rtol:
        raise ValueError(
            f"eq. 2.77 cannot be solved to rtol={rtol!r} (relative residual {residual:.3g}, "
            f"Psi12 singular values {sv.tolist()}): the printed fundamental-matrix form has "
            f"lost its digits at (M/epsilon)(t_f - t0) = {gT:.6g}; use min_energy_osmc"
        )
    return FundamentalMatrixSolution(
        W=W,
        psi_f=psi,
        psi12_singular_values=sv,
        psi12_rank=rank,
        p0=p0,
        terminal_residual=residual,
        t0=t0,
        z0=z0,
        augmented=aug,
    )


# --------------------------------------------------------------------------------------
# Sampled-data implementation error
# --------------------------------------------------------------------------------------
def sampled_data_terminal_error(design: MinEnergyOsmcDesign, t: float | None = None) -> np.ndarray:
    """First-order coefficient e1 (n,) of x(t) - x*(t) = e1(t) control_dt + O(control_dt^2)
    at t (default t_f, where x* = x_f) for the law of
    :class:`~osmc.controllers.sliding_mode.SlidingModeControl` sampled at control_dt with
    zero-order hold on the nominal plant (undisturbed, |s| < epsilon).

    Two first-order effects (to leading order in control_dt and (M/epsilon) control_dt):
    - the held control acts like the continuous law delayed by control_dt/2: the input
      gains -(dt/2) u*'(t);
    - phi is advanced by forward Euler, so phi_k - phi*(t_k) = psi(t_k) with
      psi(t) = -(dt/2) (v*(t) - v*(t0)).
    The error e = x - x* then obeys, per unit dt, e' = A e + B e_u with
    e_u = -(1/2) u*'(t) - (CB)^-1 [(CA + (M/eps) C) e + (M/eps) psi(t)/dt], e(t0) = 0,
    solved exactly: with zeta = (x*, p), zeta' = H zeta, the pair (e, zeta) is one linear
    time-invariant system and e(t_f) one matrix exponential.
    """
    A, B, C = design.A, design.B, design.C
    n = A.shape[0]
    CB, CA, g = design.CB, C @ A, design.M / design.epsilon
    v0 = design.surface_rate(design.t0)
    row = np.concatenate([-CA, -CB * B[:, 0]])  # v* = row . (x*, p)
    # [e; zeta; 1]' = big [e; zeta; 1] with zeta = (x*, p), zeta' = H zeta.
    big = np.zeros((3 * n + 1, 3 * n + 1))
    big[:n, :n] = A - B @ (CA + g * C)[None, :] / CB
    big[:n, 2 * n : 3 * n] += 0.5 * B @ (B.T @ A.T)  # -(1/2) u*' = (1/2) B'A' p
    big[:n, n : 3 * n] += (0.5 * g / CB) * B @ row[None, :]  # -(g/CB) psi/dt, v* part
    big[:n, 3 * n] = -(0.5 * g / CB) * v0 * B[:, 0]  # ... and its v*(t0) part
    big[n : 3 * n, n : 3 * n] = design.hamiltonian
    start = np.concatenate([np.zeros(n), design.x0, design.costate(design.t0), [1.0]])
    tau = design._tau(design.t_f if t is None else t)
    return (scipy.linalg.expm(big * tau) @ start)[:n]
