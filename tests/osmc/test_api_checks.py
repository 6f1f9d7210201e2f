"""The Python API refuses bad arguments when it is called, not steps later: a ValueError
naming the parameter and the value for a bad value (NaN, inf, empty, out of range), a
TypeError naming it for something that is not a number at all. Each row of the tables was
accepted (or failed with another exception, without the parameter's name) before."""

from __future__ import annotations

import math

import numpy as np
import pytest

from osmc.controllers.discrete_sliding_mode import ReachingLawDiscreteSMC, SwitchedGainDiscreteSMC
from osmc.controllers.rate_bounded_pid import RateBoundedPid, rate_bounded_pid_design
from osmc.controllers.sliding_mode import LinearForm, SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.design import checks
from osmc.simulate import simulate
from osmc.systems.double_integrator import DoubleIntegrator

NAN, INF = math.nan, math.inf

# The conventional SMC of eq. 2.55: C = [2, 1], M = 15 on the double integrator (C A x = 2 x2).
SMC = dict(C=(2.0, 1.0), CB=1.0, drift=LinearForm((0.0, 2.0)), M=15.0, epsilon=0.1)
# The double integrator sampled at T = 0.05 s (ZOH): F = [[1, T], [0, 1]], G = [T^2/2, T].
SAMPLED = dict(F=[[1.0, 0.05], [0.0, 1.0]], G=[0.00125, 0.05], C=[2.0, 1.0], r=0.5, T=0.05)
PID = dict(kp=1.0, ki=0.1, kd=1.0, rate_bound=1.0, k0=1.0, k1=1.0, epsilon=1.0)


def _smc(**change):
    return SlidingModeControl(**{**SMC, **change})


def _reaching(**change):
    return ReachingLawDiscreteSMC(**{**SAMPLED, "epsilon": 1.0, **change})


def _switched(**change):
    return SwitchedGainDiscreteSMC(**{**SAMPLED, "M": 1.0, **change})


def _simulate(**change):
    options = {"duration": 0.1, "control_dt": 0.01, **change}
    return simulate(DoubleIntegrator(), LinearStateFeedback([[1.0, 2.0]]), [1.0, 0.0], **options)


