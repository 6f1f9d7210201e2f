"""Optimal discrete-time sliding-mode control (ODSMC) of single-input systems (Chapter 4).

Two designs on the sampled pair x[k+1] = F x[k] + G u[k] + G d[k] (eqs 4.1-4.7):

**Rate-bounded disturbance** (§4.2, eqs 4.8-4.34), |d[k] - d[k-1]| < delta_d T. The surface
s_k = C x_k + phi_k (4.8) with phi_0 = -C x_0 and the implementable law (4.15)::

    u_k = -(CG)^-1 [C F x_k + C G d_{k-1} + phi_{k+1} - r s_k + eps T sign(s_k)]

give s_{k+1} = r s_k - eps T sign(s_k) + C G (d_k - d_{k-1}) (4.16); Theorem 4.1 keeps s in
the band |s| <= (eps + |CG| delta_d) T (4.17). With s == 0 and d == 0, y_k = [x_k; phi_k] obeys
y_{k+1} = Fbar y_k + Gbar v_k (4.28), v_k = phi_{k+1} - phi_k, and the cost
(1/2) sum (x'Qx + u^2) (4.25) becomes (1/2) sum (y'Qbar y + 2 y'H v + Rbar v^2) (4.29). The
optimal v_k = -K y_k (4.30-4.31) comes from the discrete Riccati equation with cross term
(4.32), solved here by ``scipy.linalg.solve_discrete_are(..., s=H)``.

(Fbar, Gbar) is never controllable: in the coordinates (x, s) the nominal s obeys
s_{k+1} = r s_k whatever v is. The mode r is stable, so the pair is stabilisable and the DARE
has its stabilising solution; the design checks (F, G) controllable and 0 < r < 1 instead.
A consequence used as a test oracle: the optimal surface reproduces the discrete LQR of
(F, G, Q, R), u_k = -K_lqr x_k, with K = [C F - r C - CG K_lqr, 1 - r]; and scaling C and eps
by the same factor leaves every control and state unchanged (only s scales).

**State-dependent disturbance** (§4.3, eqs 4.41-4.90), d_k = q' x_k, |q_i| < q. The state
is put in controllable canonical form z = N x (4.61-4.62); on s = Ĉ z = 0 (ĉ_n = 1) the last
canonical state is a virtual input of (W, V) (4.66), whose LQR (4.67-4.70) gives
C* = [K, 1] N (4.71). Inside the boundary layer the closed loop is x[k+1] = Psi x + G d
(4.85), Psi = F - G (C*G)^-1 C*F, and Theorem 4.8 bounds q by sqrt(1 / |G'PG|) with
Psi'P Psi - P = -I.

Findings on §4.3 (each pinned by tests, see ``osmc.published.ch4_discrete``):
- the printed P of eq. 4.89 solves the transposed equation Psi P Psi' - P = -I (MATLAB's
  ``dlyap(Psi, I)``), not the stated Psi'P Psi - P = -I; the printed bound 0.1242 (4.90) is
  sqrt(1/P22) of that transposed P. With the stated equation the formula gives 0.8241;
- the proof of Theorem 4.8 (4.86) drops the cross term 2 x'Psi'P G d_k and bounds
  |d_k|^2 by q^2 |x|^2 where (sum |q_i||x_i|)^2 <= n q^2 |x|^2 is the true bound, so the
  formula is not a sufficient condition: at |q_i| = 0.8241 a constant q makes Psi + G q'
  unstable. :func:`common_lyapunov_box_bound` is the corrected (exact) certificate: the
  largest q for which x'Px decreases for every q in the box (0.4807 for eq. 4.87).
Decisions where §4.3 is loose:
- r: the text allows |r| < 1, r != 0, but (4.50) uses r > 0 (for r < 0, s_{k+1} overshoots
  to |s_{k+1}| > |r||s_k|); the design requires 0 < r < 1;
- M: the text asks M > q, yet the example has M = q = 0.1 with |q_i| < 0.1. (4.79) needs only
  M > |q_i| for each i, which |q_i| < q <= M gives; the design accepts M >= q.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from osmc.design.checks import (
    as_matrix,
    check_controllable,
    check_nonzero_product,
    check_positive,
    check_positive_definite,
    check_positive_semidefinite,
    is_schur,
)
from osmc.simulate import zoh_matrices
from osmc.systems.base import LinearPlant

__all__ = [
    "RateBoundedOdsmc",
    "StateDependentOdsmc",
    "common_lyapunov_box_bound",
    "controllable_canonical_transform",
    "dare_residual",
    "dare_residual_eq_4_32",
    "discrete_lyapunov_residual",
    "discrete_lyapunov_solution",
    "odsmc_rate_bounded",
    "odsmc_state_dependent",
    "sampled_pair",
    "theorem_4_8_bound",
    "vertex_spectral_radius",
]


# --------------------------------------------------------------------------- helpers
def sampled_pair(plant: LinearPlant, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, G, G_d) of the plant sampled with a zero-order hold of period ``T`` s (eqs 4.4-4.6:
    F = exp(A T), G = int_0^T exp(A tau) d tau B), by :func:`osmc.simulate.zoh_matrices`."""
    if not (np.isfinite(T) and T > 0.0):
        raise ValueError(f"T (sampling period) must be > 0 s, got {T!r}")
    return zoh_matrices(*plant.matrices(), float(T))


