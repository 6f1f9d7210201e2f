"""Chapter 2, double integrator (§2.5.3): eq. 2.54, Table 2.1, Tables 2.2-2.3, Figs 2.3-2.6."""

from __future__ import annotations

import numpy as np

from osmc.design.lqr import lqr
from osmc.published import Entry, judge_printed
from osmc.systems.double_integrator import DoubleIntegrator

__all__ = ["entries"]

# Eq. 2.53: Q = diag(100, 100), R = 1 (l. 1924-1930).
Q_2_53 = np.diag([100.0, 100.0])
R_2_53 = np.array([[1.0]])


def _eq_2_54() -> list[Entry]:
    A, B, _ = DoubleIntegrator().matrices()
    K = lqr(A, B, Q_2_53, R_2_53).K[0]
    printed = ("10", "10.9545")  # u_opt = -10 x1 - 10.9545 x2 (l. 1944)
    out = []
    for i, p in enumerate(printed):
        ok = judge_printed(p, K[i])
        out.append(
            Entry(
                key=f"eq2.54.k{i + 1}",
                printed=float(p),
                ours=float(K[i]),
                status="match" if ok else "mismatch",
                reason="LQR gain of eq. 2.53 (Q = diag(100,100), R = 1), u = -Kx; "
                + ("agrees to the printed digits" if ok else "differs beyond the printed digits"),
                source="eq. 2.54, l. 1944",
            )
        )
    return out


def entries() -> list[Entry]:
    return _eq_2_54()
