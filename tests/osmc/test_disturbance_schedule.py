"""A state-independent disturbance's schedule equals its calls, bit for bit."""

from __future__ import annotations

import pytest

from osmc.disturbances import BandLimitedNoise, FunctionDisturbance, ZeroDisturbance


@pytest.mark.parametrize(
    ("sample_time", "control_dt", "t0"), [(0.01, 0.001, 0.0), (0.05, 0.05, 0.0), (0.1, 0.01, 0.3)]
)
def test_band_limited_noise_schedule_equals_its_calls(sample_time, control_dt, t0):
    times = [t0 + k * control_dt for k in range(5000)]  # 5 to 250 s: several RNG blocks
    calls = BandLimitedNoise(sample_time, std=0.4, bound=1.0, seed=11, n_channels=2, t0=t0)
    scheduled = BandLimitedNoise(sample_time, std=0.4, bound=1.0, seed=11, n_channels=2, t0=t0)
    assert scheduled.schedule(times) == [calls(t, ()) for t in times]


def test_schedule_after_calls_and_calls_after_schedule_agree():
    a = BandLimitedNoise(0.01, std=1.0, bound=2.0, seed=3)
    b = BandLimitedNoise(0.01, std=1.0, bound=2.0, seed=3)
    first = [a(k * 0.001, ()) for k in range(100)]  # a small block first
    assert b.schedule([k * 0.001 for k in range(30000)])[:100] == first
    assert [a(k * 0.001, ()) for k in range(30000)] == b.schedule([k * 0.001 for k in range(30000)])


def test_zero_schedule_and_state_dependent_refusal():
    assert ZeroDisturbance(n_channels=3).schedule([0.0, 0.1]) == [(0.0, 0.0, 0.0)] * 2
    f = FunctionDisturbance(lambda t, x: (x[0],), name="feedback")
    with pytest.raises(TypeError, match="depends on the state"):
        f.schedule([0.0])
    with pytest.raises(ValueError, match="before the noise's start"):
        BandLimitedNoise(0.01, std=1.0, bound=1.0, seed=0, t0=1.0).schedule([0.5])
