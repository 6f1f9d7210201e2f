"""The kernel decorator's runtime contract (osmc.kernels.kernel, ``runtime``)."""

import numpy as np
import pytest
from numba import errors

from osmc import simulate
from osmc.controllers.nonlinear_surface import pendulum_hjb_law
from osmc.kernels import MAP, entry, kernel
from osmc.systems.inverted_pendulum import pendulum_hold


def test_a_kernel_without_the_runtime_that_makes_an_array_fails_to_compile():
    @kernel(MAP)
    def makes_an_array(x, p, out):
        w = np.empty(x.shape[0])
        out[0] = w[0]

    with pytest.raises(errors.NumbaError, match=r"empty|NRT"):
        entry(makes_an_array)  # compiled when first used


def test_a_kernel_without_the_runtime_reads_views_of_its_callers_arrays():
    @kernel(MAP)
    def tail_sum(x, p, out):
        v = x[int(p[0]) :]  # a view: no reference count taken
        acc = 0.0
        for i in range(v.shape[0]):
            acc += v[i]
        out[0] = acc

    out = np.zeros(1)
    entry(tail_sum)(np.array([1.0, 2.0, 4.0, 8.0]), np.array([2.0]), out)
    assert out[0] == 12.0  # exact: small integers in binary floating point


def test_the_loops_and_what_they_call_every_period_run_without_the_runtime():
    # (the pendulum's analytic loop took 24 atomic count updates a period with it)
    for k in (simulate._periods, simulate.exact_hold, pendulum_hold, pendulum_hjb_law):
        assert k.targetoptions["_nrt"] is False, k.__name__
