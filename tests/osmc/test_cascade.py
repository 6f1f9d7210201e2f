"""Cascaded-form sliding-mode control (§5.2): the generic design (osmc.design.cascade) and the
generic law (osmc.controllers.cascade_sliding_mode), on small test forms of eq. 5.2."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from osmc.controllers.cascade_sliding_mode import (
    CascadeSlidingModeControl,
    CascadeSlidingModeLaw,
    solve_small,
)
from osmc.design.cascade import (
    CascadeForm,
    DisturbanceBounds,
    cascade_smc_design,
    companion_from_poles,
    error_variables,
    linearised_cascade,
    sliding_matrix,
    surface_for_sliding_poles,
    surface_rows,
    zero_dynamics_eigenvalues,
)
from osmc.simulate import simulate
from osmc.systems.base import ContinuousPlant


# ------------------------------------------------------------------------- test forms
class Example53(CascadeForm):
    """Eq. 5.3 written as 5.2 (l. 5825-5860): f1 = (g/l) sin x1 + x3^3 + x3, f2 = 0, b = 1,
    d2 = -x3 (fictitious). g/l is not given by the text; G = g/l = 1 1/s^2 here."""

    n = 1
    G = 1.0

    def f1(self, x):
        return (self.G * math.sin(x[0]) + x[2] ** 3 + x[2],)

    def f2(self, x):
        return (0.0,)

    def b(self, x):
        return ((1.0,),)

    def jacobians(self, x):
        return ((self.G * math.cos(x[0]),),), ((0.0,),), ((3 * x[2] ** 2 + 1.0,),), ((0.0,),)

    def e4_drift(self, x):
        x1, x2, x3, x4 = x
        return (
            -self.G * math.sin(x1) * x2 * x2
            + self.G * math.cos(x1) * self.f1(x)[0]
            + 6 * x3 * x4 * x4,
        )

    def known_disturbance(self, x):
        return (0.0,), (-x[2],), (0.0,)


class Undisturbed1(CascadeForm):
    """Case 1 with no disturbance: f1 = -x1 + x3 + 0.5 sin x3, f2 = -x4 + sin x1,
    b = 2 + cos x3 (state-dependent, never 0)."""

    n = 1

    def f1(self, x):
        return (-x[0] + x[2] + 0.5 * math.sin(x[2]),)

    def f2(self, x):
        return (-x[3] + math.sin(x[0]),)

    def b(self, x):
        return ((2.0 + math.cos(x[2]),),)

    def jacobians(self, x):
        return ((-1.0,),), ((0.0,),), ((1.0 + 0.5 * math.cos(x[2]),),), ((0.0,),)

    def e4_drift(self, x):
        # e4 = -x2 + (1 + 0.5 cos x3) x4
        x3, x4 = x[2], x[3]
        J3 = 1.0 + 0.5 * math.cos(x3)
        return (-self.f1(x)[0] - 0.5 * math.sin(x3) * x4 * x4 + J3 * self.f2(x)[0],)


class Undisturbed2(CascadeForm):
    """Case 2: f1 = 0.2 x1 + sin x3 + x4 (df1/dx4 = 1), f2 = -x4, b = 1; on
    f1(0, 0, x3, x4) = 0, x3' = -sin x3 (Assumption 3)."""

    n = 1

    def f1(self, x):
        return (0.2 * x[0] + math.sin(x[2]) + x[3],)

    def f2(self, x):
        return (-x[3],)

    def b(self, x):
        return ((1.0,),)

    def jacobians(self, x):
        return ((0.2,),), ((0.0,),), ((math.cos(x[2]),),), ((1.0,),)

    def known_disturbance(self, x):
        return (0.0,), (0.0,), (0.0,)  # none, but lets the design report the zero dynamics


