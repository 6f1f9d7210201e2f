"""The controller interface shared by every law and both backends.

A controller is built from a frozen design result and never redesigns inside its law.
Both backends (``analytic`` here, ``mujoco`` in ``sim``) drive it the same way::

    controller.reset(x0, t0)
    for k in range(n):
        u, diag = controller(t_k, x_k)      # held on [t_k, t_k + control_dt)

Hot-path contract (the law runs once per control period on both backends):
- ``x`` arrives as a sequence of Python floats in the reduced model's state order;
- ``u`` and ``diag`` are returned as tuples of Python floats, ``u`` in the reduced model's
  input units, ``diag`` in the order of ``diagnostic_names`` (s, equivalent and switching
  parts, phi, internal states: whatever the law has);
- gains are converted to Python floats when the controller is built, so the law itself
  does plain float arithmetic. Design procedures and tests use numpy freely.

Internal states (phi of an optimal sliding surface, integrators, a rate-bounded thrust, the
previous sample of a discrete law) are attributes that ``reset`` sets from x0 and t0, and
that the call advances from the previous call's time to ``t``. A sampled-data law designed
for one period sets ``control_dt``; the backends refuse to run it at any other period.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence

__all__ = ["Controller", "ObservedStateController", "SaturatedControl", "check_period"]


class Controller(ABC):
    """Base class of every control law.

    Attributes:
        input_names: names of the returned controls (reduced-model units).
        diagnostic_names: names of the returned diagnostics.
        control_dt: the sampling period (s) the law was designed for, or ``None`` for a
            continuous-time law that may be sampled at any period the scenario chooses.
    """

    input_names: tuple[str, ...] = ("u",)
    diagnostic_names: tuple[str, ...] = ()
    control_dt: float | None = None

    @abstractmethod
    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        """Set every internal state from the initial state ``x0`` at time ``t0`` (s)."""

    @abstractmethod
    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Return ``(u, diagnostics)`` for state ``x`` at time ``t`` (s)."""


def check_period(controller: Controller, control_dt: float, *, rtol: float = 1e-12) -> None:
    """Refuse a control period that differs from the one a sampled-data law was designed for."""
    if not control_dt > 0.0:
        raise ValueError(f"control_dt must be > 0 s, got {control_dt!r}")
    designed = controller.control_dt
    if designed is not None and abs(control_dt - designed) > rtol * designed:
        raise ValueError(
            f"control_dt={control_dt!r} s does not match the period {designed!r} s that "
            f"{type(controller).__name__} was designed for"
        )


class ObservedStateController(Controller):
    """Run ``inner`` on ``measure(x)``: a law on a reduced state driving a larger plant.

    Args:
        inner: the controller (its inputs, diagnostics and control period are kept).
        measure: plant state -> the inner law's state, Python floats.
    """

    def __init__(
        self, inner: Controller, measure: Callable[[Sequence[float]], Sequence[float]]
    ) -> None:
        self.inner = inner
        self.measure = measure
        self.input_names = inner.input_names
        self.diagnostic_names = inner.diagnostic_names
        self.control_dt = inner.control_dt

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.inner.reset(list(self.measure(x0)), t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return self.inner(t, self.measure(x))


class SaturatedControl(Controller):
    """``inner`` behind actuators with a range: each input clipped to [lower_i, upper_i]
    (``-inf``/``inf`` where there is none) before any plant sees it, so that every backend
    is driven by the same saturated input. The commands before the clip are appended to
    the diagnostics as ``<input>_cmd``.
    """

    def __init__(self, inner: Controller, lower: Sequence[float], upper: Sequence[float]) -> None:
        lower, upper = [float(v) for v in lower], [float(v) for v in upper]
        n = len(inner.input_names)
        if (
            len(lower) != n
            or len(upper) != n
            or any(a > b for a, b in zip(lower, upper, strict=True))
        ):
            raise ValueError(
                f"SaturatedControl: need lower <= upper for each of the {n} inputs "
                f"{inner.input_names}, got lower={lower}, upper={upper}"
            )
        self.inner = inner
        self.lower, self.upper = lower, upper
        self.input_names = inner.input_names
        self.diagnostic_names = (*inner.diagnostic_names, *(f"{u}_cmd" for u in inner.input_names))
        self.control_dt = inner.control_dt

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.inner.reset(x0, t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        u, diag = self.inner(t, x)
        clipped = tuple(
            min(max(v, a), b) for v, a, b in zip(u, self.lower, self.upper, strict=True)
        )
        return clipped, (*diag, *u)
