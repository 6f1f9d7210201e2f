"""The noise identification of Tables 2.2-2.3 (osmc.published.ch2_noise): its exact second
moments against simulated realisations, its closed forms against quadrature, and the fit
it finds pinned."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from osmc.disturbances import BandLimitedNoise
from osmc.published import ch2_double_integrator as ch2
from osmc.published import ch2_noise
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator


@pytest.mark.parametrize("name", ["optimal", "smc"])
def test_exact_expected_i2_is_the_mean_of_simulated_realisations(name):
    # The other method: 60 realisations of the sampled-data loop (the SMC with its
    # saturation) under held Gaussian noise of 3 ms; their mean lies within 4 standard
    # errors of the exact second-moment value (a chance below 1e-4 under normality).
    T, std = 3e-3, 6.0
    law = ch2.controllers()[name]
    runs = [
        simulate(
            DoubleIntegrator(),
            law,
            ch2.X0,
            duration=ch2.DURATION,
            control_dt=ch2.CONTROL_DT,
            disturbance=BandLimitedNoise(sample_time=T, std=std, bound=math.inf, seed=100 + s),
        )
        for s in range(60)
    ]
    values = np.array([ch2.i2(r) for r in runs])
    exact = ch2_noise.expected_costs(name, T, std * std)
    assert abs(values.mean() - exact) <= 4.0 * values.std(ddof=1) / math.sqrt(values.size)


def test_expected_i2_is_linear_in_the_variance_and_refuses_other_hold_times():
    a = ch2_noise.expected_costs("optimal", 2e-3, 1.0)
    assert ch2_noise.expected_costs("optimal", 2e-3, 7.5) == pytest.approx(7.5 * a, rel=1e-12)
    with pytest.raises(ValueError, match=r"hold_time must be a whole multiple of 0\.0001 s"):
        ch2_noise.expected_costs("optimal", 2.55e-3, 1.0)
    with pytest.raises(ValueError, match="name must be one of"):
        ch2_noise.expected_costs("osmc", 2e-3, 1.0)


def test_expected_i1_adds_the_noise_to_the_noise_free_cost():
    # Zero variance: E[I1] is the noise-free run's I1 (simulated, exact ZOH). The table's
    # I1 integrates the 1 ms samples by the trapezoid rule, whose relative error on a
    # trajectory of rates up to ~10 rad/s is about (h omega)^2 / 12 = 1e-5; the exact
    # integral here differs from it by 7e-7.
    free = ch2.cost_study().noise_free["optimal"]
    assert ch2_noise.i1_expected("optimal", 1e-3, 0.0) == pytest.approx(ch2.i1(free), rel=1e-5)
    assert ch2_noise.i1_expected("optimal", 1e-3, 40.0) > ch2.i1(free)


@pytest.mark.parametrize(("std", "bound"), [(1.0, 2.0), (6.5, 15.0), (20.0, 15.0)])
def test_clipped_gaussian_variance_is_the_integral(std, bound):
    def density(z):
        return math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)

    a = bound / std
    inside, _ = scipy.integrate.quad(lambda z: (std * z) ** 2 * density(z), -a, a)
    tails = 2.0 * bound**2 * scipy.integrate.quad(density, a, math.inf)[0]
    assert ch2_noise._clipped_variance(std, bound) == pytest.approx(inside + tails, rel=1e-9)


def test_the_fit_reproduces_both_printed_means_at_a_hold_time_of_2_5_ms():
    fit = ch2_noise.identify()
    b = fit.best
    assert b.hold_time == pytest.approx(2.5e-3)
    assert b.intensity == pytest.approx(0.1028, rel=1e-3)
    assert abs(b.z_optimal) < 0.05 and abs(b.z_smc) < 0.05
    within = [r.hold_time for r in fit.rows if max(abs(r.z_optimal), abs(r.z_smc)) <= 1.0]
    assert min(within) == pytest.approx(1.5e-3) and max(within) == pytest.approx(3.5e-3)
    # Far from the fit, the two means cannot both be met: 10 ms (our default) is 2.9
    # standard errors off for the SMC at the best common W.
    row_10ms = next(r for r in fit.rows if r.hold_time == pytest.approx(1e-2))
    assert row_10ms.chi2 > 50.0
    assert fit.layer_fraction < 1e-6  # the SMC's loop stays inside its layer: linear


def test_only_the_bounded_distributions_keep_the_printed_bound():
    fit = ch2_noise.identify()
    by = {d.distribution: d for d in fit.distributions}
    assert not by["gaussian"].bound_holds  # std 6.4: 15 is 2.3 sd, 80,000 samples
    assert by["clipped gaussian"].bound_holds and by["clipped gaussian"].value > 6.4
    assert by["uniform"].bound_holds
    assert by["uniform"].value == pytest.approx(math.sqrt(3.0 * fit.variance), rel=1e-12)
    assert ch2_noise.simulable_fit().hold_time == pytest.approx(3e-3)
    assert set(ch2_noise.fitted_models()) == {"clipped gaussian", "uniform"}


def test_uniform_samples_have_the_stated_variance_and_bound():
    n = BandLimitedNoise(sample_time=1e-3, std=2.0, bound=15.0, seed=0, distribution="uniform")
    v = n.values(100_000)[:, 0]
    assert np.max(np.abs(v)) <= 2.0 * math.sqrt(3.0)
    # Var of the sample variance of a uniform: (9/5 - 1) sigma^4 / n; 4 standard errors.
    assert abs(v.var() - 4.0) <= 4.0 * math.sqrt(0.8 * 16.0 / v.size)
    with pytest.raises(ValueError, match="distribution must be one of"):
        BandLimitedNoise(sample_time=1e-3, std=1.0, bound=1.0, seed=0, distribution="laplace")


def test_the_gaussian_samples_are_unchanged():
    # The same generator calls and float operations as before the distribution option:
    # the same code path on the same machine gives the same bits.
    n = BandLimitedNoise(sample_time=0.01, std=3.0, bound=15.0, seed=4)
    rng = np.random.default_rng(4)
    expected = np.clip(3.0 * rng.standard_normal((500, 1)), -15.0, 15.0)
    assert np.array_equal(n.values(500), expected)


def test_entries_judge_the_fit_and_the_rows_under_it():
    rows = {e.key: e for e in ch2_noise.entries()}
    fit = rows["table2.3.noise.fit"]
    assert fit.status == "match" and "2.5 ms" in fit.reason
    for dist in ("clipped_gaussian", "uniform"):
        for table in ("2.2", "2.3"):
            for name in ("optimal", "smc", "osmc"):
                assert f"table{table}.{name}.mean.fitted_{dist}" in rows
    # The published OSMC is the LQR inside its layer under any noise: its I2 stays the
    # optimal control's, far from the printed 0.1539.
    osmc = rows["table2.3.osmc.mean.fitted_uniform"]
    assert osmc.ours == pytest.approx(rows["table2.3.optimal.mean.fitted_uniform"].ours, rel=1e-9)
