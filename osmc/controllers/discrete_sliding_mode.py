"""Discrete-time sliding-mode laws of Chapter 4, for x[k+1] = F x + G u + G d.

Two laws, each run once per sampling period T (``control_dt = T``; the backends refuse any
other period):

:class:`ReachingLawDiscreteSMC` (eq. 4.15 on the time-varying surface 4.33-4.34)::

    s_k      = C x_k + phi_k,                 phi_0 = -C x_0
    phi_{k+1} = phi_k - K [x_k; phi_k]        (optimal surface; K = 0 for a static one)
    CG d_{k-1} = C (x_k - F x_{k-1} - G u_{k-1})                            (4.14)
    u_k = -(CG)^-1 [C F x_k + CG d_{k-1} + phi_{k+1} - r s_k + eps T sign(s_k)]

The law is the kernel ``reaching_law``. Internal state (the vector ``z``, set by ``reset``):
phi_k, the previous sample x_{k-1} and the previous control u_{k-1}. At k = 0 there is no
previous sample: the estimate CG d_{-1} is taken as 0 (a decision; the dissertation does
not say). Then s_1 = CG d_0, which may lie outside the band of Theorem 4.1 when
|d_0| > delta_d T (it does for controller 3 of Table 4.1); the figures' first-step spikes
of s (Figs 4.2, 4.8) agree with this choice. Only C applied to
4.14 is used, which is exact whenever the disturbance is matched.

:class:`SwitchedGainDiscreteSMC` (eqs 4.45-4.47 and 4.74-4.76) on a static surface
s_k = C x_k::

    delta_k = |CG| (M + q) / (2 r) sum |x_ki|          (q = 0: the nominal 4.47)
    l_i = -r c_i / CG          if |s_k| <= delta_k
    l_i = -M sign(CG s_k x_ki) otherwise
    u_k = (CG)^-1 [r s_k - C F x_k] + L x_k

Inside the layer this is u_k = -(CG)^-1 C F x_k (4.84), the equivalent control that puts
s_{k+1} = 0 for d = 0. The law is the kernel ``switched_gain``; it keeps no state between
samples.

Both kernels add their sums from 0.0, left to right, as Python's ``sum`` does (the laws
were written in Python first; their rollouts are unchanged bit for bit). A subclass that
rewrites ``__call__`` in Python (``osmc.published.ch4_discrete._SignAtZero``) has no kernel
(``compiled()`` is ``None``): the backends then run it from their interpreted loops, which
call the rewrite.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from osmc.controllers.base import CompiledController, LawKernel
from osmc.design.checks import (
    as_matrix,
    check_non_negative,
    check_nonzero_product,
    check_positive,
    real_number,
)
from osmc.kernels import F8, LAW, VEC, kernel, vector
from osmc.signals import sign

__all__ = ["ReachingLawDiscreteSMC", "SwitchedGainDiscreteSMC"]


def _row(name: str, value, n: int | None = None) -> tuple[float, ...]:
    arr = np.asarray(value, dtype=float).ravel()
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} must have {n} entries, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return tuple(float(v) for v in arr)


def _check_dt(T: float) -> float:
    return check_positive("T (sampling period)", T)


@kernel(F8(VEC, VEC), inline=True)
def _sum_dot(a, x):
    """a . x as Python's ``sum(a_i * x_i)`` adds it: from 0.0, left to right (not
    ``osmc.kernels.dot``, which starts from the first product: the two differ in the sign
    of a zero)."""
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * x[i]
    return acc


def _own_kernel(law: CompiledController, cls: type) -> LawKernel | None:
    """``law``'s kernel, or ``None`` where a subclass of ``cls`` rewrites ``__call__`` in
    Python: the kernel would skip the rewrite (module docstring)."""
    return law._kernel if type(law).__call__ is cls.__call__ else None


def _check_length(n: int, x: Sequence[float]) -> None:
    # The kernels read n entries of x (n from p): refuse another length before they run.
    if len(x) != n:
        raise ValueError(f"x must have length {n}, got {len(x)}")


def _surface_data(F, G, C, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The checks both laws share: F (n, n) finite and non-empty, G and C of n finite
    entries with C G != 0, 0 < r < 1. Returns (F, G as a column, C as a row, C G)."""
    F = as_matrix("F", F)
    n = F.shape[0]
    if F.shape != (n, n):
        raise ValueError(f"F must be square, got shape {F.shape}")
    G_col = np.asarray(_row("G", G, n)).reshape(n, 1)
    C_row = np.asarray(_row("C", C, n)).reshape(1, n)
    # Zero to working precision, not exactly zero: |CG| <= n eps ||C|| ||G|| (checks.py).
    CG = check_nonzero_product(
        "C G",
        (C_row @ G_col)[0, 0],
        C_row,
        G_col,
        detail=f" for C={C_row.ravel().tolist()}, G={G_col.ravel().tolist()}",
    )
    if not 0.0 < real_number("r", r) < 1.0:
        raise ValueError(f"r must satisfy 0 < r < 1, got {r!r}")
    return F, G_col, C_row, CG


