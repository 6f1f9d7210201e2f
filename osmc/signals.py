"""Scalar nonlinearities shared by every sliding-mode law: sign, saturation, real roots.

``sign``, ``sat`` and the roots ``odd_root`` and ``real_root`` are kernels
(:mod:`osmc.kernels`): the compiled laws call them inline, and Python calls them as plain
functions of floats.
"""

from __future__ import annotations

import math

from numba import types as nt

from osmc.kernels import kernel

__all__ = [
    "boundary_layer",
    "odd_power",
    "odd_root",
    "real_power",
    "real_root",
    "sat",
    "sign",
]


@kernel(nt.float64(nt.float64), inline=True)
def sign(s: float) -> float:
    """Signum: -1.0, 0.0 or 1.0 (``sign(0) == 0``, as the dissertation's sgn of eq. 1.3;
    its eq. 2.5 has sgn(0) = 1, the reading of the ``.reading.sign0_is_1`` rows; NaN gives 0,
    as the comparisons do)."""
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@kernel(nt.float64(nt.float64), inline=True)
def sat(y: float) -> float:
    """Unit saturation: ``y`` clipped to [-1, 1] (NaN stays NaN)."""
    if y > 1.0:
        return 1.0
    if y < -1.0:
        return -1.0
    return y


def boundary_layer(s: float, epsilon: float) -> float:
    """The boundary-layer function sigma_epsilon(s) of Fig. 2.1: ``sat(s / epsilon)``.

    Args:
        s: switching-function value.
        epsilon: boundary-layer half width, > 0 (same unit as ``s``). ``epsilon == 0``
            is not allowed here; use :func:`sign` for the discontinuous law.
    """
    if not epsilon > 0.0:
        raise ValueError(f"epsilon must be > 0 (boundary-layer width), got {epsilon!r}")
    return sat(s / epsilon)


def odd_power(x: float, p: int, q: int) -> float:
    """The real value of x**(p/q) for odd p and q: ``sign(x) * |x|**(p/q)``.

    Terminal sliding surfaces (§5.3, p/q = 3/5) use fractional powers of negative
    numbers; with odd p and q the real root exists and is the one meant.
    """
    if p % 2 == 0 or q % 2 == 0 or q <= 0 or p <= 0:
        raise ValueError(f"odd_power needs positive odd p and q, got p={p!r}, q={q!r}")
    return math.copysign(abs(x) ** (p / q), x)


def real_power(x: float, num: int, den: int, floor: float = 0.0) -> float:
    """The real value of x**(num/den) for an odd positive ``den`` and any integer ``num``:
    sgn(x)**num * |x|**(num/den).

    For ``num < 0`` the magnitude of a nonzero base is floored at ``floor`` (>= 0), and a
    base of exactly zero gives 0.0 (the limit of every product it appears in along a
    terminal sliding motion, §5.3). For ``num > 0`` the floor is ignored.
    """
    if num > 0:
        v = abs(x) ** (num / den)
    elif x == 0.0:
        return 0.0
    else:
        v = max(abs(x), floor) ** (num / den)
    return -v if (num % 2 == 1 and x < 0.0) else v


@kernel(nt.float64(nt.float64, nt.float64), inline=True)
def odd_root(x: float, r: float) -> float:
    """:func:`odd_power` with r = p / q: copysign(|x|**r, x), for a law's kernel."""
    return math.copysign(abs(x) ** r, x)


@kernel(nt.float64(nt.float64, nt.float64, nt.float64, nt.float64), inline=True)
def real_root(x: float, r: float, odd: float, floor: float) -> float:
    """:func:`real_power` with r = num / den and ``odd`` = 1.0 for an odd ``num`` (0.0
    otherwise), for a law's kernel: for r <= 0 a base of zero gives 0.0 and a nonzero
    one's magnitude is floored at ``floor`` (a NaN magnitude gives the floor)."""
    if r > 0.0:
        v = abs(x) ** r
    elif x == 0.0:
        return 0.0
    else:
        a = abs(x)
        v = (a if a > floor else floor) ** r
    return -v if (odd != 0.0 and x < 0.0) else v
