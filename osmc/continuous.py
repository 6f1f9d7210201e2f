"""Continuous-time evaluation of the Chapter 2-3 laws: no hold, the law at every RK4 stage.

The dissertation's Chapter 2-3 laws are continuous-time; :func:`osmc.simulate.simulate`
realises them sampled (u computed at t_k and held for ``control_dt``, the surface's phi
advanced by forward Euler). :func:`simulate_continuous` evaluates the same law object
without a hold, as the text does: the plant and the law form one autonomous system, state
``(x, phi)`` with phi' = v(t, x, phi), integrated by :func:`osmc.simulate.simulate`'s RK4
with the law evaluated at every stage. ``record_dt`` only sets the recording grid (and
must divide the disturbance's hold time, so that the held noise changes on grid points);
``integration_dt`` is the RK4 step, whose error is O(h^4) away from the kinks of sat.

The returned rollout has the plant's states plus ``phi``, no inputs, the disturbance, and
the law's diagnostics (``u`` first) evaluated from the state at each recorded time (the
control the plant receives at that instant, not a held value). Supported laws:
:class:`~osmc.controllers.sliding_mode.SlidingModeControl` (static or moving surface, sign
or boundary layer) and :class:`~osmc.controllers.state_feedback.LinearStateFeedback`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from osmc.controllers.base import Controller
from osmc.controllers.sliding_mode import SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.disturbances import Disturbance
from osmc.rollout import Rollout
from osmc.simulate import simulate
from osmc.systems.base import ContinuousPlant

__all__ = [
    "ContinuousClosedLoop",
    "convergence_order",
    "simulate_continuous",
    "trajectory_difference",
]

# (t, x, phi) -> (u, phi', diagnostics)
Law = Callable[[float, Sequence[float], float], tuple[float, float, tuple[float, ...]]]


def _sliding_law(ctl: SlidingModeControl) -> tuple[Law, tuple[str, ...]]:
    """The law of 2.18 / 3.5 as a function of (t, x, phi): ``ctl``'s kernel with its phi
    set to ``phi`` and no hold to advance it over (the sampled state is not used)."""
    z = ctl.compiled().z

    def law(t: float, x: Sequence[float], phi: float):
        z[0], z[1], z[2] = phi, t, 0.0  # phi + (t - t) * 0 = phi
        (u,), (s, phi_, v, u_eq, u_sw) = ctl(t, x)
        return u, v, (u, s, phi_, v, u_eq, u_sw)

    return law, ("u", "s", "phi", "phi_dot", "u_eq", "u_sw")


def _feedback_law(ctl: LinearStateFeedback) -> tuple[Law, tuple[str, ...]]:
    if len(ctl.input_names) != 1:
        raise ValueError("simulate_continuous supports single-input state feedback only")

    def law(t: float, x: Sequence[float], phi: float):
        (u,), _ = ctl(t, x)
        return u, 0.0, (u,)

    return law, ("u",)


def _law(ctl: Controller) -> tuple[Law, tuple[str, ...]]:
    if isinstance(ctl, SlidingModeControl):
        return _sliding_law(ctl)
    if isinstance(ctl, LinearStateFeedback):
        return _feedback_law(ctl)
    raise TypeError(
        f"simulate_continuous supports SlidingModeControl and LinearStateFeedback, got "
        f"{type(ctl).__name__}"
    )


def _plant_rates(plant: ContinuousPlant):
    """x' of ``plant`` from sequences of floats: its ``rates`` (its kernel's, where it has
    one), or its ``f``."""
    if type(plant).rates is not ContinuousPlant.rates or plant.compiled_rates() is not None:
        return plant.rates
    return lambda t, x, u, d: plant.f(t, np.asarray(x), np.asarray(u), np.asarray(d)).tolist()


class ContinuousClosedLoop(ContinuousPlant):
    """``plant`` under ``law`` as one autonomous plant: state (x, phi), no inputs.

    phi follows phi' = v(t, x, phi) (0 for a static surface or state feedback); the law's
    control enters the plant at every evaluation of the rates."""

    def __init__(self, plant: ContinuousPlant, law: Controller) -> None:
        self.plant = plant
        self._law, self.law_names = _law(law)
        self._rates = _plant_rates(plant)
        self.state_names = (*plant.state_names, "phi")
        self.input_names = ()
        self.disturbance_names = tuple(plant.disturbance_names)

    def rates(self, t: float, x: Sequence[float], u: Sequence[float], d: Sequence[float]):
        xs = x[:-1]
        control, v, _ = self._law(t, xs, x[-1])
        return (*self._rates(t, xs, (control,), d), v)

    def law_at(self, t: float, x: Sequence[float]) -> tuple[float, ...]:
        """The law's diagnostics (``u`` first) at the augmented state ``x``."""
        return self._law(t, x[:-1], x[-1])[2]

    def domain_violation(self, x: Sequence[float]) -> str | None:
        return self.plant.domain_violation(x[:-1])