@kernel(LAW)
def reaching_law(t, x, p, z, u, g, parts):
    """u_k of eq. 4.15 with 4.14's estimate (module docstring); g = (s, phi, d_hat, u_sw).

    p = (n, 1/CG, r, eps T, K_phi, C, C F, G, K_x, F row-major); z = (phi_k, whether there
    is a previous sample, u_{k-1}, x_{k-1})."""
    n = int(p[0])
    inv_cg, r, eps_t, k_phi = p[1], p[2], p[3], p[4]
    c, cf, gv = p[5 : 5 + n], p[5 + n : 5 + 2 * n], p[5 + 2 * n : 5 + 3 * n]
    kx, f = p[5 + 3 * n : 5 + 4 * n], p[5 + 4 * n : 5 + 4 * n + n * n]
    x_prev = z[3 : 3 + n]
    cg_d = 0.0  # no sample before k = 0 (module docstring)
    if z[1] != 0.0:
        # C (x_k - F x_{k-1} - G u_{k-1}) = C G d_{k-1} (eq. 4.14)
        u_prev = z[2]
        for i in range(n):
            pred = _sum_dot(f[i * n : (i + 1) * n], x_prev) + gv[i] * u_prev
            cg_d += c[i] * (x[i] - pred)
    phi = z[0]
    s = _sum_dot(c, x) + phi
    phi_next = phi - (_sum_dot(kx, x) + k_phi * phi)
    u_sw = inv_cg * (r * s - eps_t * sign(s))
    u0 = -inv_cg * (_sum_dot(cf, x) + cg_d + phi_next) + u_sw
    z[0], z[1], z[2] = phi_next, 1.0, u0
    for i in range(n):
        x_prev[i] = x[i]
    u[0] = u0
    g[0], g[1], g[2], g[3] = s, phi, cg_d * inv_cg, u_sw


class ReachingLawDiscreteSMC(CompiledController):
    """The reaching law with one-step-delayed disturbance compensation, eq. 4.15 (kernel:
    ``reaching_law``).

    Args:
        F (n, n), G (n,): the sampled pair the law was designed on.
        C (n,): surface row (C G != 0).
        r: reaching rate, 0 < r < 1. epsilon: switching gain (eps T sign(s)).
        T: sampling period, s; also ``control_dt``.
        K (n+1,): surface rate v_k = -K [x_k; phi_k] (4.34), or ``None`` for phi == 0.
    Use :meth:`from_design` to build it from :func:`osmc.design.odsmc.odsmc_rate_bounded`.
    """

    diagnostic_names = ("s", "phi", "d_hat", "u_sw")

    def __init__(
        self,
        *,
        F,
        G,
        C,
        r: float,
        epsilon: float,
        T: float,
        K=None,
        input_name: str = "u",
    ) -> None:
        F, G_col, C_row, CG = _surface_data(F, G, C, r)
        n = F.shape[0]
        check_positive("epsilon", epsilon)
        self.control_dt = _check_dt(T)
        self.input_names = (input_name,)
        self.n = n
        self.C = tuple(float(v) for v in C_row.ravel())
        self.CF = tuple(float(v) for v in (C_row @ F).ravel())
        self.CG = CG
        self.inv_CG = 1.0 / CG
        self.G = tuple(float(v) for v in G_col.ravel())
        self.F_rows = tuple(tuple(float(v) for v in row) for row in F)
        self.r = float(r)
        self.eps_T = float(epsilon) * self.control_dt
        if K is None:
            self.time_varying = False
            self.Kx, self.Kphi = (0.0,) * n, 0.0
        else:
            k = _row("K", K, n + 1)
            self.time_varying = True
            self.Kx, self.Kphi = k[:n], k[n]
        p = vector(
            [
                n,
                self.inv_CG,
                self.r,
                self.eps_T,
                self.Kphi,
                *self.C,
                *self.CF,
                *self.G,
                *self.Kx,
                *(v for row in self.F_rows for v in row),
            ]
        )
        self._use(reaching_law, p, np.zeros(3 + n))  # phi = 0, no previous sample, u = 0

    @classmethod
    def from_design(cls, design, *, input_name: str = "u") -> ReachingLawDiscreteSMC:
        """The law of a :class:`~osmc.design.odsmc.RateBoundedOdsmc`."""
        return cls(
            F=design.F,
            G=design.G,
            C=design.C,
            r=design.r,
            epsilon=design.epsilon,
            T=design.T,
            K=design.K,
            input_name=input_name,
        )

    @property
    def phi(self) -> float:
        """phi_k for the next call (after ``reset``: phi_0)."""
        return float(self._kernel.z[0])

    @phi.setter
    def phi(self, value: float) -> None:
        self._kernel.z[0] = value

    @property
    def x_prev(self) -> tuple[float, ...] | None:
        """The previous sample x_{k-1}, or ``None`` before the first call."""
        z = self._kernel.z
        return tuple(z[3:].tolist()) if z[1] != 0.0 else None

    @x_prev.setter
    def x_prev(self, value: Sequence[float] | None) -> None:
        z = self._kernel.z
        if value is None:
            z[1] = 0.0
            z[3:] = 0.0
        else:
            z[3:] = vector(value)  # a wrong length raises (numpy's broadcast error)
            z[1] = 1.0

    @property
    def u_prev(self) -> float:
        """The previous control u_{k-1}, which eq. 4.14 subtracts (0 before the first call)."""
        return float(self._kernel.z[2])

    @u_prev.setter
    def u_prev(self, value: float) -> None:
        self._kernel.z[2] = value

    def compiled(self) -> LawKernel | None:
        return _own_kernel(self, ReachingLawDiscreteSMC)

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != self.n:
            raise ValueError(f"x0 must have length {self.n}, got {len(x0)}")
        z = self._kernel.z
        z[0] = -_sum_dot(vector(self.C), vector(x0)) if self.time_varying else 0.0
        z[1:] = 0.0  # no previous sample; u_{-1} = 0

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        _check_length(self.n, x)
        return super().__call__(t, x)


