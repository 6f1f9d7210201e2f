"""Multivariate polynomials with float coefficients, for power-series designs (§3.3).

A :class:`Polynomial` in ``nvars`` variables is an immutable map from exponent tuples to
coefficients (zero coefficients are dropped). It supports what the order-by-order solution
of the HJB equation needs: sums, products, partial derivatives, homogeneous parts,
evaluation, and the matrix of a linear operator on the homogeneous polynomials of one
degree (:func:`monomials` fixes the basis order).

Design procedures use it freely; a control law evaluates one packed into its parameters
(:meth:`Polynomial.packed`) by the kernel :func:`evaluate_packed`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from osmc.kernels import F8, VEC, kernel

__all__ = ["Polynomial", "evaluate_packed", "monomials"]

Exponent = tuple[int, ...]


def monomials(nvars: int, degree: int) -> tuple[Exponent, ...]:
    """All exponent tuples of total ``degree`` in ``nvars`` variables, in descending
    lexicographic order (x1^d first): the basis of the homogeneous polynomials of a degree."""
    if nvars < 1:
        raise ValueError(f"nvars must be >= 1, got {nvars!r}")
    if degree < 0:
        raise ValueError(f"degree must be >= 0, got {degree!r}")
    out = [e for e in itertools.product(range(degree, -1, -1), repeat=nvars) if sum(e) == degree]
    return tuple(out)


@dataclass(frozen=True)
class Polynomial:
    """sum_e coeffs[e] * prod_i x_i^e_i in ``nvars`` variables.

    Build with :meth:`from_dict`, :meth:`linear`, :meth:`quadratic` or :meth:`zero`;
    ``terms`` holds the nonzero (exponent, coefficient) pairs sorted by degree, then
    descending lexicographically.
    """

    nvars: int
    terms: tuple[tuple[Exponent, float], ...]

    # --------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, nvars: int, coeffs: Mapping[Exponent, float]) -> Polynomial:
        clean: dict[Exponent, float] = {}
        for e, c in coeffs.items():
            e = tuple(int(k) for k in e)
            if len(e) != nvars or any(k < 0 for k in e):
                raise ValueError(f"exponent {e} is not a valid monomial in {nvars} variables")
            c = float(c)
            if not math.isfinite(c):
                raise ValueError(f"coefficient of {e} must be finite, got {c!r}")
            if c != 0.0:
                clean[e] = clean.get(e, 0.0) + c
        items = sorted(
            ((e, c) for e, c in clean.items() if c != 0.0),
            key=lambda item: (sum(item[0]), tuple(-k for k in item[0])),
        )
        return cls(nvars=nvars, terms=tuple(items))

    @classmethod
    def zero(cls, nvars: int) -> Polynomial:
        return cls(nvars=nvars, terms=())

    @classmethod
    def linear(cls, c: Sequence[float]) -> Polynomial:
        """c . x."""
        n = len(c)
        return cls.from_dict(
            n, {tuple(int(i == j) for j in range(n)): ci for i, ci in enumerate(c)}
        )

    @classmethod
    def quadratic(cls, P) -> Polynomial:
        """x' P x for a square P (only its symmetric part counts)."""
        P = np.asarray(P, dtype=float)
        n = P.shape[0]
        coeffs: dict[Exponent, float] = {}
        for i in range(n):
            for j in range(n):
                e = [0] * n
                e[i] += 1
                e[j] += 1
                coeffs[tuple(e)] = coeffs.get(tuple(e), 0.0) + float(P[i, j])
        return cls.from_dict(n, coeffs)

    # ------------------------------------------------------------------- access
    def as_dict(self) -> dict[Exponent, float]:
        return dict(self.terms)

    def coefficient(self, exponent: Iterable[int]) -> float:
        return self.as_dict().get(tuple(int(k) for k in exponent), 0.0)

    @property
    def degree(self) -> int:
        """Total degree (-1 for the zero polynomial)."""
        return max((sum(e) for e, _ in self.terms), default=-1)

    @property
    def min_degree(self) -> int:
        """Lowest degree of a nonzero term (-1 for the zero polynomial)."""
        return min((sum(e) for e, _ in self.terms), default=-1)

    def homogeneous(self, degree: int) -> Polynomial:
        """The part of total ``degree``."""
        return Polynomial(self.nvars, tuple((e, c) for e, c in self.terms if sum(e) == degree))

    def truncate(self, degree: int) -> Polynomial:
        """The terms of total degree <= ``degree``."""
        return Polynomial(self.nvars, tuple((e, c) for e, c in self.terms if sum(e) <= degree))

    def coefficients(self, degree: int) -> np.ndarray:
        """Coefficients of the degree-``degree`` part in the order of :func:`monomials`."""
        d = self.as_dict()
        return np.array([d.get(e, 0.0) for e in monomials(self.nvars, degree)])

    @classmethod
    def from_coefficients(cls, nvars: int, degree: int, values: Sequence[float]) -> Polynomial:
        basis = monomials(nvars, degree)
        if len(values) != len(basis):
            raise ValueError(
                f"need {len(basis)} coefficients for degree {degree}, got {len(values)}"
            )
        return cls.from_dict(nvars, dict(zip(basis, values, strict=True)))

    # --------------------------------------------------------------- arithmetic
    def _check(self, other: Polynomial) -> None:
        if other.nvars != self.nvars:
            raise ValueError(f"polynomials in {self.nvars} and {other.nvars} variables do not mix")

    def __add__(self, other: Polynomial) -> Polynomial:
        self._check(other)
        d = self.as_dict()
        for e, c in other.terms:
            d[e] = d.get(e, 0.0) + c
        return Polynomial.from_dict(self.nvars, d)

    def __neg__(self) -> Polynomial:
        return self.scale(-1.0)

    def __sub__(self, other: Polynomial) -> Polynomial:
        return self + (-other)

    def scale(self, k: float) -> Polynomial:
        return Polynomial.from_dict(self.nvars, {e: k * c for e, c in self.terms})

    def __mul__(self, other: Polynomial | float) -> Polynomial:
        if not isinstance(other, Polynomial):
            return self.scale(float(other))
        self._check(other)
        d: dict[Exponent, float] = {}
        for a, x in self.terms:
            for b, y in other.terms:
                e = tuple(i + j for i, j in zip(a, b, strict=True))
                d[e] = d.get(e, 0.0) + x * y
        return Polynomial.from_dict(self.nvars, d)

    __rmul__ = __mul__

    def diff(self, i: int) -> Polynomial:
        """∂/∂x_i (0-based index)."""
        if not 0 <= i < self.nvars:
            raise ValueError(f"variable index must be in [0, {self.nvars}), got {i!r}")
        d: dict[Exponent, float] = {}
        for e, c in self.terms:
            if e[i] > 0:
                k = list(e)
                k[i] -= 1
                d[tuple(k)] = d.get(tuple(k), 0.0) + c * e[i]
        return Polynomial.from_dict(self.nvars, d)

    def gradient(self) -> tuple[Polynomial, ...]:
        return tuple(self.diff(i) for i in range(self.nvars))

    def directional(self, b: Sequence[float]) -> Polynomial:
        """b . ∇p for a constant vector b (e.g. B' ∂J/∂x)."""
        out = Polynomial.zero(self.nvars)
        for i, bi in enumerate(b):
            if bi != 0.0:
                out = out + self.diff(i).scale(float(bi))
        return out

    def along(self, fields: Sequence[Polynomial]) -> Polynomial:
        """∇p . F for a polynomial vector field F (one polynomial per variable)."""
        if len(fields) != self.nvars:
            raise ValueError(f"need {self.nvars} field components, got {len(fields)}")
        out = Polynomial.zero(self.nvars)
        for i, fi in enumerate(fields):
            out = out + self.diff(i) * fi
        return out

    # --------------------------------------------------------------- evaluation
    def __call__(self, x: Sequence[float]) -> float:
        if len(x) != self.nvars:
            raise ValueError(f"x must have length {self.nvars}, got {len(x)}")
        total = 0.0
        for e, c in self.terms:
            term = c
            for xi, k in zip(x, e, strict=True):
                if k:
                    term *= float(xi) ** k
            total += term
        return total

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Vectorised evaluation at the rows of ``X`` (shape (m, nvars))."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        out = np.zeros(X.shape[0])
        for e, c in self.terms:
            out += c * np.prod(X ** np.asarray(e), axis=1)
        return out

    def packed(self) -> list[float]:
        """The polynomial as :func:`evaluate_packed` reads it: (terms, nvars, then per term
        its coefficient and exponents)."""
        out = [float(len(self.terms)), float(self.nvars)]
        for e, c in self.terms:
            out += [float(c), *map(float, e)]
        return out


@kernel(F8(VEC, VEC, F8), inline=True)
def evaluate_packed(p, x, last):
    """A packed polynomial (:meth:`Polynomial.packed`) at z = (x[0], ..., x[nvars - 2],
    last): each term c z_0 z_0 z_1 ... multiplied left to right, the terms summed in their
    order (0 for none)."""
    n_terms, nvars = int(p[0]), int(p[1])
    acc = 0.0
    for j in range(n_terms):
        at = 2 + j * (nvars + 1)
        term = p[at]
        for i in range(nvars):
            zi = x[i] if i < nvars - 1 else last
            for _ in range(int(p[at + 1 + i])):
                term = term * zi
        acc = term if j == 0 else acc + term
    return acc