class _Probe(Controller):
    """Records the law's diagnostics at each recorded time; drives nothing."""

    input_names = ()

    def __init__(self, loop: ContinuousClosedLoop) -> None:
        self.loop = loop
        self.diagnostic_names = loop.law_names

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        del x0, t0  # stateless: the law's phi is a state of the loop

    def __call__(self, t: float, x: Sequence[float]):
        return (), self.loop.law_at(t, x)


def simulate_continuous(
    plant: ContinuousPlant,
    law: Controller,
    x0: Sequence[float],
    *,
    duration: float,
    record_dt: float,
    integration_dt: float,
    disturbance: Disturbance | None = None,
    metadata: dict | None = None,
) -> Rollout:
    """``law`` on ``plant`` from ``x0`` evaluated continuously (module docstring).

    phi(0) is what ``law.reset(x0)`` sets (-C x0 for a moving surface: s(0) = 0). The
    rollout's method metadata is ``rk4`` with ``integration_dt``; ``continuous`` is True.
    """
    law.reset(list(map(float, x0)), 0.0)
    phi0 = float(getattr(law, "phi", 0.0))
    loop = ContinuousClosedLoop(plant, law)
    return simulate(
        loop,
        _Probe(loop),
        [*map(float, x0), phi0],
        duration=duration,
        control_dt=record_dt,
        disturbance=disturbance,
        method="rk4",
        integration_dt=integration_dt,
        metadata={"continuous": True, **(metadata or {})},
    )


def trajectory_difference(hold: Rollout, continuous: Rollout) -> tuple[float, int, float]:
    """(max |x_hold - x_cont| over ``hold``'s states, its state index, its time) at the
    samples the two rollouts share (one's period a whole multiple of the other's); the
    continuous rollout's extra state phi is not compared."""
    n = hold.x.shape[1]
    dh, dc = hold.t[1] - hold.t[0], continuous.t[1] - continuous.t[0]
    fine, coarse = sorted((dh, dc))
    step = round(coarse / fine)
    if abs(step * fine - coarse) > 1e-9 * coarse:
        raise ValueError(f"periods {dh!r} s and {dc!r} s are not whole multiples of each other")
    if dh >= dc:
        xh, xc, t = hold.x, continuous.x[::step, :n], hold.t
    else:
        xh, xc, t = hold.x[::step], continuous.x[:, :n], continuous.t
    m = min(len(xh), len(xc))
    diff = np.abs(xh[:m] - xc[:m])
    k, j = np.unravel_index(int(np.argmax(diff)), diff.shape)
    return float(diff[k, j]), int(j), float(t[k])


def convergence_order(differences: dict[float, float]) -> float:
    """The least-squares slope of log(difference) against log(period), from
    ``{period: difference}``."""
    logs = np.log(np.array(list(differences.items()), dtype=float))
    return float(np.polyfit(logs[:, 0], logs[:, 1], 1)[0])