@kernel(LAW)
def switched_gain(t, x, p, z, u, g, parts):
    """u_k of eq. 4.74 (module docstring); g = (s, delta, inside).

    p = (n, 1/CG, CG, r, M, delta gain |CG| (M + q) / (2 r), C, C F); z unused."""
    n = int(p[0])
    inv_cg, cg, r, m, delta_gain = p[1], p[2], p[3], p[4], p[5]
    c, cf = p[6 : 6 + n], p[6 + n : 6 + 2 * n]
    s = _sum_dot(c, x)
    acc = 0.0
    for i in range(n):
        acc += abs(x[i])
    delta = delta_gain * acc
    inside = abs(s) <= delta
    if inside:
        lx = -r * inv_cg * s  # l_i = -r c_i / CG
    else:
        cgs = cg * s
        acc = 0.0
        for i in range(n):
            acc += sign(cgs * x[i]) * x[i]
        lx = -m * acc
    u[0] = inv_cg * (r * s - _sum_dot(cf, x)) + lx
    g[0], g[1], g[2] = s, delta, 1.0 if inside else 0.0


class SwitchedGainDiscreteSMC(CompiledController):
    """The switched state-gain law of eqs 4.45-4.47 / 4.74-4.76 on s = C x (kernel:
    ``switched_gain``).

    Args:
        F (n, n), G (n,): the pair the law was designed on.
        C (n,): surface row (C G != 0), C* of eq. 4.71 for the optimal design.
        r: 0 < r < 1. M: switching gain (> 0).
        q: disturbance bound widening the layer (4.76); 0 gives the nominal 4.47.
        T: sampling period, s; also ``control_dt``.
    Use :meth:`from_design` to build it from :func:`osmc.design.odsmc.odsmc_state_dependent`.
    """

    diagnostic_names = ("s", "delta", "inside")

    def __init__(
        self,
        *,
        F,
        G,
        C,
        r: float,
        M: float,
        T: float,
        q: float = 0.0,
        input_name: str = "u",
    ) -> None:
        F, _, C_row, CG = _surface_data(F, G, C, r)
        n = F.shape[0]
        check_positive("M", M)
        check_non_negative("q", q)
        self.control_dt = _check_dt(T)
        self.input_names = (input_name,)
        self.n = n
        self.C = tuple(float(v) for v in C_row.ravel())
        self.CF = tuple(float(v) for v in (C_row @ F).ravel())
        self.CG = CG
        self.inv_CG = 1.0 / CG
        self.r = float(r)
        self.M = float(M)
        self.q = float(q)
        self.delta_gain = abs(CG) * (self.M + self.q) / (2.0 * self.r)
        p = vector([n, self.inv_CG, self.CG, self.r, self.M, self.delta_gain, *self.C, *self.CF])
        self._use(switched_gain, p, vector([]))

    @classmethod
    def from_design(cls, design, *, T: float, input_name: str = "u") -> SwitchedGainDiscreteSMC:
        """The law (4.74) of a :class:`~osmc.design.odsmc.StateDependentOdsmc`, run every
        ``T`` seconds (the discrete plant's sample time)."""
        return cls(
            F=design.F,
            G=design.G,
            C=design.C_star,
            r=design.r,
            M=design.M,
            q=design.q,
            T=T,
            input_name=input_name,
        )

    def compiled(self) -> LawKernel | None:
        return _own_kernel(self, SwitchedGainDiscreteSMC)

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        if len(x0) != self.n:
            raise ValueError(f"x0 must have length {self.n}, got {len(x0)}")

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        _check_length(self.n, x)
        return super().__call__(t, x)
