"""Laws bound to their parts (``osmc.controllers.sliding_mode.bind``) against the generic law.

A bound law is ``sliding_mode_with`` its parts called by name; the generic ``sliding_mode``
calls the same parts by address. They promise the same operations, so the oracle is the
other form, bit for bit: u, the diagnostics and the law's state over a sequence of calls
from random states and times (a moving surface carries phi from call to call).
"""

from __future__ import annotations

import numpy as np
import pytest

from osmc.controllers.sliding_mode import sliding_mode
from osmc.kernels import entry
from sim.runner import prepare

SCENARIOS = {
    "inverted-pendulum/hjb": "pendulum_hjb_law",
    "inverted-pendulum/clf": "pendulum_clf_law",
    "inverted-pendulum/sdre": "pendulum_sdre_law",
    "double-integrator/smc": "static_sliding_mode",
    "double-integrator/osmc": "linear_sliding_mode",
    "double-integrator/osmc-on-surface": "linear_sliding_mode",
}


@pytest.mark.parametrize("name", SCENARIOS)
def test_a_bound_law_is_the_generic_law_bit_for_bit(name):
    controller = prepare(name).case.make_controller()
    law = controller.compiled()
    assert law.kernel.py_func.__name__ == SCENARIOS[name]  # the scenario runs the bound law
    rng = np.random.default_rng(5)
    x0 = rng.normal(size=len(controller.C)) * 0.3
    xs = rng.normal(size=(200, len(x0))) * 0.5
    runs = []
    for kernel_ in (law.kernel, sliding_mode):
        controller.reset(x0.tolist(), 0.0)
        z, u, g = law.z.copy(), np.zeros(1), np.zeros(5)
        rows = []
        run = entry(kernel_)
        for k, x in enumerate(xs):
            run(1e-3 * k, x, law.p, z, u, g, law.parts)
            rows.append(np.concatenate([u, g, z]))
        runs.append(np.array(rows))
    bound, generic = runs
    assert np.array_equal(bound.view(np.int64), generic.view(np.int64))
    assert np.ptp(bound[:, 0]) > 0.0  # the law did something