def _single_input(F, G) -> tuple[np.ndarray, np.ndarray]:
    F = as_matrix("F", F)
    n = F.shape[0]
    if F.shape != (n, n):
        raise ValueError(f"F must be square, got shape {F.shape}")
    G = np.asarray(G, dtype=float)
    if G.size != n:
        raise ValueError(f"G must have {n} entries (single input), got shape {G.shape}")
    G = as_matrix("G", G.reshape(n, 1), (n, 1))
    check_controllable(F, G, names="(F, G)")
    return F, G


def _check_r(r: float) -> float:
    if not (np.isfinite(r) and 0.0 < r < 1.0):
        raise ValueError(f"r must satisfy 0 < r < 1, got {r!r}")
    return float(r)


def dare_residual(A, B, Q, R, P, S=None) -> np.ndarray:
    """A'PA - P - (A'PB + S)(B'PB + R)^-1 (B'PA + S') + Q: zero at a DARE solution."""
    A, B, Q, R, P = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (A, B, Q, R, P))
    S = np.zeros(B.shape) if S is None else np.atleast_2d(np.asarray(S, dtype=float))
    gain = np.linalg.solve(B.T @ P @ B + R, B.T @ P @ A + S.T)
    return A.T @ P @ A - P - (A.T @ P @ B + S) @ gain + Q


def dare_residual_eq_4_32(F_bar, G_bar, Q_bar, H, R_bar, P) -> np.ndarray:
    """The Riccati equation in the printed form (4.32), right side minus left side:
    (F - G R^-1 H')'[P - P G (G'PG + R)^-1 G'P](F - G R^-1 H') + (Q - H R^-1 H') - P."""
    F_bar, G_bar, Q_bar, H, R_bar, P = (
        np.atleast_2d(np.asarray(v, dtype=float)) for v in (F_bar, G_bar, Q_bar, H, R_bar, P)
    )
    A = F_bar - G_bar @ np.linalg.solve(R_bar, H.T)
    inner = P - P @ G_bar @ np.linalg.solve(G_bar.T @ P @ G_bar + R_bar, G_bar.T @ P)
    return A.T @ inner @ A + (Q_bar - H @ np.linalg.solve(R_bar, H.T)) - P


def discrete_lyapunov_residual(Psi, P, *, transposed: bool = False) -> np.ndarray:
    """Psi'P Psi - P + I (the equation stated above Theorem 4.8), or with ``transposed``
    Psi P Psi' - P + I (the one the printed P of eq. 4.89 solves)."""
    Psi = np.atleast_2d(np.asarray(Psi, dtype=float))
    P = np.atleast_2d(np.asarray(P, dtype=float))
    A = Psi.T if transposed else Psi
    return A.T @ P @ A - P + np.eye(P.shape[0])