CASES = [
    # LinearStateFeedback: K finite, non-empty, numbers
    ("K nan", lambda: LinearStateFeedback([[NAN, 1.0]]), ValueError, r"K must be finite"),
    ("K []", lambda: LinearStateFeedback([]), ValueError, r"K must not be empty"),
    ("K [[]]", lambda: LinearStateFeedback([[]]), ValueError, r"K must not be empty"),
    ("K text", lambda: LinearStateFeedback("12"), TypeError, r"K must be a matrix of real"),
    ("K None", lambda: LinearStateFeedback(None), TypeError, r"K must be a matrix of real"),
    ("K 3-D", lambda: LinearStateFeedback([[[1.0]]]), ValueError, r"K must be a matrix"),
    # SlidingModeControl.__init__
    ("M inf", lambda: _smc(M=INF), ValueError, r"M must be > 0 and finite, got inf"),
    ("M text", lambda: _smc(M="15"), TypeError, r"M must be a real number, got str '15'"),
    ("M bool", lambda: _smc(M=True), TypeError, r"M must be a real number, got bool"),
    ("CB nan", lambda: _smc(CB=NAN), ValueError, r"CB must be a finite number, got nan"),
    ("CB inf", lambda: _smc(CB=INF), ValueError, r"CB must be a finite number, got inf"),
    ("CB text", lambda: _smc(CB="1"), TypeError, r"CB must be a real number"),
    ("C nan", lambda: _smc(C=(NAN, 1.0)), ValueError, r"C must be finite, got \[nan, 1.0\]"),
    ("C empty", lambda: _smc(C=()), ValueError, r"C must be a non-empty vector"),
    ("epsilon inf", lambda: _smc(epsilon=INF), ValueError, r"epsilon must be >= 0 and finite"),
    ("linear_gain inf", lambda: _smc(linear_gain=INF), ValueError, r"linear_gain must be >= 0"),
    ("drift None", lambda: _smc(drift=None), TypeError, r"drift must be a compiled part"),
    ("rate 3", lambda: _smc(surface_rate=3.0), TypeError, r"surface_rate must be a compiled part"),
    # the discrete laws of Chapter 4
    ("F nan", lambda: _reaching(F=[[NAN, 0.0], [0.0, 1.0]]), ValueError, r"F must be finite"),
    ("F not square", lambda: _reaching(F=[[1.0, 0.05]]), ValueError, r"F must be square"),
    ("F empty", lambda: _reaching(F=[]), ValueError, r"F must not be empty"),
    ("epsilon_T inf", lambda: _reaching(epsilon=INF), ValueError, r"epsilon must be > 0 and fin"),
    ("r text", lambda: _reaching(r="0.5"), TypeError, r"r must be a real number"),
    ("T inf", lambda: _reaching(T=INF), ValueError, r"T \(sampling period\) must be > 0"),
    ("M_k inf", lambda: _switched(M=INF), ValueError, r"M must be > 0 and finite, got inf"),
    ("q inf", lambda: _switched(q=INF), ValueError, r"q must be >= 0 and finite, got inf"),
    ("q nan", lambda: _switched(q=NAN), ValueError, r"q must be >= 0 and finite, got nan"),
    # the rate-bounded PID of eqs 5.24-5.25
    (
        "reference nan",
        lambda: rate_bounded_pid_design(**PID, reference=NAN),
        ValueError,
        r"reference must be a finite number, got nan",
    ),
    (
        "feedforward inf",
        lambda: rate_bounded_pid_design(**PID, feedforward=INF),
        ValueError,
        r"feedforward must be a finite number, got inf",
    ),
    (
        "output_index 0.5",
        lambda: RateBoundedPid(
            rate_bounded_pid_design(**PID), output_index=0.5, rate_index=1, n_states=2
        ),
        TypeError,
        r"output_index must be an int, got float 0.5",
    ),
    # osmc.simulate.simulate: the argument checks at its top
    ("divergence_bound nan", lambda: _simulate(divergence_bound=NAN), ValueError, r"divergence_b"),
    ("divergence_bound 0", lambda: _simulate(divergence_bound=0.0), ValueError, r"divergence_b"),
    ("duration inf", lambda: _simulate(duration=INF), ValueError, r"duration must be > 0 and fin"),
    ("duration nan", lambda: _simulate(duration=NAN), ValueError, r"duration must be > 0 and fin"),
    ("duration text", lambda: _simulate(duration="1"), TypeError, r"duration must be a real num"),
    ("control_dt text", lambda: _simulate(control_dt="0.01"), TypeError, r"control_dt must be a"),
    (
        "integration_dt 0",
        lambda: _simulate(method="rk4", integration_dt=0.0),
        ValueError,
        r"integration_dt must be > 0 and finite, got 0.0",
    ),
    (
        "integration_dt nan",
        lambda: _simulate(method="rk4", integration_dt=NAN),
        ValueError,
        r"integration_dt must be > 0 and finite, got nan",
    ),
    ("t0 nan", lambda: _simulate(t0=NAN), ValueError, r"t0 must be a finite number"),
    ("rtol 0", lambda: _simulate(method="scipy", rtol=0.0), ValueError, r"rtol must be > 0"),
]


@pytest.mark.parametrize(
    ("fn", "error", "match"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_argument_raises_naming_it(fn, error, match):
    with pytest.raises(error, match=match):
        fn()


def test_the_good_arguments_of_the_tables_are_accepted():
    # The same constructors with the tables' base arguments build, and the law returns the
    # closed form: eq. 2.55 at x = (1, 0): s = 2, u = -2 x2 - 15 sat(s / 0.1) = -15.
    assert _smc()(0.0, (1.0, 0.0))[0] == (-15.0,)
    assert LinearStateFeedback([1.0, 2.0])(0.0, (1.0, 1.0))[0] == (-3.0,)
    _reaching(), _switched(), rate_bounded_pid_design(**PID)
    # divergence_bound = inf means no bound; a run of 10 periods completes.
    assert _simulate(divergence_bound=INF).status.value == "completed"


def test_scalar_checks_name_the_parameter():
    assert checks.check_positive("h", np.float64(0.5)) == 0.5
    assert checks.check_non_negative("q", 0) == 0.0
    assert checks.check_finite("x", np.array(-2.0)) == -2.0  # a 0-d array is a number
    with pytest.raises(TypeError, match=r"h must be a real number, got NoneType None"):
        checks.check_positive("h", None)
    with pytest.raises(ValueError, match=r"q must be >= 0 and finite, got -0.0001"):
        checks.check_non_negative("q", -1e-4)
    with pytest.raises(ValueError, match=r"v must have 3 entries, got 2"):
        checks.as_vector("v", [1.0, 2.0], 3)