class Stacked(CascadeForm):
    """n = 2, Case 1: two Undisturbed1-like blocks coupled through a full b."""

    n = 2
    B = ((2.0, 0.5), (0.3, 1.5))

    def f1(self, x):
        return tuple(-x[i] + x[4 + i] + 0.5 * math.sin(x[4 + i]) for i in range(2))

    def f2(self, x):
        return (-x[6] + math.sin(x[1]), -x[7])

    def b(self, x):
        return self.B

    def jacobians(self, x):
        z = ((0.0, 0.0), (0.0, 0.0))
        J3 = ((1.0 + 0.5 * math.cos(x[4]), 0.0), (0.0, 1.0 + 0.5 * math.cos(x[5])))
        return ((-1.0, 0.0), (0.0, -1.0)), z, J3, z

    def e4_drift(self, x):
        f1, f2 = self.f1(x), self.f2(x)
        return tuple(
            -f1[i]
            - 0.5 * math.sin(x[4 + i]) * x[6 + i] ** 2
            + (1.0 + 0.5 * math.cos(x[4 + i])) * f2[i]
            for i in range(2)
        )


class Stacked2(CascadeForm):
    """n = 2, Case 2: two Undisturbed2 blocks coupled through a full b."""

    n = 2
    B = ((1.0, 0.4), (-0.3, 1.2))

    def f1(self, x):
        return tuple(0.2 * x[i] + math.sin(x[4 + i]) + x[6 + i] for i in range(2))

    def f2(self, x):
        return (-x[6], -x[7])

    def b(self, x):
        return self.B

    def jacobians(self, x):
        z = ((0.0, 0.0), (0.0, 0.0))
        J3 = ((math.cos(x[4]), 0.0), (0.0, math.cos(x[5])))
        return ((0.2, 0.0), (0.0, 0.2)), z, J3, ((1.0, 0.0), (0.0, 1.0))

    def known_disturbance(self, x):
        return (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)


class CascadePlant(ContinuousPlant):
    """The cascade form 5.2 itself as a plant (known disturbances included)."""

    def __init__(self, form: CascadeForm):
        self.form = form
        n = form.n
        self.state_names = tuple(f"x{k}" for k in range(4 * n))
        self.input_names = ("u",) if n == 1 else tuple(f"u{i + 1}" for i in range(n))
        self.disturbance_names = ("none",)

    def f(self, t, x, u, d):
        n, form = self.form.n, self.form
        xl = list(x)
        b = np.array(form.b(xl))
        dd = form.known_disturbance(xl)
        d1, d2, d3 = (np.zeros(n),) * 3 if dd is None else (np.array(v) for v in dd)
        return np.concatenate(
            [
                x[n : 2 * n] + d1,
                np.array(form.f1(xl)) + d2,
                x[3 * n :],
                np.array(form.f2(xl)) + b @ u + d3,
            ]
        )


def _surface(form, design, x):
    e1, e2, e3, e4 = (np.array(e) for e in error_variables(form, x))
    c = design.c
    if design.case == 1:
        return c[0] * e1 + c[1] * e2 + c[2] * e3 + e4
    return c[0] * e1 + c[1] * e2 + e3


# ------------------------------------------------------------------ sliding matrices
def test_companion_from_poles_gives_the_printed_tora_surface():
    # Table 5.2's c are the characteristic polynomial of (s + 3)(s^2 + 5 s + 7.25).
    c = companion_from_poles((-3.0, complex(-2.5, 1.0), complex(-2.5, -1.0)))
    assert c == pytest.approx((21.75, 22.25, 8.0), abs=1e-12)

    def order(z):
        return np.array(sorted(z, key=lambda v: (round(v.real, 6), round(v.imag, 6))))

    eig = order(np.linalg.eigvals(sliding_matrix(c, n=2)))
    expected = order(np.repeat([-3.0, -2.5 + 1j, -2.5 - 1j], 2))
    assert eig == pytest.approx(expected, abs=1e-6)  # n copies (Remark, l. 6005)


def test_companion_from_poles_refuses_unstable_or_unpaired_poles():
    with pytest.raises(ValueError, match="negative real parts"):
        companion_from_poles((-1.0, 0.5, -2.0))
    with pytest.raises(ValueError, match="conjugate pairs"):
        companion_from_poles((-1.0, complex(-1.0, 1.0), -2.0))
    with pytest.raises(ValueError, match="2 \\(Case 2\\) or 3"):
        companion_from_poles((-1.0,))


