"""Surface rates phi' = v(x, phi) of Chapter 3's optimal sliding surfaces, for
:class:`~osmc.controllers.sliding_mode.SlidingModeControl`.

Each is a callable ``(t, x, phi) -> v`` built from a frozen design result; with
z = [x; phi] and fbar(z) = f(x) + C_hat z (3.9):

- :class:`HjbSeriesSurfaceRate`: v* = -fbar(z) - (1/2) B' ∂J^l/∂z (3.22, 3.94);
- :class:`SontagSurfaceRate`: Sontag's formula on the CLF V = z' Pcal z (3.45, 3.100);
- :class:`SdreSurfaceRate`: v* = -[B' Pi(z) + N(z)'] z (3.103) with Pi solving the
  generalised SDRE (3.104) at each sample, in closed form (n = 2) or numerically.

:func:`nonlinear_sliding_mode` wraps a rate into the Chapter 3 law. The framework's law
u = -(CB)^-1 [C F(x) + phi' + M sigma_eps(s)] with s = C x + phi is (3.4) exactly: for the
chain (3.1), C = [c1, ..., c_{n-1}, 1], B = e_n, so CB = 1 and
C F(x) = c1 x2 + ... + c_{n-1} x_n + f(x); phi(0) = -C x(0) is (3.23)/(3.46)/(3.69).
Differences from the text: the law is sampled (u and v held over each control period, phi
advanced by forward Euler, see ``sliding_mode``), and M sigma_eps(s) is kept outside the
boundary layer where (3.6) would use eta s.
"""

from __future__ import annotations

import math

from osmc.controllers.sliding_mode import Part, SlidingModeControl, bind, sliding_mode_with
from osmc.design.clf import ClfDesign, sontag_formula
from osmc.design.hjb_series import HjbSeriesDesign
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem
from osmc.design.polynomial import evaluate_packed
from osmc.design.sdre import SdreDesign, chain2_solution, sdre_rate
from osmc.kernels import F8, LAW, PART, VEC, kernel
from osmc.systems.inverted_pendulum import pendulum_terms

__all__ = [
    "ChainSurfaceDrift",
    "HjbSeriesSurfaceRate",
    "SdreSurfaceRate",
    "SontagSurfaceRate",
    "nonlinear_sliding_mode",
]

# Every part here reads the plant's terms w = (f(x), K(x)) (e.g. ``pendulum_terms``).


@kernel(F8(VEC, F8, VEC, VEC), inline=True)
def fbar(x, phi, w, c_hat):
    """fbar(z) = f(x) + C_hat z (3.9), z = (x, phi): f(x) + (c_hat[n] phi + c_hat[0] x1 +
    ... + c_hat[n-1] xn)."""
    n = c_hat.shape[0] - 1
    acc = c_hat[n] * phi
    for i in range(n):
        acc += c_hat[i] * x[i]
    return w[0] + acc


def _c_hat(problem: NonlinearOsmcProblem) -> list[float]:
    return [float(v) for v in problem.C_hat[0]]


@kernel(PART)
def chain_drift(t, x, phi, w, p):
    """C F(x) = f(x) + c1 x2 + ... + c_{n-1} x_n for the chain (3.1); p = (c1, ...)."""
    acc = w[0]
    for i in range(p.shape[0]):
        acc += p[i] * x[i + 1]
    return acc


class ChainSurfaceDrift(Part):
    """x -> C F(x) = c1 x2 + ... + c_{n-1} x_n + f(x) for the chain (3.1) (CB = 1)."""

    def __init__(self, problem: NonlinearOsmcProblem) -> None:
        self.c = tuple(float(v) for v in problem.c[:-1])
        self._use(chain_drift, self.c, problem.plant.terms())

    def __call__(self, x) -> float:
        return self.value(0.0, x, 0.0)


@kernel(PART)
def hjb_rate(t, x, phi, w, p):
    """v* = -fbar(z) - (1/2) B' dJ/dz (3.22); p = (C_hat, the packed polynomial (1/2) B' dJ/dz)."""
    m = len(x) + 1
    return -fbar(x, phi, w, p[:m]) - evaluate_packed(p[m:], x, phi)


class HjbSeriesSurfaceRate(Part):
    """v* = -fbar(z) - (1/2) B' ∂J^l/∂z (3.22); fbar exact, J^l the design's series."""

    def __init__(self, design: HjbSeriesDesign) -> None:
        if design.problem is None:
            raise ValueError("the HJB design must come from osmc_hjb_series (it needs fbar)")
        self.order = design.order
        half_b_grad = design.B_grad.scale(0.5).packed()
        self._use(hjb_rate, [*_c_hat(design.problem), *half_b_grad], design.problem.plant.terms())

    def __call__(self, t: float, x, phi: float) -> float:
        return self.value(t, x, phi)


@kernel(PART)
def sontag_rate(t, x, phi, w, p):
    """Sontag's formula (3.100) on V = z' Pcal z, z = (x, phi): a = z' S z (S = Pcal A +
    A' Pcal), b = g . z (g = 2 Pcal B), Lcal = x' Q x + fbar^2 (3.99), each sum left to
    right. p = (S, g, Q, C_hat), S row-major (n+1)^2, Q n^2."""
    n = len(x)
    m = n + 1
    o_g, o_q, o_c = m * m, m * m + m, m * m + m + n * n
    a = 0.0
    for i in range(m):
        zi = x[i] if i < n else phi
        row = 0.0
        for j in range(m):
            zj = x[j] if j < n else phi
            row = p[i * m + j] * zj if j == 0 else row + p[i * m + j] * zj
        a = zi * row if i == 0 else a + zi * row
    b = 0.0
    for i in range(m):
        zi = x[i] if i < n else phi
        b = p[o_g + i] * zi if i == 0 else b + p[o_g + i] * zi
    q = 0.0
    for i in range(n):
        row = 0.0
        for j in range(n):
            row = p[o_q + i * n + j] * x[j] if j == 0 else row + p[o_q + i * n + j] * x[j]
        q = x[i] * row if i == 0 else q + x[i] * row
    f = fbar(x, phi, w, p[o_c:])
    return sontag_formula(a, b, q + f * f)


