"""Eq. 2.21 / 2.23: the augmented closed loop and its transformed cost."""

from __future__ import annotations

import numpy as np
import pytest

from osmc.design.sliding_surface import augmented_system
from osmc.systems.double_integrator import DoubleIntegrator


def _system():
    A, B, _ = DoubleIntegrator().matrices()
    return A, B, augmented_system(A, B, [0.0, 1.0], 18.6, 0.1, Q=np.diag([100.0, 100.0]))


def test_augmented_dynamics_equal_plant_under_the_law():
    A, B, aug = _system()
    rng = np.random.default_rng(0)
    for _ in range(20):
        z, v, xi = rng.normal(size=3), rng.normal(), rng.normal()
        u = aug.control(z, v)
        x_dot = A @ z[:2] + B[:, 0] * (u + xi)
        z_dot = aug.A_bar @ z + aug.B_bar[:, 0] * v + aug.B_xi[:, 0] * xi
        assert z_dot[:2] == pytest.approx(x_dot, abs=1e-12)
        assert z_dot[2] == pytest.approx(v, abs=1e-15)


def test_transformed_cost_equals_original_pointwise():
    _, _, aug = _system()
    rng = np.random.default_rng(1)
    Q = np.diag([100.0, 100.0])
    for _ in range(20):
        z, v = rng.normal(size=3), rng.normal()
        u = aug.control(z, v)
        original = z[:2] @ Q @ z[:2] + u * u
        transformed = z @ aug.Q_bar @ z + 2 * v * (z @ aug.N_bar[:, 0]) + aug.R_bar[0, 0] * v * v
        assert transformed == pytest.approx(original, rel=1e-12)


def test_refuses_surface_blind_to_the_input():
    A, B, _ = DoubleIntegrator().matrices()
    with pytest.raises(ValueError, match="C B must be nonzero"):
        augmented_system(A, B, [1.0, 0.0], 18.6, 0.1)
    with pytest.raises(ValueError, match="epsilon must be > 0"):
        augmented_system(A, B, [0.0, 1.0], 18.6, 0.0)
