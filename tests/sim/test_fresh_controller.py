"""A run's controller: a fresh copy of the law a Prepared builds once
(``Prepared.controller``, ``CompiledController.fresh``), which must run as the law built
anew from the design does, and apart from every other copy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.controllers.base import CompiledController
from sim.runner import prepare, run
from sim.scenarios import names


def _duration(p) -> float:
    dt = p.case.control_dt
    return math.ceil(0.2 / dt - 1e-9) * dt  # at least 0.2 s, whole control periods


def _bits(r) -> list[bytes]:
    return [a.tobytes() for a in (r.t, r.x, r.u, r.d, r.diagnostics)]


@pytest.mark.parametrize("name", names())
def test_runs_of_fresh_copies_are_runs_of_the_law_built_anew(name):
    p = prepare(name)
    assert p._prototype is not None  # every scenario's law is compiled and copies
    T = _duration(p)
    copies = [run(p, b, duration=T) for b in ("mujoco", "analytic", "mujoco", "analytic")]
    object.__setattr__(p, "_prototype", None)  # (cached_property: the next runs build anew)
    built = [run(p, b, duration=T) for b in ("mujoco", "analytic")]
    # The same operations on the same floats, on this machine: the same bits.
    assert _bits(copies[0]) == _bits(copies[2]) == _bits(built[0])
    assert _bits(copies[1]) == _bits(copies[3]) == _bits(built[1])


def _law(name: str) -> CompiledController:
    return prepare(name)._prototype


@pytest.mark.parametrize(
    "name",
    [
        "quadrotor/published",
        "lane-change/min-energy-osmc",
        "dubins-car/published",
        "quadrotor/nonnegative-thrust",
    ],
)
def test_a_composite_copy_owns_its_state_and_its_inner_laws_see_it(name):
    proto = _law(name)
    z0 = proto.compiled().z.copy()
    a, b = proto.fresh(), proto.fresh()
    za, zb = a.compiled().z, b.compiled().z
    assert not np.shares_memory(za, zb) and not np.shares_memory(za, proto.compiled().z)
    for attr in ("inner", "law", "thrust", "yaw"):
        inner = getattr(a, attr, None)
        if isinstance(inner, CompiledController) and inner.compiled().z.size:
            # the inner law's state is a view of the copy's, as in the law built anew
            assert np.shares_memory(inner.compiled().z, za), attr
            assert not np.shares_memory(inner.compiled().z, zb), attr
    x0 = prepare(name).case.x0
    a.reset(list(x0), 0.0)
    a(0.0, list(x0))
    assert not np.array_equal(za, z0)  # the run moved a's state ...
    np.testing.assert_array_equal(proto.compiled().z, z0)  # ... and no one else's
    np.testing.assert_array_equal(zb, z0)


def test_a_law_written_in_python_is_built_anew_for_each_run():
    from osmc.controllers.base import Controller, SaturatedControl

    class Python(Controller):
        input_names, diagnostic_names, control_dt = ("u",), (), None

        def __init__(self):
            self.calls = 0

        def reset(self, x0, t0=0.0):
            self.calls = 0

        def __call__(self, t, x):
            self.calls += 1
            return (0.0,), ()

    assert SaturatedControl(Python(), [-1.0], [1.0]).fresh() is None


def test_a_copy_owns_its_arrays_and_lists_and_refuses_a_list_of_objects():
    from osmc.controllers.state_feedback import LinearStateFeedback

    law = LinearStateFeedback([[1.0, 2.0]])
    law.notes = [1.0, 2.0]  # a list of plain values: copied
    copy = law.fresh()
    assert copy.notes == law.notes and copy.notes is not law.notes
    assert not np.shares_memory(copy._u, law._u)
    law.log = [[1.0]]  # a list of lists a run could change: no copy, built anew instead
    assert law.fresh() is None
