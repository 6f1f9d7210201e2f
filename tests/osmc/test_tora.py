"""The TORA (§5.2.3): eq. 5.17, the cascade transformation 5.18, the Table 5.2 design, its
failure and the corrected design (osmc.systems.tora, osmc.published.ch5_tora)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from osmc.controllers.cascade_sliding_mode import CascadeSlidingModeControl
from osmc.design.cascade import cascade_smc_design, error_variables, surface_for_sliding_poles
from osmc.published import ch5_tora
from osmc.simulate import simulate
from osmc.systems.tora import (
    ToraCascadeForm,
    ToraParameters,
    ToraPlant,
    ToraTransformation,
    from_cascade,
    input_map,
    printed_input_map,
    to_cascade,
)

EPS = ToraParameters().epsilon
RNG_STATES = np.random.default_rng(11).uniform(
    [-2, -2, -2 * math.pi, -3], [2, 2, 2 * math.pi, 3], (20, 4)
)


def _amplitude(r) -> np.ndarray:
    """|(x1, x2)| of the cascade coordinates along a rollout."""
    x = np.array([to_cascade(z, EPS) for z in r.x])
    return np.hypot(x[:, 0], x[:, 1])


# ------------------------------------------------------------------ parameters, plant
def test_spec_masses_make_the_normalisation_the_identity():
    p = ToraParameters()
    assert p.epsilon == 0.1  # Table 5.1 prints 0.1
    assert (p.length_scale, p.time_scale, p.torque_scale) == (1.0, 1.0, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"total_mass": 0.0}, "total_mass"),
        ({"spring": -1.0}, "spring"),
        ({"eccentric_moment": 1.0}, "eps"),
    ],
)
def test_parameters_refuse_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ToraParameters(**kwargs)


def test_plant_solves_the_lagrange_equations():
    # (M_p + m) x'' + m e (th'' cos th - th'^2 sin th) + k x = w_z
    # (I + m e^2) th'' + m e x'' cos th = v + w_theta          (unit parameters, m e = eps)
    plant = ToraPlant()
    rng = np.random.default_rng(5)
    for z in RNG_STATES:
        v, wz, wt = rng.normal(size=3)
        th, om = z[2], z[3]
        Mq = np.array([[1.0, EPS * math.cos(th)], [EPS * math.cos(th), 1.0]])
        rhs = np.array([wz + EPS * om**2 * math.sin(th) - z[0], v + wt])
        acc = np.linalg.solve(Mq, rhs)
        f = plant.f(0.0, z, np.array([v]), np.array([wz, wt]))
        assert f == pytest.approx([z[1], acc[0], om, acc[1]], rel=1e-12, abs=1e-12)


# ------------------------------------------------------------------ transformation 5.18
def test_cascade_transformation_round_trip_is_exact():
    for z in RNG_STATES:
        assert from_cascade(to_cascade(z, EPS), EPS) == pytest.approx(z, abs=1e-14)
        assert to_cascade(from_cascade(z, EPS), EPS) == pytest.approx(z, abs=1e-14)


def test_transformed_dynamics_equal_the_chain_rule_of_5_17():
    # d/dt T(z) = dT/dz f(z, v) (central-difference Jacobian) must equal
    # (x2, -x1 + eps sin x3 + w_z, x4, u + (w_theta - eps cos x3 w_z)/(1 - eps^2 cos^2 x3))
    # with v = input_map(x, u).
    plant = ToraPlant()
    rng = np.random.default_rng(9)
    h = 1e-6
    for z in RNG_STATES:
        u, wz, wt = rng.normal(size=3)
        x = np.array(to_cascade(z, EPS))
        v = input_map(x, u, EPS)
        zdot = plant.f(0.0, z, np.array([v]), np.array([wz, wt]))
        J = np.column_stack(
            [
                (np.array(to_cascade(z + h * e, EPS)) - np.array(to_cascade(z - h * e, EPS)))
                / (2 * h)
                for e in np.eye(4)
            ]
        )
        den = 1.0 - EPS**2 * math.cos(x[2]) ** 2
        expected = [
            x[1],
            -x[0] + EPS * math.sin(x[2]) + wz,
            x[3],
            u + (wt - EPS * math.cos(x[2]) * wz) / den,
        ]
        assert J @ zdot == pytest.approx(expected, rel=1e-8, abs=1e-8)


def test_printed_input_map_is_the_inverse_map():
    # l. 6127: the printed 'v = [eps cos x3 (x1 - (1 + x4^2) eps sin x3) + u]/(1 - eps^2 cos^2)'
    # is theta'' as a function of v; used as v(u) it does not give x4' = u.
    plant = ToraPlant()
    for z in RNG_STATES[:5]:
        x = to_cascade(z, EPS)
        v = 0.7
        th_acc = plant.f(0.0, z, np.array([v]), np.zeros(2))[3]
        assert printed_input_map(x, v, EPS) == pytest.approx(th_acc, rel=1e-13)
        assert input_map(x, printed_input_map(x, v, EPS), EPS) == pytest.approx(v, rel=1e-13)
    z = np.array(ch5_tora.TABLE_5_1_X0)
    x = to_cascade(z, EPS)
    wrong = plant.f(0.0, z, np.array([printed_input_map(x, 1.0, EPS)]), np.zeros(2))[3] - 1.0
    assert abs(wrong) > 0.1  # the published entry eq5.18.input_map


# ------------------------------------------------------------------ the form and design
def test_tora_form_is_5_18_with_the_fictitious_disturbance():
    form = ToraCascadeForm()
    for z in RNG_STATES[:5]:
        x = to_cascade(z, EPS)
        J3 = form.jacobians(x)[2][0][0]
        assert J3 == pytest.approx(EPS * (math.cos(x[2]) - 11.0), rel=1e-14)  # eq. 5.19
        assert 10 * EPS - 1e-15 <= abs(J3) <= 12 * EPS + 1e-15
        # f1 + d2 is the true x2' = -x1 + eps sin x3
        true = -x[0] + EPS * math.sin(x[2])
        assert form.f1(x)[0] + form.known_disturbance(x)[1][0] == pytest.approx(true, abs=1e-14)
    with pytest.raises(ValueError, match="fictitious_gain"):
        ToraCascadeForm(fictitious_gain=1.0)


def test_published_surface_is_hurwitz_nominally_and_meets_the_text_condition():
    d = ch5_tora.design("published")
    assert d.case == 1
    eig = sorted(d.eigenvalues, key=lambda z: (round(z.real, 9), z.imag))
    assert np.array(eig) == pytest.approx([-3.0, -2.5 - 1j, -2.5 + 1j], abs=1e-9)
    assert d.lambda_left == pytest.approx(2.5, abs=1e-9)
    assert d.gamma == 2.2
    assert d.text_condition
    # but the proof's condition 5.11 (Q = I) fails: 1/(2 lambda_max(P)) < gamma
    P = scipy.linalg.solve_continuous_lyapunov(d.A_n.T, -np.eye(3))
    assert d.A_n.T @ P + P @ d.A_n == pytest.approx(-np.eye(3), abs=1e-10)
    assert d.lyapunov_margin == pytest.approx(1.0 / (2.0 * np.max(np.linalg.eigvalsh(P))))
    assert d.lyapunov_margin < 0.12 < d.gamma
    assert not d.lyapunov_condition


def _true_sliding_polynomial(c, kappa):
    """s^3 + c3 s^2 + (g - c2/(kappa - 1)) s + (g c3 - c1/(kappa - 1)), g = kappa/(kappa - 1):
    the linearised dynamics on s = 0 with d2 = kappa eps x3 (derived in ch5_tora)."""
    c1, c2, c3 = c
    g = kappa / (kappa - 1.0)
    return [1.0, c3, g - c2 / (kappa - 1.0), g * c3 - c1 / (kappa - 1.0)]


def test_published_true_sliding_dynamics_are_unstable():
    d = ch5_tora.design("published")
    poly = _true_sliding_polynomial(d.c, 11.0)
    assert poly == pytest.approx([1.0, 8.0, -1.125, 6.625], abs=1e-12)
    expected = sorted(np.roots(poly), key=lambda z: (z.real, z.imag))
    got = sorted(d.actual_sliding_eigenvalues, key=lambda z: (z.real, z.imag))
    assert np.array(got) == pytest.approx(np.array(expected), abs=1e-6)
    assert max(z.real for z in got) == pytest.approx(0.117165, abs=1e-6)
    assert d.actual_sliding_hurwitz is False


@pytest.mark.parametrize("kappa", [2.0, 11.0, 50.0])
def test_no_surface_meeting_the_text_criterion_stabilises_the_true_sliding_dynamics(kappa):
    # Routh on the true polynomial needs c1 > c2 c3, A_n1 Hurwitz needs c1 < c2 c3.
    form = ToraCascadeForm(fictitious_gain=kappa)
    rng = np.random.default_rng(int(kappa))
    for _ in range(6):
        poles = -rng.uniform(0.2, 6.0, 3)
        c = np.poly(poles)[1:][::-1]
        d = cascade_smc_design(form, c, lam=1.0, rho=1.0, M=1.0)
        got = np.sort_complex(d.actual_sliding_eigenvalues)
        assert got == pytest.approx(
            np.sort_complex(np.roots(_true_sliding_polynomial(c, kappa))), abs=1e-5
        )
        assert not d.actual_sliding_hurwitz


def test_corrected_surface_places_the_true_sliding_poles():
    d = ch5_tora.design("corrected")
    got = sorted(d.actual_sliding_eigenvalues, key=lambda z: (round(z.real, 6), z.imag))
    want = sorted(ch5_tora.CORRECTED_POLES, key=lambda z: (round(z.real, 6), z.imag))
    assert np.array(got) == pytest.approx(np.array(want, dtype=complex), abs=1e-7)
    # c from the closed form: c3 = a2, c2 = 11 - 10 a1, c1 = 11 a2 - 10 a0 (kappa = 11)
    a = np.real(np.poly(ch5_tora.CORRECTED_POLES))
    assert d.c == pytest.approx((11 * a[1] - 10 * a[3], 11 - 10 * a[2], a[1]), abs=1e-8)
    assert not np.all(d.eigenvalues.real < 0)  # its nominal A_n1 is not Hurwitz (c2 < 0)
    # the switching gain includes |de4/dx2| d2 = 2.2, which the text's M omits
    assert d.M_E == pytest.approx(abs(d.c[1]) * 2.2 + 2.2, rel=1e-9)


def test_design_variant_names_are_checked():
    with pytest.raises(ValueError, match="variant"):
        ch5_tora.design("fig5.3")


# -------------------------------------------------------------------- closed loop
def test_no_controller_beats_the_platform_bound():
    # x1'' + x1 = eps sin x3 from x1(0) = 1, x2(0) = 0: |x1 amplitude| >= 1 - eps t and
    # x1(pi) <= -1 + 2 eps, so z1(pi) <= -1 + 3 eps = -0.7, whatever v is.
    k = round(math.pi / ch5_tora.CONTROL_DT)
    for variant, T in (("published", 10.0), ("corrected", 40.0)):
        r = ch5_tora.rollout(variant, T)
        assert np.all(_amplitude(r) >= 1.0 - EPS * r.t - 1e-9)
        assert r.x[k, 0] <= -0.7


def test_published_design_does_not_stabilise_the_tora():
    # Fig. 5.3 claims convergence; with Table 5.2 as printed s does not stay near 0
    # (M = 5 << the text's own M(x0) = 224.5) and the oscillation grows.
    r = ch5_tora.rollout("published", 10.0)
    assert r.ok
    s = np.abs(r.signal("s"))
    assert np.max(s[5000:]) > 20.0
    assert r.x[-1, 0] == pytest.approx(-1.396, abs=0.01)  # fig5.3.z1_final
    assert _amplitude(r)[-1] > 1.4  # larger than at t = 0 (1.0)
    assert np.min(r.signal("v")) == pytest.approx(-93.6, abs=0.1)  # v(0), fig5.4.v_min


def test_text_gain_reaches_the_surface_and_still_does_not_converge():
    r = ch5_tora.rollout("text_gain", 20.0)
    s = np.abs(r.signal("s"))
    M = r.signal("M")
    k = int(np.argmax(s < 0.05))
    assert r.t[k] < 0.1
    # After reaching, |s| stays within one hold's drift: |s'| <= M + lam |s| + |c2 - 1| |d2|
    # and the text's M(x) >= c2 |d2| bounds the last term, so |s| <= 2 M dt (lam |s| << M).
    assert np.all(s[k:] <= 2.0 * M[k:] * ch5_tora.CONTROL_DT)
    assert _amplitude(r)[-1] > 1.0  # the unstable sliding dynamics: no convergence


def test_corrected_design_stabilises_the_tora():
    r = ch5_tora.rollout("corrected", 40.0)
    A = _amplitude(r)
    assert A[-1] < 0.01
    assert np.max(np.abs(r.x[-1])) < 0.02
    assert np.max(np.abs(r.x[:, 2])) <= math.pi + 1e-9  # the rotor never turns over
    # The decay follows the slow sliding pair -0.15 +- 1j: over two periods (4 pi s) the peak
    # of A in a one-period window shrinks by e^{-0.15 * 4 pi}; A <= 0.1 there, so the
    # nonlinear terms (relative size O(A^2)) are below 1 %.
    t, period, offset = r.t, 2 * math.pi, 4 * math.pi
    late = t >= t[-1] - period
    early = (t >= t[-1] - period - offset) & (t <= t[-1] - offset)
    assert np.max(A[early]) < 0.1
    ratio = np.max(A[late]) / np.max(A[early])
    assert ratio == pytest.approx(math.exp(-0.15 * offset), rel=0.01)


def test_a_faster_platform_pole_lets_the_rotor_spin():
    # The reason for sigma = 0.15 in CORRECTED_POLES: with -0.25 +- 1j the rotor angle leaves
    # [-pi, pi] from Table 5.1's state.
    form = ch5_tora._form()
    c = surface_for_sliding_poles(form, (-2.0, complex(-0.25, 1.0), complex(-0.25, -1.0)))
    d = cascade_smc_design(
        form,
        c,
        lam=1.0,
        rho=1.0,
        M=None,
        bounds=ch5_tora.text_bounds(corrected=True),
        sliding_check="actual",
    )
    ctl = CascadeSlidingModeControl(d, form, ToraTransformation(), input_names=("v",))
    r = simulate(ToraPlant(), ctl, ch5_tora.TABLE_5_1_X0, duration=40.0, control_dt=1e-3)
    assert np.max(np.abs(r.x[:, 2])) > 1.5 * math.pi


# -------------------------------------------------------------------- published table
def test_published_entries_judge_the_claims():
    entries = {e.key: e for e in ch5_tora.entries()}
    assert len(entries) == len(ch5_tora.entries())
    assert entries["table5.1.epsilon"].status == "match"
    pub = ch5_tora.design("published")
    # Table 5.2's c: the text gives nothing to recompute them from.
    c = entries["table5.2.c"]
    assert c.ours is None and c.status == "not-reproducible"
    # The Lyapunov margin: the text claims it equals lambda_left = 2.5 (no number printed).
    lm = entries["sec5.2.3.lyapunov_margin"]
    assert lm.printed is None
    assert pub.lambda_left == pytest.approx(2.5, abs=1e-9)
    assert lm.ours == pub.lyapunov_margin < 0.12 < pub.gamma < pub.lambda_left
    assert lm.status == "thesis-error"
    # The true sliding dynamics: an unstable pair.
    assert max(z.real for z in pub.actual_sliding_eigenvalues) > 0.1
    assert entries["sec5.2.3.actual_sliding.eigenvalues"].status == "thesis-error"
    # M = 5 is below the text's own M(x0), and with it |s| grows: no sliding mode.
    M = entries["table5.2.M"]
    assert M.ours == pytest.approx(1.0 + 22.25 * 2.2 * math.sqrt(1 + (1 + 1.1 * math.pi) ** 2))
    assert M.printed == 5.0 < M.ours
    s = np.abs(ch5_tora.rollout("published", 10.0).signal("s"))
    assert np.max(s[5000:]) > 20.0 > s[0]
    assert M.status == "thesis-error"
    # The printed input map misses x4' = u by 0.18; the derived one meets it to rounding.
    im = entries["eq5.18.input_map"]
    assert abs(im.ours) > 0.1
    x0 = to_cascade(ch5_tora.TABLE_5_1_X0, EPS)
    acc = ToraPlant().f(
        0.0, np.array(ch5_tora.TABLE_5_1_X0), np.array([input_map(x0, 1.0, EPS)]), np.zeros(2)
    )[3]
    assert abs(acc - 1.0) < 1e-12
    assert im.status == "thesis-error"
    for key in ("fig5.3.z1_final", "fig5.3.text_gain.z1_final"):
        assert entries[key].status == "thesis-error", key
    # z1(pi) <= -1 + 3 eps = -0.7 < -0.5 (test_no_controller_beats_the_platform_bound), so
    # Fig. 5.3's z1 >= -0.5 is impossible for any design: both variants' z1_min agree.
    assert -1.0 + 3.0 * EPS < -0.5
    assert entries["fig5.3.z1_min"].status == "thesis-error"
    assert entries["fig5.3.corrected.z1_min"].status == "thesis-error"
    # Bounds judged as inequalities.
    d2 = entries["sec5.2.3.d2_bound"]
    assert d2.ours <= 2.2 and d2.status == "match"
    # The sharp value is 11 eps sqrt(2) / (10 eps) (from |e1| + |e3| <= sqrt(2) ||E1||); the
    # entry's 25 x 201 grid does not hit its maximiser x1 = -x3/2 -> 0 but comes within 0.01.
    assert 1.1 * math.sqrt(2.0) - 0.01 < d2.ours <= 1.1 * math.sqrt(2.0)
    assert entries["eq5.19.df1dx3_bound"].ours <= 12 * EPS + 1e-12
    assert entries["fig5.3.corrected.z1_final"].status == "figure-only"


def test_text_bounds_beta_e4_2_is_de4_dx2():
    # e4 = -x2 + eps (cos x3 - 11) x4 (ToraCascadeForm.e4_drift): de4/dx2 = -1 everywhere.
    form = ch5_tora._form()
    h = 1e-6
    for z in RNG_STATES[:5]:
        x = np.array(to_cascade(z, EPS))
        e = np.array([0.0, h, 0.0, 0.0])
        de4 = (error_variables(form, x + e)[3][0] - error_variables(form, x - e)[3][0]) / (2 * h)
        assert abs(de4) == pytest.approx(ch5_tora.text_bounds(corrected=True).beta_e4_2, rel=1e-8)
    assert ch5_tora.text_bounds().beta_e4_2 == 0.0
