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

import copy
import math
from collections.abc import Sequence

from osmc.compiled import function
from osmc.controllers.sliding_mode import SlidingModeControl
from osmc.design.clf import ClfDesign, sontag_formula
from osmc.design.hjb_series import HjbSeriesDesign
from osmc.design.nonlinear_osmc import NonlinearOsmcProblem
from osmc.design.sdre import SdreDesign, chain2_riccati, sdre_rate
from osmc.vectorised import NotVectorisable, vectorised

__all__ = [
    "ChainSurfaceDrift",
    "HjbSeriesSurfaceRate",
    "SdreSurfaceRate",
    "SontagSurfaceRate",
    "nonlinear_sliding_mode",
]


def _fbar(problem: NonlinearOsmcProblem):
    """(x, phi) -> fbar(z) = f(x) + C_hat z, one compiled expression (osmc.compiled) with the
    terms in the order c_hat[n] phi + c_hat[0] x1 + ... + c_hat[n-1] xn, then f(x) +."""
    n = problem.n
    c_hat = [float(v) for v in problem.C_hat[0]]
    acc = " + ".join([f"{c_hat[n]!r} * phi", *(f"{c_hat[i]!r} * x[{i}]" for i in range(n))])
    return function("x, phi", f"f(x) + ({acc})", "<fbar>", f=problem.plant.drift)


class ChainSurfaceDrift:
    """x -> C F(x) = c1 x2 + ... + c_{n-1} x_n + f(x) for the chain (3.1) (CB = 1)."""

    def __init__(self, problem: NonlinearOsmcProblem) -> None:
        self.drift = problem.plant.drift
        self.c = tuple(float(v) for v in problem.c[:-1])
        terms = "".join(f" + {ci!r} * x[{i + 1}]" for i, ci in enumerate(self.c))
        self.fn = function("x", f"f(x){terms}", "<chain drift>", f=self.drift)

    def __call__(self, x: Sequence[float]) -> float:
        return self.fn(x)


class HjbSeriesSurfaceRate:
    """v* = -fbar(z) - (1/2) B' ∂J^l/∂z (3.22); fbar exact, J^l the design's series."""

    def __init__(self, design: HjbSeriesDesign) -> None:
        if design.problem is None:
            raise ValueError("the HJB design must come from osmc_hjb_series (it needs fbar)")
        self.fbar = _fbar(design.problem)
        self.half_b_grad = design.B_grad.scale(0.5).compile()
        self.order = design.order
        self.fn = function(
            "t, x, phi",
            "-fbar(x, phi) - grad((*x, phi))",
            "<hjb rate>",
            fbar=self.fbar,
            grad=self.half_b_grad.fn,
        )

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        return self.fn(t, x, phi)


class SontagSurfaceRate:
    """Sontag's formula (3.100) on V = z' Pcal z with Lcal = x'Qx + fbar^2 (3.99)."""

    def __init__(self, design: ClfDesign) -> None:
        if design.problem is None:
            raise ValueError("the CLF design must come from osmc_clf (it needs fbar and Q)")
        problem = design.problem
        self.fbar = _fbar(problem)
        self.n = problem.n
        # a = 2 z'Pcal A z = z' S z with S = Pcal A + A' Pcal; b = 2 z' Pcal B = g . z.
        S = design.P_cal @ design.A + design.A.T @ design.P_cal
        g = 2.0 * design.P_cal @ design.B[:, 0]
        self.S = tuple(tuple(float(v) for v in row) for row in S)
        self.g = tuple(float(v) for v in g)
        self.Q = tuple(tuple(float(v) for v in row) for row in problem.Q)
        # z = (*x, phi); a = sum_i z_i (S_i . z), b = g . z, L = sum_i x_i (Q_i . x), summed
        # in that order (one compiled expression each, osmc.compiled).
        z = [f"x[{i}]" for i in range(self.n)] + ["phi"]

        def quadratic(rows, names) -> str:
            inner = (
                " + ".join(f"{v!r} * {nj}" for v, nj in zip(row, names, strict=True))
                for row in rows
            )
            return " + ".join(f"{ni} * ({e})" for ni, e in zip(names, inner, strict=True))

        b = " + ".join(f"{gi!r} * {zi}" for gi, zi in zip(self.g, z, strict=True))
        source = (
            f"sontag({quadratic(self.S, z)}, {b}, "
            f"({quadratic(self.Q, z[:-1])}) + (f_ := fb(x, phi)) * f_)"
        )
        self.fn = function("t, x, phi", source, "<sontag>", sontag=sontag_formula, fb=self.fbar)

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        return self.fn(t, x, phi)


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
        self.fbar = _fbar(design.problem)
        self.factor = design.problem.plant.drift_factor
        self.riccati = chain2_riccati
        Q = design.Q
        self.q = (float(Q[0, 0]), float(Q[0, 1]), float(Q[1, 1])) if design.n == 2 else None

    def __call__(self, t: float, x: Sequence[float], phi: float) -> float:
        if self.solver == "closed-form":
            k1, k2 = self.factor(x)
            _, p12, p22 = self.riccati(k1, k2, *self.q)
            # v* = -[B'Pi + N'] z with Pi = blkdiag(Pi_2, 0), B = [0, -1, 1]:
            # B'Pi z = -(p12 x1 + p22 x2) and N'z = (C_hat + W) z = fbar(z).
            return p12 * x[0] + p22 * x[1] - self.fbar(x, phi)
        return sdre_rate(self.design, x, phi)

    def vectorised(self) -> SdreSurfaceRate:
        """The closed form over arrays of cases (:mod:`osmc.vectorised`); the numerical
        solver has none."""
        if self.solver != "closed-form":
            raise NotVectorisable("the SDRE's numerical (care) solver has no array form")
        twin = copy.copy(self)
        twin.factor, twin.riccati = vectorised(self.factor), vectorised(self.riccati)
        twin.fbar = vectorised(self.fbar)
        return twin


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