def test_lyapunov_margin_is_not_lambda_left_for_a_companion_matrix():
    # A_n2 = [[0, 1], [-1, -2]] (c = (1, 2)): P A + A'P = -I gives P = [[3/2, 1/2], [1/2, 1/2]],
    # lambda_max(P) = 1 + 1/sqrt(2), margin 1/(2 + sqrt 2); the text's l. 5993 claims 1.
    d = cascade_smc_design(Undisturbed2(), (1.0, 2.0), lam=1.0, rho=1.0, M=2.0)
    assert d.case == 2
    assert d.lambda_left == pytest.approx(1.0, abs=1e-7)
    assert d.lyapunov_margin == pytest.approx(1.0 / (2.0 + math.sqrt(2.0)), rel=1e-12)
    P = scipy.linalg.solve_continuous_lyapunov(d.A_n.T, -np.eye(2))
    assert P == pytest.approx(np.array([[1.5, 0.5], [0.5, 0.5]]), abs=1e-12)


# ------------------------------------------------------------------------ the design
def test_case_detection_and_assumption_margins():
    d1 = cascade_smc_design(Undisturbed1(), (6.0, 11.0, 6.0), lam=1.0, rho=1.0, M=3.0, x3_box=[3.0])
    assert d1.case == 1
    # min of x3 (x3 + 0.5 sin x3) / (1.5 x3^2) on |x3| <= 3 is at x3 = 3 (J3(0) = 1.5).
    assert d1.assumption3_margin == pytest.approx((1.0 + 0.5 * math.sin(3.0) / 3.0) / 1.5)
    d2 = cascade_smc_design(Undisturbed2(), (2.0, 3.0), lam=1.0, rho=1.0, M=2.0)
    assert d2.case == 2
    assert d2.assumption3_margin == pytest.approx(-1.0, abs=1e-12)  # -J4^-1 J3 at 0


def test_switching_gain_formula_of_eq_5_6():
    b = DisturbanceBounds(
        d1=0.3,
        d2=0.7,
        d3=0.2,
        d4=0.1,
        beta1=1.5,
        beta2=0.4,
        beta_u=2.0,
        beta_e4_1=0.25,
        beta_e4_2=0.5,
    )
    c = (6.0, 11.0, 6.0)
    d = cascade_smc_design(Undisturbed1(), c, lam=1.0, rho=0.5, M=None, bounds=b)
    expect_E = 6 * 0.3 + 11 * 0.7 + 6 * (1.5 * 0.3 + 0.4 * 0.7) + 0.25 * 0.3 + 0.5 * 0.7
    assert d.M_E == pytest.approx(expect_E, rel=1e-14)
    assert d.M_const == pytest.approx(2.0 * 0.2 + 0.5, rel=1e-14)
    assert d.M_xi == pytest.approx(2.0 * 0.1, rel=1e-14)
    assert d.gamma == pytest.approx(max(0.3, 0.7, 1.5 * 0.3 + 0.4 * 0.7), rel=1e-14)


def test_law_switching_gain_uses_norm_of_E():
    b = DisturbanceBounds(d2=0.5)
    form = Undisturbed1()
    d = cascade_smc_design(form, (6.0, 11.0, 6.0), lam=1.0, rho=0.5, M=None, bounds=b)
    x = (0.3, -0.2, 0.4, 0.1)
    *_, M = CascadeSlidingModeLaw(d, form)(x)
    e1, e2, e3, _ = error_variables(form, x)
    assert M == pytest.approx(0.5 + 11 * 0.5 * math.sqrt(e1[0] ** 2 + e2[0] ** 2 + e3[0] ** 2))


@pytest.mark.parametrize(
    ("form", "c"),
    [(Undisturbed1(), (6.0, 11.0, 6.0)), (Undisturbed2(), (2.0, 3.0)), (Stacked(), (6, 11, 6))],
    ids=["case1", "case2", "case1-n2"],
)
def test_law_gives_the_reaching_law_of_eq_5_8(form, c):
    # Along the undisturbed closed loop, s' = -M sign(s) - lambda s exactly (5.8 with d = 0):
    # checked against a central difference of s along the flow.
    d = cascade_smc_design(form, c, lam=2.0, rho=1.0, M=3.0)
    law = CascadeSlidingModeLaw(d, form)
    plant = CascadePlant(form)
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = rng.uniform(-1.0, 1.0, 4 * form.n)
        u, s, u_eq, u_sw, M = law(x.tolist())
        assert np.array(u) == pytest.approx(np.array(u_eq) + np.array(u_sw), abs=1e-12)
        F = plant.f(0.0, x, np.array(u), np.zeros(1))
        h = 1e-6
        sdot = _surface(form, d, (x + h * F).tolist()) - _surface(form, d, (x - h * F).tolist())
        sdot /= 2 * h
        expected = -M * np.sign(s) - 2.0 * np.array(s)
        assert sdot == pytest.approx(expected, rel=1e-6, abs=1e-6)