class SontagSurfaceRate(Part):
    """Sontag's formula (3.100) on V = z' Pcal z with Lcal = x'Qx + fbar^2 (3.99)."""

    def __init__(self, design: ClfDesign) -> None:
        if design.problem is None:
            raise ValueError("the CLF design must come from osmc_clf (it needs fbar and Q)")
        problem = design.problem
        self.n = problem.n
        # a = 2 z'Pcal A z = z' S z with S = Pcal A + A' Pcal; b = 2 z' Pcal B = g . z.
        S = design.P_cal @ design.A + design.A.T @ design.P_cal
        g = 2.0 * design.P_cal @ design.B[:, 0]
        self.S = tuple(tuple(float(v) for v in row) for row in S)
        self.g = tuple(float(v) for v in g)
        self.Q = tuple(tuple(float(v) for v in row) for row in problem.Q)
        flat = [v for row in self.S for v in row] + list(self.g)
        flat += [v for row in self.Q for v in row] + _c_hat(problem)
        self._use(sontag_rate, flat, problem.plant.terms())

    def __call__(self, t: float, x, phi: float) -> float:
        return self.value(t, x, phi)


@kernel(PART)
def sdre_closed_rate(t, x, phi, w, p):
    """v* = (p12 x1 + p22 x2) - fbar(z) (3.103) with Pi_2 from K(x) = (w[1], w[2]) in
    closed form (``chain2_solution``; NaN where there is none); p = (q11, q12, q22, C_hat)."""
    _, p12, p22 = chain2_solution(w[1], w[2], p[0], p[1], p[2])
    return p12 * x[0] + p22 * x[1] - fbar(x, phi, w, p[3:])


class SdreSurfaceRate(Part):
    """v* = -[B' Pi(z) + N(z)'] z (3.103), Pi from (3.104) solved at every call, in closed
    form for n = 2 (:func:`~osmc.design.sdre.chain2_riccati`: the kernel
    ``sdre_closed_rate``). :meth:`care_value` is the same rate from scipy's generalised
    CARE on the full (n+1)-state (3.104) (:func:`~osmc.design.sdre.sdre_rate`), the
    numerical reference the closed form is tested against.
    """

    def __init__(self, design: SdreDesign) -> None:
        if design.n != 2:
            raise ValueError(f"the closed form needs n = 2 states, got n = {design.n}")
        self.design = design
        Q = design.Q
        self.q = (float(Q[0, 0]), float(Q[0, 1]), float(Q[1, 1]))
        self._use(
            sdre_closed_rate, [*self.q, *_c_hat(design.problem)], design.problem.plant.terms()
        )

    def __call__(self, t: float, x, phi: float) -> float:
        return self.value(t, x, phi)

    def care_value(self, t: float, x, phi: float) -> float:
        """The rate with Pi from scipy's CARE solver (any n; the reference)."""
        del t
        return sdre_rate(self.design, x, phi)


# The three laws on the pendulum (the scenarios and sweeps of §3.6), compiled with their
# parts called by name (``sliding_mode.bind``): the same operations, three calls fewer a
# period. The same law on another chain plant runs ``sliding_mode`` with its parts' addresses.
@kernel(LAW)
def pendulum_hjb_law(t, x, p, z, u, g, parts):
    """The HJB law (3.94) on the pendulum (``sliding_mode_with``, parts inlined)."""
    sliding_mode_with(pendulum_terms, chain_drift, hjb_rate, t, x, p, z, u, g)


@kernel(LAW)
def pendulum_clf_law(t, x, p, z, u, g, parts):
    """The CLF law (3.100) on the pendulum (``sliding_mode_with``, parts inlined)."""
    sliding_mode_with(pendulum_terms, chain_drift, sontag_rate, t, x, p, z, u, g)


@kernel(LAW)
def pendulum_sdre_law(t, x, p, z, u, g, parts):
    """The SDRE law (3.103) on the pendulum (``sliding_mode_with``, parts inlined)."""
    sliding_mode_with(pendulum_terms, chain_drift, sdre_closed_rate, t, x, p, z, u, g)


bind(pendulum_hjb_law, pendulum_terms, chain_drift, hjb_rate)
bind(pendulum_clf_law, pendulum_terms, chain_drift, sontag_rate)
bind(pendulum_sdre_law, pendulum_terms, chain_drift, sdre_closed_rate)


def nonlinear_sliding_mode(problem: NonlinearOsmcProblem, surface_rate) -> SlidingModeControl:
    """The Chapter 3 law (3.3)-(3.6), (3.23)-(3.25) with the given surface rate."""
    if not math.isfinite(problem.M) or not math.isfinite(problem.epsilon):
        raise ValueError("M and epsilon must be finite")
    return SlidingModeControl(
        C=problem.c.tolist(),
        CB=1.0,
        drift=ChainSurfaceDrift(problem),
        M=problem.M,
        epsilon=problem.epsilon,
        surface_rate=surface_rate,
    )
