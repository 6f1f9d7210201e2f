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
from collections.abc import Sequence

from osmc.controllers.sliding_mode import SlidingModeControl
from osmc.design.clf import ClfDesign, sontag_formula
from osmc.design.hjb_series import HjbSeriesDesign
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem
from osmc.design.sdre import SdreDesign, chain2_riccati, sdre_rate

__all__ = [
    "ChainSurfaceDrift",
    "HjbSeriesSurfaceRate",
    "SdreSurfaceRate",
    "SontagSurfaceRate",
    "nonlinear_sliding_mode",
]


class _Fbar:
    """fbar(z) = f(x) + C_hat z with Python floats."""

    def __init__(self, problem: NonlinearOsmcProblem) -> None:
        self.drift = problem.plant.drift
        self.n = problem.n
        self.c_hat = tuple(float(v) for v in problem.C_hat[0])

    def __call__(self, x: Sequence[float], phi: float) -> float:
        n = self.n
        acc = self.c_hat[n] * phi
        for i in range(n):
            acc += self.c_hat[i] * x[i]
        return self.drift(x) + acc


class ChainSurfaceDrift:
    """x -> C F(x) = c1 x2 + ... + c_{n-1} x_n + f(x) for the chain (3.1) (CB = 1)."""

    def __init__(self, problem: NonlinearOsmcProblem) -> None:
        self.drift = problem.plant.drift
        self.c = tuple(float(v) for v in problem.c[:-1])

    def __call__(self, x: Sequence[float]) -> float:
        acc = self.drift(x)
        for i, ci in enumerate(self.c):
            acc += ci * x[i + 1]
        return acc


class HjbSeriesSurfaceRate:
    """v* = -fbar(z) - (1/2) B' ∂J^l/∂z (3.22); fbar exact, J^l the design's series."""

    def __init__(self, design: HjbSeriesDesign) -> None:
        if design.problem is None:
            raise ValueError("the HJB design must come from osmc_hjb_series (it needs fbar)")
        self.fbar = _Fbar(design.problem)
        self.half_b_grad = design.B_grad.scale(0.5).compile()
        self.order = design.order

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        z = (*x, phi)
        return -self.fbar(x, phi) - self.half_b_grad(z)


class SontagSurfaceRate:
    """Sontag's formula (3.100) on V = z' Pcal z with Lcal = x'Qx + fbar^2 (3.99)."""

    def __init__(self, design: ClfDesign) -> None:
        if design.problem is None:
            raise ValueError("the CLF design must come from osmc_clf (it needs fbar and Q)")
        problem = design.problem
        self.fbar = _Fbar(problem)
        self.n = problem.n
        # a = 2 z'Pcal A z = z' S z with S = Pcal A + A' Pcal; b = 2 z' Pcal B = g . z.
        S = design.P_cal @ design.A + design.A.T @ design.P_cal
        g = 2.0 * design.P_cal @ design.B[:, 0]
        self.S = tuple(tuple(float(v) for v in row) for row in S)
        self.g = tuple(float(v) for v in g)
        self.Q = tuple(tuple(float(v) for v in row) for row in problem.Q)

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        z = (*x, phi)
        a = 0.0
        for Si, zi in zip(self.S, z, strict=True):
            a += zi * sum(s * zj for s, zj in zip(Si, z, strict=True))
        b = sum(gi * zi for gi, zi in zip(self.g, z, strict=True))
        L = 0.0
        for Qi, xi in zip(self.Q, x, strict=True):
            L += xi * sum(q * xj for q, xj in zip(Qi, x, strict=True))
        fb = self.fbar(x, phi)
        return sontag_formula(a, b, L + fb * fb)


class SdreSurfaceRate:
    """v* = -[B' Pi(z) + N(z)'] z (3.103), Pi from (3.104) solved at every call.

    Args:
        design: the SDRE design.
        solver: ``"closed-form"`` (n = 2, :func:`~osmc.design.sdre.chain2_riccati`, Python
            floats) or ``"care"`` (scipy's generalised CARE on the full (n+1)-state (3.104)).
    """

    SOLVERS = ("closed-form", "care")

    def __init__(self, design: SdreDesign, *, solver: str = "closed-form") -> None:
        if solver not in self.SOLVERS:
            raise ValueError(f"solver must be one of {self.SOLVERS}, got {solver!r}")
        if solver == "closed-form" and design.n != 2:
            raise ValueError(f"the closed form needs n = 2 states, got n = {design.n}")
        self.design = design
        self.solver = solver
        self.fbar = _Fbar(design.problem)
        self.factor = design.problem.plant.drift_factor
        Q = design.Q
        self.q = (float(Q[0, 0]), float(Q[0, 1]), float(Q[1, 1])) if design.n == 2 else None

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        if self.solver == "closed-form":
            k1, k2 = self.factor(x)
            _, p12, p22 = chain2_riccati(k1, k2, *self.q)
            # v* = -[B'Pi + N'] z with Pi = blkdiag(Pi_2, 0), B = [0, -1, 1]:
            # B'Pi z = -(p12 x1 + p22 x2) and N'z = (C_hat + W) z = fbar(z).
            return p12 * x[0] + p22 * x[1] - self.fbar(x, phi)
        return sdre_rate(self.design, x, phi)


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