def _law_cases():
    from osmc.design.quadrotor_cascade import TABLE_5_4, quadrotor_cascade_design
    from osmc.published import ch5_quadrotor, ch5_tora
    from osmc.systems.quadrotor import QuadrotorParameters
    from osmc.systems.tora import ToraParameters

    bounds = DisturbanceBounds(d2=0.5)
    cases = []
    for eps in (0.0, 0.05):
        cases += [
            (
                Undisturbed1(),
                cascade_smc_design(
                    Undisturbed1(), (6, 11, 6), lam=2.0, rho=1.0, M=3.0, epsilon=eps
                ),
            ),
            (
                Undisturbed1(),
                cascade_smc_design(
                    Undisturbed1(), (6, 11, 6), lam=1.0, rho=0.5, M=None, bounds=bounds, epsilon=eps
                ),
            ),
            (
                Undisturbed2(),
                cascade_smc_design(
                    Undisturbed2(), (2, 3), lam=1.0, rho=1.0, M=None, bounds=bounds, epsilon=eps
                ),
            ),
            (
                Stacked(),
                cascade_smc_design(Stacked(), (6, 11, 6), lam=2.0, rho=1.0, M=3.0, epsilon=eps),
            ),
            (
                Stacked2(),
                cascade_smc_design(
                    Stacked2(), (2, 3), lam=1.0, rho=1.0, M=None, bounds=bounds, epsilon=eps
                ),
            ),
        ]
        quad = quadrotor_cascade_design(
            QuadrotorParameters(),
            TABLE_5_4,
            ch5_quadrotor.X0,
            state_dependent_gain=True,
            switching_epsilon=eps,
        )
        cases.append((quad.form, quad.cascade))
    for variant in ch5_tora.VARIANTS:
        tora = ch5_tora.design(variant, ToraParameters())
        cases.append((ch5_tora._form(ToraParameters()), tora))
    return cases


def _reference_law(form, design, x):
    """The law of the module docstring in numpy (np.linalg.solve): the oracle of the
    kernel ``cascade_law``."""
    n = form.n
    x = np.asarray(x, dtype=float)
    x1, x2, x4 = x[:n], x[n : 2 * n], x[3 * n :]
    f1 = np.array(form.f1(x.tolist()))
    J1, J2, J3, J4 = (np.array(J) for J in form.jacobians(x.tolist()))
    b = np.array(form.b(x.tolist()))
    e4 = J1 @ x2 + J2 @ f1 + J3 @ x4
    c = design.c
    if design.case == 1:
        s = c[0] * x1 + c[1] * x2 + c[2] * f1 + e4
        drift = c[0] * x2 + c[1] * f1 + c[2] * e4 + np.array(form.e4_drift(x.tolist()))
        J, E = J3, np.concatenate([x1, x2, f1])
    else:
        s = c[0] * x1 + c[1] * x2 + f1
        drift = c[0] * x2 + c[1] * f1 + e4 + J4 @ np.array(form.f2(x.tolist()))
        J, E = J4, np.concatenate([x1, x2])
    M = design.M_const + design.M_E * np.linalg.norm(E)
    if design.M_xi:
        M += design.M_xi * np.linalg.norm(form.xi(x.tolist()))
    sw = np.clip(s / design.epsilon, -1, 1) if design.epsilon > 0 else np.sign(s)
    u_eq = np.linalg.solve(J @ b, -drift)
    u_sw = np.linalg.solve(J @ b, -(M * sw + design.lam * s))
    return u_eq + u_sw, s, u_eq, u_sw, M