def discrete_lyapunov_solution(Psi, *, transposed: bool = False) -> np.ndarray:
    """The symmetric P with Psi'P Psi - P = -I (the equation stated above Theorem 4.8), or
    with ``transposed`` Psi P Psi' - P = -I (MATLAB's ``dlyap(Psi, I)``, the equation the
    printed P of eq. 4.89 solves): the zero of :func:`discrete_lyapunov_residual`."""
    Psi = as_matrix("Psi", Psi)
    # solve_discrete_lyapunov(a, q) solves a X a' - X + q = 0.
    P = scipy.linalg.solve_discrete_lyapunov(Psi if transposed else Psi.T, np.eye(Psi.shape[0]))
    return 0.5 * (P + P.T)


def theorem_4_8_bound(P, G) -> float:
    """sqrt(1 / |G'PG|), the disturbance bound of Theorem 4.8 (eq. 4.90)."""
    G = np.asarray(G, dtype=float).reshape(-1, 1)
    P = np.asarray(P, dtype=float)
    # Zero to working precision: |G'PG| <= 2n eps ||G||^2 ||P||_F (checks.py).
    gpg = check_nonzero_product(
        "G'PG", (G.T @ P @ G)[0, 0], G.T, P, G, detail=" (expected P > 0 and G != 0)"
    )
    return float(np.sqrt(1.0 / abs(gpg)))


def _box_vertex_loops(Psi: np.ndarray, G: np.ndarray, q: float):
    """Psi + G q' for each vertex q of the box |q_i| <= q (2^n matrices)."""
    n = Psi.shape[0]
    for signs in itertools.product((-1.0, 1.0), repeat=n):
        yield Psi + G @ (q * np.array([signs]))


def vertex_spectral_radius(Psi, G, q: float) -> float:
    """max over the box vertices |q_i| = q of the spectral radius of Psi + G q': above 1, a
    constant disturbance d_k = q'x_k with |q_i| <= q destabilises x[k+1] = Psi x + G d."""
    Psi = as_matrix("Psi", Psi)
    G = np.asarray(G, dtype=float).reshape(-1, 1)
    return max(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in _box_vertex_loops(Psi, G, q))


def _worst_decrease(Psi: np.ndarray, G: np.ndarray, P: np.ndarray, q: float) -> float:
    """max over the vertices of the box |q_i| <= q of the largest eigenvalue of
    (Psi + G q')' P (Psi + G q') - P. For fixed x, x'(...)x is convex in q, so the vertices
    give the maximum over the whole box."""
    return max(
        float(np.max(np.linalg.eigvalsh(A.T @ P @ A - P))) for A in _box_vertex_loops(Psi, G, q)
    )