def test_cascade_law_kernel_equals_the_numpy_reference():
    # Every form (n = 1 and 2, Case 1 and 2, the TORA's and the quadrotor's), constant and
    # state-dependent M, sign and boundary layer, at 20 points each: the kernel and the
    # formulas in numpy agree to rounding (solve vs elimination, a few ulps of the terms).
    rng = np.random.default_rng(11)
    for form, design in _law_cases():
        law = CascadeSlidingModeLaw(design, form)
        for x in rng.uniform(-0.5, 0.5, size=(20, 4 * form.n)):
            got = law(x.tolist())
            want = _reference_law(form, design, x)
            for g, w in zip(got, want, strict=True):
                scale = 1.0 + np.max(np.abs(w))
                np.testing.assert_allclose(g, w, rtol=0, atol=1e-12 * scale)


def test_case1_closed_loop_reaches_then_follows_the_nominal_sliding_dynamics():
    form = Undisturbed1()
    poles = (-1.0, -2.0, -3.0)
    d = cascade_smc_design(form, companion_from_poles(poles), lam=1.0, rho=1.0, M=2.0)
    ctl = CascadeSlidingModeControl(d, form)
    dt = 1e-3
    r = simulate(CascadePlant(form), ctl, [1.0, 0.0, 0.5, 0.0], duration=8.0, control_dt=dt)
    s = r.signal("s")
    # Reaching: s' = -M sign(s) - lambda s from s0 reaches 0 at ln(1 + lambda |s0| / M)/lambda.
    s0 = float(s[0])
    t_reach = math.log(1.0 + abs(s0) / 2.0)
    k = int(np.argmax(np.sign(s) != np.sign(s0)))
    assert r.t[k] == pytest.approx(t_reach, abs=2 * dt)
    # After reaching: E' = A_n1 E + B s with |s| <= max |s| late; the deviation from the
    # free sliding dynamics is bounded by the L1 norm of e^{A t} B times that max.
    A = d.A_n
    B = np.array([0.0, 0.0, 1.0])
    l1, _ = scipy.integrate.quad(lambda t: np.abs(scipy.linalg.expm(A * t) @ B).max(), 0, 40)
    s_max = float(np.max(np.abs(s[k:])))
    E = np.array([[*error_variables(form, x.tolist())[:3]] for x in r.x[k:]])[:, :, 0]
    t = r.t[k:] - r.t[k]
    E_free = np.array([scipy.linalg.expm(A * ti) @ E[0] for ti in t[::500]])
    assert np.max(np.abs(E[::500] - E_free)) <= l1 * s_max
    # chatter of the sampled sign law: one hold of |s'| = M + lam |s| (M = 2), plus the O(dt)
    # relative change of the drift over the hold
    assert s_max <= 2.0 * dt * 1.01


def test_case2_closed_loop_converges_with_the_zero_dynamics_of_the_design():
    form = Undisturbed2()
    d = cascade_smc_design(form, (2.0, 3.0), lam=1.0, rho=1.0, M=2.0)
    # zero dynamics: roots of s^2 + 3 s + 2 and x3' = -x3 (Assumption 3 at 0)
    assert np.sort(d.actual_sliding_eigenvalues.real) == pytest.approx([-2, -1, -1], abs=1e-6)
    r = simulate(
        CascadePlant(form),
        CascadeSlidingModeControl(d, form),
        [0.5, 0.0, 0.3, 0.0],
        duration=12.0,
        control_dt=1e-3,
    )
    # slowest mode e^{-t}: |x(12)| <= ~|x0| e^{-12} * (polynomial factor), far below 1e-3
    assert np.max(np.abs(r.x[-1])) < 1e-3


def test_text_example_5_3_has_an_unstable_sliding_mode_whatever_c():
    # l. 5860: "Clearly, Assumption 1-8 are all satisfied" with |d2| <= (1 + g/l) ||E1||.
    # The linearisation of 5.3 has the uncontrollable mode +sqrt(g/l), which no surface
    # removes: the true sliding dynamics are (s + c3)(s^2 - g/l).
    form = Example53()
    bounds = DisturbanceBounds(d2=1.0 + form.G, beta1=form.G, beta_u=1.0)
    d = cascade_smc_design(
        form, companion_from_poles((-3, -3, -3)), lam=1, rho=1, M=5, bounds=bounds, x3_box=[2.0]
    )
    assert d.text_condition  # gamma = 2 < lambda_left = 3
    assert not d.lyapunov_condition
    eig = np.sort(d.actual_sliding_eigenvalues.real)
    assert eig == pytest.approx([-9.0, -math.sqrt(form.G), math.sqrt(form.G)], abs=1e-6)
    assert d.actual_sliding_hurwitz is False
    with pytest.raises(ValueError, match="no surface c places"):
        surface_for_sliding_poles(form, (-1.0, -2.0, -3.0))


def test_zero_dynamics_of_a_linear_chain():
    # x1' = x2, x2' = x3, x3' = u, s = c1 x1 + c2 x2 + x3: zeros = roots of s^2 + c2 s + c1.
    A = np.diag([1.0, 1.0], 1)
    B = np.array([[0.0], [0.0], [1.0]])
    eig = zero_dynamics_eigenvalues(A, B, np.array([[2.0, 3.0, 1.0]]))
    assert np.sort(eig.real) == pytest.approx([-2.0, -1.0], abs=1e-12)


def test_linearised_cascade_and_surface_rows_of_example_5_3():
    form = Example53()
    A, B = linearised_cascade(form)
    expected = np.array([[0, 1, 0, 0], [form.G, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]], float)
    assert A == pytest.approx(expected, abs=1e-8)
    assert B.ravel() == pytest.approx([0, 0, 0, 1])
    # s = c1 x1 + c2 x2 + c3 (G x1 + x3) + (G x2 + x4) near 0
    S = surface_rows(form, (1.0, 2.0, 3.0), 1)
    assert S.ravel() == pytest.approx([1 + 3 * form.G, 2 + form.G, 3, 1], abs=1e-8)


def test_solve_small_matches_numpy():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 4):
        A = rng.normal(size=(n, n)) + 3 * np.eye(n)
        y = rng.normal(size=n)
        z = solve_small(A.tolist(), y.tolist())
        assert np.array(z) == pytest.approx(np.linalg.solve(A, y), rel=1e-12, abs=1e-12)
    with pytest.raises(ZeroDivisionError):
        solve_small([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])


def test_solve_small_refuses_matrices_singular_to_working_precision():
    # 2 x 2: det = 8.9e-16 (one ulp of 4 on d) against the bound 4 eps (|a d| + |b c|) = 7e-15.
    with pytest.raises(ZeroDivisionError, match="singular 2 x 2 matrix"):
        solve_small([[1.0, 2.0], [2.0, 4.0 + 2.0**-50]], [1.0, 1.0])
    z = solve_small([[1.0, 2.0], [2.0, 4.0 + 4e-8]], [1.0, 1.0])  # det 4e-8: clearly regular
    assert np.array(z) == pytest.approx(
        np.linalg.solve([[1.0, 2.0], [2.0, 4.0 + 4e-8]], [1.0, 1.0]), rel=1e-6
    )  # rel 1e-6: cond = 6e8 amplifies the rounding of two different eliminations
    # 3 x 3: rows in arithmetic progression are singular in exact arithmetic; elimination
    # leaves a last pivot of 1e-16 (the exact test solved it, to (-2.5, 4, -1.5)), below the
    # bound n eps max |a_ij| = 6e-15.
    for A in (
        [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]],
        [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9]],
    ):
        with pytest.raises(ZeroDivisionError, match="singular matrix in the cascade law: pivot"):
            solve_small(A, [1.0, 1.0, 1.0])


# ------------------------------------------------------------------------- bad input
class _F1NotZero(Undisturbed1):
    def f1(self, x):
        return (-x[0] + x[2] + 0.5 * math.sin(x[2]) + 0.1,)


class _J3Singular(Undisturbed1):
    # f1 = -x1 + x3^3: df1/dx3 = 0 at the origin
    def f1(self, x):
        return (-x[0] + x[2] ** 3,)

    def jacobians(self, x):
        return ((-1.0,),), ((0.0,),), ((3 * x[2] ** 2,),), ((0.0,),)


class _TwoRoots(Undisturbed1):
    # f1(0, 0, x3) = x3 - x3^3 / 4 vanishes at x3 = +-2 too
    def f1(self, x):
        return (-x[0] + x[2] - x[2] ** 3 / 4,)

    def jacobians(self, x):
        return ((-1.0,),), ((0.0,),), ((1 - 0.75 * x[2] ** 2,),), ((0.0,),)

    def e4_drift(self, x):
        return (-self.f1(x)[0] - 1.5 * x[2] * x[3] ** 2 + (1 - 0.75 * x[2] ** 2) * self.f2(x)[0],)