def common_lyapunov_box_bound(Psi, G, P, *, q_max: float = 1e3, rtol: float = 1e-12) -> float:
    """The largest q such that V = x'Px decreases, V(x[k+1]) < V(x[k]) for x != 0, along
    x[k+1] = (Psi + G q_k') x[k] for every (time-varying) q_k in the box |q_i| <= q.

    This is the certificate Theorem 4.8 aims at, computed exactly (vertex test plus
    bisection to relative ``rtol``) instead of through the proof's dropped cross term.
    Returns 0.0 when x'Px does not decrease even for q = 0 (P is no Lyapunov matrix of Psi).
    """
    Psi = as_matrix("Psi", Psi)
    P = check_positive_definite("P", P)
    G = np.asarray(G, dtype=float).reshape(-1, 1)
    if _worst_decrease(Psi, G, P, 0.0) >= 0.0:
        return 0.0
    lo, hi = 0.0, 1.0
    while _worst_decrease(Psi, G, P, hi) < 0.0:
        lo, hi = hi, 2.0 * hi
        if hi > q_max:
            return float("inf")
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if _worst_decrease(Psi, G, P, mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return lo


# ------------------------------------------------------------ §4.2 rate-bounded design
@dataclass(frozen=True)
class RateBoundedOdsmc:
    """The optimal time-varying surface and gains of §4.2 (n states, single input).

    Attributes:
        F (n, n), G (n, 1): the sampled pair (4.1); T: sampling period, s.
        C (1, n): surface row (4.8); CG: the scalar C G (nonzero).
        r: reaching-law rate, 0 < r < 1 (4.13); epsilon: switching gain eps (4.13).
        delta_d: the disturbance rate bound, |d_k - d_{k-1}| < delta_d T (per second).
        Q (n, n), R: the weights of the cost (4.25) (R = 1 there).
        F_bar (n+1, n+1), G_bar (n+1, 1): the (x, phi) system (4.28).
        Q_bar (n+1, n+1), H (n+1, 1), R_bar (1, 1): the transformed cost (4.29).
        K (1, n+1): v_k = phi_{k+1} - phi_k = -K [x_k; phi_k] (4.30-4.31, Table 4.1).
        P (n+1, n+1): the stabilising solution of the Riccati equation (4.32).
        E (n+1,): eigenvalues of F_bar - G_bar K (r and the discrete-LQR poles).
        band: (eps + |CG| delta_d) T, the half width of the boundary layer Omega (4.17).
    """

    F: np.ndarray
    G: np.ndarray
    T: float
    C: np.ndarray
    CG: float
    r: float
    epsilon: float
    delta_d: float
    Q: np.ndarray
    R: float
    F_bar: np.ndarray
    G_bar: np.ndarray
    Q_bar: np.ndarray
    H: np.ndarray
    R_bar: np.ndarray
    K: np.ndarray
    P: np.ndarray
    E: np.ndarray
    band: float

    def reaching_steps_bound(self, s0: float) -> float:
        """N_max of eq. 4.21: log_r(band) - log_r|s0| + 1 steps to enter Omega from s0
        (0 when |s0| is already inside)."""
        s0 = abs(float(s0))
        if s0 <= self.band:
            return 0.0
        return float(np.log(self.band) / np.log(self.r) - np.log(s0) / np.log(self.r) + 1.0)


def odsmc_rate_bounded(
    F,
    G,
    C,
    *,
    T: float,
    r: float,
    epsilon: float,
    delta_d: float,
    Q,
    R: float = 1.0,
) -> RateBoundedOdsmc:
    """Design the ODSMC of §4.2 for x[k+1] = F x + G u + G d with |d_k - d_{k-1}| < delta_d T.

    Args:
        F (n, n), G (n,) or (n, 1): the sampled pair; (F, G) must be controllable.
        C (n,): surface row with C G != 0.
        T: sampling period, s (> 0); enters the switching term eps T sign(s) and the band.
        r: 0 < r < 1. epsilon: must exceed |CG| delta_d (Theorem 4.1).
        delta_d: disturbance rate bound (> 0), per second.
        Q (n, n): state weight (PSD); R: control weight (> 0; 1 in eq. 4.25).
    """
    F, G = _single_input(F, G)
    n = F.shape[0]
    T = check_positive("T (sampling period)", T)
    r = _check_r(r)
    delta_d = check_positive("delta_d", delta_d)
    epsilon = check_positive("epsilon", epsilon)
    R = check_positive("R", R)
    C = as_matrix("C", np.asarray(C, dtype=float).reshape(1, -1), (1, n))
    Q = check_positive_semidefinite("Q", as_matrix("Q", Q, (n, n)))
    # Zero to working precision, not exactly zero: |CG| <= n eps ||C|| ||G|| (checks.py).
    CG = check_nonzero_product(
        "C G",
        (C @ G)[0, 0],
        C,
        G,
        detail=f" for C={C.ravel().tolist()}, G={G.ravel().tolist()}",
    )
    if not epsilon > abs(CG) * delta_d:
        raise ValueError(
            f"epsilon must exceed |CG| delta_d = {abs(CG) * delta_d!r} (Theorem 4.1), "
            f"got {epsilon!r}"
        )
    # Eq. 4.28: y = [x; phi], v = phi_{k+1} - phi_k; u = -(CG)^-1 (c_hat y + v).
    a = C @ F - r * C
    c_hat = np.hstack([a, [[1.0 - r]]])
    F_bar = np.zeros((n + 1, n + 1))
    F_bar[:n, :n] = F - G @ a / CG
    F_bar[:n, n:] = G * (r - 1.0) / CG
    F_bar[n, n] = 1.0
    G_bar = np.vstack([-G / CG, [[1.0]]])
    # Eq. 4.29 (R = 1 there): x'Qx + R u^2 = y'Qbar y + 2 y'H v + Rbar v^2.
    w = R / CG**2
    Q_bar = np.zeros((n + 1, n + 1))
    Q_bar[:n, :n] = Q
    Q_bar += w * c_hat.T @ c_hat
    H = w * c_hat.T
    R_bar = np.array([[w]])
    try:
        P = scipy.linalg.solve_discrete_are(F_bar, G_bar, Q_bar, R_bar, s=H)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(
            f"the Riccati equation (4.32) has no stabilising solution for Q={Q.tolist()}, "
            f"C={C.ravel().tolist()}, r={r!r}: {exc}"
        ) from exc
    P = 0.5 * (P + P.T)
    K = np.linalg.solve(G_bar.T @ P @ G_bar + R_bar, G_bar.T @ P @ F_bar + H.T)
    E = np.linalg.eigvals(F_bar - G_bar @ K)
    # Clearly inside the unit circle: phi's mode sits at 1 when Q leaves it unobserved, and
    # |lambda| < 1 - n eps ||F_bar - G_bar K||_F refuses it whatever its last bits (checks.py).
    if not is_schur(F_bar - G_bar @ K, E):
        raise ValueError(
            f"the optimal surface does not stabilise (F_bar - G_bar K): eigenvalues {E.tolist()}"
            f" (Q={Q.tolist()} leaves an unstable mode unobserved)"
        )
    return RateBoundedOdsmc(
        F=F,
        G=G,
        T=T,
        C=C,
        CG=CG,
        r=r,
        epsilon=epsilon,
        delta_d=delta_d,
        Q=Q,
        R=R,
        F_bar=F_bar,
        G_bar=G_bar,
        Q_bar=Q_bar,
        H=H,
        R_bar=R_bar,
        K=K,
        P=P,
        E=E,
        band=(epsilon + abs(CG) * delta_d) * T,
    )


# ---------------------------------------------------------- §4.3 state-dependent design
def controllable_canonical_transform(F, G) -> np.ndarray:
    """N with N F N^-1 in the companion form of eq. 4.62 (ones on the superdiagonal, the
    last row free) and N G = e_n. Row 1 of N is h = e_n' [G, FG, ..., F^(n-1) G]^-1, row i+1
    is h F^i. Refuses an uncontrollable pair."""
    F, G = _single_input(F, G)
    n = F.shape[0]
    ctrb = np.hstack([np.linalg.matrix_power(F, i) @ G for i in range(n)])
    h = np.linalg.solve(ctrb.T, np.eye(n)[:, -1])
    return np.vstack([h @ np.linalg.matrix_power(F, i) for i in range(n)])


@dataclass(frozen=True)
class StateDependentOdsmc:
    """The optimal surface and robustness analysis of §4.3 (n states, single input).

    Attributes:
        F (n, n), G (n, 1): the pair (4.1). Q (n, n): the weight of the cost (4.60).
        r: 0 < r < 1 (4.45); M: switching gain (4.46); q: the disturbance bound |q_i| < q.
        N (n, n): z = N x (4.61); F_hat, G_hat: the canonical pair (4.62); Q_hat: (4.64).
        W (n-1, n-1), V (n-1, 1): the reduced system (4.66).
        P_reduced (n-1, n-1): the Riccati solution of (4.70); K (1, n-1): (4.69).
        C_star (1, n): the optimal surface row [K, 1] N (4.71); CG: C* G.
        Psi (n, n): F - G (C*G)^-1 C*F (4.85, 4.88).
        P (n, n): the solution of Psi'P Psi - P = -I (the equation above Theorem 4.8).
        q_bound: sqrt(1/|G'PG|), Theorem 4.8's formula with that P.
        q_certified: the exact largest box bound for which x'Px decreases
            (:func:`common_lyapunov_box_bound`), the corrected Theorem 4.8.
    """

    F: np.ndarray
    G: np.ndarray
    Q: np.ndarray
    r: float
    M: float
    q: float
    N: np.ndarray
    F_hat: np.ndarray
    G_hat: np.ndarray
    Q_hat: np.ndarray
    W: np.ndarray
    V: np.ndarray
    P_reduced: np.ndarray
    K: np.ndarray
    C_star: np.ndarray
    CG: float
    Psi: np.ndarray
    P: np.ndarray
    q_bound: float
    q_certified: float

    def delta(self, x) -> float:
        """delta*_k(x) = |C*G| (M + q) / (2 r) sum |x_i| (eq. 4.76)."""
        return abs(self.CG) * (self.M + self.q) / (2.0 * self.r) * float(np.sum(np.abs(x)))


def odsmc_state_dependent(F, G, Q, *, r: float, M: float, q: float) -> StateDependentOdsmc:
    """Design the ODSMC of §4.3 for x[k+1] = F x + G u + G q'x with |q_i| < q.

    Args:
        F (n, n), G (n,): the pair, controllable, n >= 2.
        Q (n, n): positive definite weight of the cost (4.60).
        r: 0 < r < 1 (see the module docstring for why not |r| < 1).
        M: switching gain, M >= q (> 0).
        q: the disturbance bound, > 0.
    """
    F, G = _single_input(F, G)
    n = F.shape[0]
    if n < 2:
        raise ValueError(f"the §4.3 design needs n >= 2 states, got n = {n}")
    Q = check_positive_definite("Q", as_matrix("Q", Q, (n, n)))
    r = _check_r(r)
    q = check_positive("q", q)
    M = check_positive("M", M)
    if M < q:
        raise ValueError(f"M must be >= the disturbance bound q={q!r} (eq. 4.79), got {M!r}")
    N = controllable_canonical_transform(F, G)
    N_inv = np.linalg.inv(N)
    F_hat = N @ F @ N_inv
    G_hat = N @ G
    Q_hat = N_inv.T @ Q @ N_inv
    Q_hat = 0.5 * (Q_hat + Q_hat.T)
    W = np.eye(n - 1, k=1)  # eq. 4.66: shift on z_1..z_{n-1}
    V = np.eye(n - 1)[:, -1:]
    Q11, Q12, Q22 = Q_hat[:-1, :-1], Q_hat[:-1, -1:], Q_hat[-1:, -1:]
    P_red = scipy.linalg.solve_discrete_are(W, V, Q11, Q22, s=Q12)
    P_red = 0.5 * (P_red + P_red.T)
    K = np.linalg.solve(V.T @ P_red @ V + Q22, V.T @ P_red @ W + Q12.T)
    C_star = np.hstack([K, [[1.0]]]) @ N
    CG = float((C_star @ G)[0, 0])
    Psi = F - G @ (C_star @ F) / CG
    lam_Psi = np.linalg.eigvals(Psi)
    rho = float(np.max(np.abs(lam_Psi)))
    # Corollary 4.6 guarantees it; a failure means a numerical problem (checks.is_schur).
    if not is_schur(Psi, lam_Psi):
        raise ValueError(f"Psi is not stable (spectral radius {rho!r}); Corollary 4.6 fails")
    P = discrete_lyapunov_solution(Psi)  # Psi'P Psi - P = -I
    return StateDependentOdsmc(
        F=F,
        G=G,
        Q=Q,
        r=r,
        M=M,
        q=q,
        N=N,
        F_hat=F_hat,
        G_hat=G_hat,
        Q_hat=Q_hat,
        W=W,
        V=V,
        P_reduced=P_red,
        K=K,
        C_star=C_star,
        CG=CG,
        Psi=Psi,
        P=P,
        q_bound=theorem_4_8_bound(P, G),
        q_certified=common_lyapunov_box_bound(Psi, G, P),
    )