class _Case2Unstable(Undisturbed2):
    # f1 = 0.2 x1 - sin x3 + x4: on f1 = 0, x3' = sin x3 (unstable)
    def f1(self, x):
        return (0.2 * x[0] - math.sin(x[2]) + x[3],)

    def jacobians(self, x):
        return ((0.2,),), ((0.0,),), ((-math.cos(x[2]),),), ((1.0,),)


class _WrongJacobian(Undisturbed1):
    def jacobians(self, x):
        return ((-1.0,),), ((0.0,),), ((1.0,),), ((0.0,),)  # misses 0.5 cos x3


class _WrongDrift(Undisturbed1):
    def e4_drift(self, x):
        return (-self.f1(x)[0],)


SAMPLE = [(0.2, -0.1, 0.7, 0.4)]


@pytest.mark.parametrize(
    ("form", "kwargs", "match"),
    [
        (_F1NotZero(), {}, "Assumption 1"),
        (_J3Singular(), {}, "Assumption 2"),
        (_TwoRoots(), {"x3_box": [3.0]}, "Assumption 3"),
        (_WrongJacobian(), {"samples": SAMPLE}, "jacobians"),
        (_WrongDrift(), {"samples": SAMPLE}, "e4_drift"),
    ],
    ids=["assumption1", "assumption2", "assumption3", "jacobian", "e4_drift"],
)
def test_design_refuses_a_form_that_breaks_the_assumptions(form, kwargs, match):
    with pytest.raises(ValueError, match=match):
        cascade_smc_design(form, (6.0, 11.0, 6.0), lam=1.0, rho=1.0, M=2.0, **kwargs)


def test_design_refuses_case2_with_unstable_manifold():
    with pytest.raises(ValueError, match="Assumption 3"):
        cascade_smc_design(_Case2Unstable(), (2.0, 3.0), lam=1.0, rho=1.0, M=2.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"c": (6.0, 11.0)}, "Case 1"),
        ({"c": (6.0, 11.0, 6.0, 1.0)}, "c must be 3"),
        ({"c": (10.0, 1.0, 1.0)}, "not make the sliding matrix A_n1 Hurwitz"),  # c2 c3 < c1
        ({"lam": 0.0}, "lam"),
        ({"rho": -1.0}, "rho"),
        ({"M": 0.5}, "M must be >= rho"),
        ({"M": None}, "needs bounds"),
        ({"epsilon": -0.1}, "epsilon"),
        ({"sliding_check": "both"}, "sliding_check"),
        ({"sliding_check": "actual"}, "known_disturbance"),
        ({"x3_box": [-1.0]}, "x3_box"),
        ({"samples": [(1.0, 2.0)]}, "samples\\[0\\]"),
    ],
)
def test_design_refuses_bad_arguments(kwargs, match):
    args = {"c": (6.0, 11.0, 6.0), "lam": 1.0, "rho": 1.0, "M": 2.0, **kwargs}
    c = args.pop("c")
    with pytest.raises(ValueError, match=match):
        cascade_smc_design(Undisturbed1(), c, **args)


def test_disturbance_bounds_refuse_negative_values():
    with pytest.raises(ValueError, match="d2"):
        DisturbanceBounds(d2=-1.0)


def test_law_refuses_a_form_of_another_size_and_controller_a_wrong_x0():
    d = cascade_smc_design(Undisturbed1(), (6.0, 11.0, 6.0), lam=1.0, rho=1.0, M=2.0)
    with pytest.raises(ValueError, match=r"form\.n"):
        CascadeSlidingModeLaw(d, Stacked())
    ctl = CascadeSlidingModeControl(d, Undisturbed1())
    with pytest.raises(ValueError, match="cascade coordinates"):
        ctl.reset([0.0, 0.0, 0.0])
    assert ctl.diagnostic_names == ("s", "u_eq", "u_sw", "M", "u_cascade")
    names = CascadeSlidingModeControl(
        cascade_smc_design(Stacked(), (6, 11, 6), lam=1.0, rho=1.0, M=2.0), Stacked()
    ).diagnostic_names
    assert names[:2] == ("s1", "s2") and names[-2:] == ("u_cascade1", "u_cascade2")
