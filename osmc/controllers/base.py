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

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from osmc.kernels import (
    LAW,
    MAP,
    address,
    as_law,
    as_map,
    data_address,
    entry,
    kernel,
    signature_of,
    vector,
)

__all__ = [
    "CompiledController",
    "Controller",
    "LawKernel",
    "ObservedStateController",
    "SaturatedControl",
    "check_period",
]


@dataclass(frozen=True)
class LawKernel:
    """A law as the compiled loops run it: its kernel (signature ``osmc.kernels.LAW``), the
    vectors it reads (``p``) and advances (``z``, the law object's own state: a loop leaves
    the object where as many calls would), and the addresses of its parts."""

    kernel: Any
    p: np.ndarray
    z: np.ndarray
    parts: np.ndarray

    @property
    def address(self) -> np.ndarray:
        """The kernel's (C, jit) addresses (``osmc.kernels.address``) as an int64 vector."""
        return np.array(address(self.kernel), dtype=np.int64)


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

    def compiled(self) -> LawKernel | None:
        """The law's kernel for the compiled loops, or ``None`` for a law written in Python
        (the backends then call it once per control period from an interpreted loop)."""
        return None


class CompiledController(Controller):
    """A law whose arithmetic is one kernel (:mod:`osmc.kernels`, signature ``LAW``).

    A subclass builds its parameter vector ``p`` and state vector ``z`` and calls
    :meth:`_use`; ``reset`` writes ``z``. ``__call__`` runs the kernel once (about 1 us
    from Python); the backends run it inside their compiled loops."""

    _n_x: int | None = None  # the state length the kernel reads, where the law knows it

    def _use(
        self,
        law: Any,
        p: np.ndarray,
        z: np.ndarray,
        parts: Sequence[int] = (),
        *,
        n_x: int | None = None,
    ) -> None:
        self._n_x = n_x
        self._kernel = LawKernel(law, p, z, np.array(parts, dtype=np.int64))
        self._entry = entry(law)
        self._u = np.zeros(len(self.input_names))
        self._g = np.zeros(len(self.diagnostic_names))

    def compiled(self) -> LawKernel:
        return self._kernel

    def fresh(self) -> CompiledController | None:
        """A copy of this law for another run, or None where the law runs from Python or
        holds a law written in Python (whose state this cannot know). The copy shares what
        no run writes (the parameters ``p``, the parts, the kernels, a design, a helper)
        and has its own state vector ``z``, arrays, lists, dicts and sets, the views into
        ``z`` of the laws it holds (:meth:`_share`) pointed at its copy: what building the
        law again from the same arguments makes, without the build's checks and packing
        (0.1-0.6 ms). A compiled law keeps every state of a run in ``z`` (``reset`` writes
        it, the kernel advances it), so two copies run apart; a subclass that keeps state
        of a run in another object must override this."""
        if self.compiled() is None:
            return None
        try:
            return _fresh(self, {}, {})
        except _NotFresh:
            return None

    def _share(self, z: np.ndarray) -> None:
        """Keep the law's state in ``z`` (a view into a composite law's state vector, so
        that the composite's kernel advances it): the current values are copied there."""
        z[:] = self._kernel.z
        self._kernel = dataclasses.replace(self._kernel, z=z)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        k, u, g = self._kernel, self._u, self._g
        x = vector(x)
        if self._n_x is not None and x.shape[0] != self._n_x:  # the kernel does not check
            raise ValueError(f"x must have {self._n_x} values, got {x.shape[0]}")
        self._entry(float(t), x, k.p, k.z, u, g, k.parts)
        return tuple(u.tolist()), tuple(g.tolist())


class _NotFresh(Exception):
    """A law that :meth:`CompiledController.fresh` cannot copy."""


def _fresh(law: CompiledController, done: dict, roots: dict) -> CompiledController:
    """:meth:`CompiledController.fresh` of ``law`` and of each law it holds, once each
    (``done``), every array copied once (``roots``: by the array it is a view of)."""
    if id(law) in done:
        return done[id(law)]
    new = done[id(law)] = object.__new__(type(law))  # copy.copy, without its protocol
    new.__dict__.update(law.__dict__)
    for name, value in law.__dict__.items():
        if isinstance(value, _IMMUTABLE):
            continue
        if isinstance(value, np.ndarray):
            setattr(new, name, _state_copy(value, roots))
        elif isinstance(value, LawKernel):
            if value.z.size:
                z = _state_copy(value.z, roots)
                setattr(new, name, LawKernel(value.kernel, value.p, z, value.parts))
        elif isinstance(value, Controller):
            if not isinstance(value, CompiledController) or value.compiled() is None:
                raise _NotFresh(name)
            setattr(new, name, _fresh(value, done, roots))
        elif isinstance(value, list | dict | set):
            items = value.values() if isinstance(value, dict) else value
            if not all(isinstance(v, _IMMUTABLE) for v in items):
                raise _NotFresh(name)  # a container of objects a run might change
            setattr(new, name, value.copy())
    return new


# A law's attributes that no run can change; any other object (a part, a design, a
# helper) is shared by the copies, as a law's parts are: read, never written, by a run.
_IMMUTABLE = (float, int, str, tuple, frozenset, type(None))


def _state_copy(z: np.ndarray, roots: dict) -> np.ndarray:
    """The view of the copy of ``z``'s base (made once, in ``roots``) where ``z`` lies: a
    float64 vector (a law's state, or a view of another law's); any other array, a copy."""
    if z.dtype != np.float64 or z.ndim != 1 or not z.flags.c_contiguous:
        return z.copy()
    root = z
    while isinstance(root.base, np.ndarray):
        root = root.base
    if id(root) not in roots:
        roots[id(root)] = (root, root.copy())  # (the root kept: its id stays its own)
    original, copied = roots[id(root)]
    offset = (data_address(z) - data_address(original.reshape(-1))) // z.itemsize
    return copied.reshape(-1)[offset : offset + z.size]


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


@kernel(LAW)
def _observed(t, x, p, z, u, g, parts):
    """The inner law (parts[2:4], its parts parts[4:], its parameters p[o:]) on y =
    measure(x) (the MAP at parts[:2], its parameters p[2:o]), y kept in z[:m] and the
    inner law's state in z[m:]; p = (m, o, ...)."""
    m, o = int(p[0]), int(p[1])
    measure = as_map(parts[0], parts[1])
    inner = as_law(parts[2], parts[3])
    y = z[:m]
    measure(x, p[2:o], y)
    inner(t, y, p[o:], z[m:], u, g, parts[4:])


class ObservedStateController(CompiledController):
    """Run ``inner`` on ``measure(x)``: a law on a reduced state driving a larger plant.

    Args:
        inner: the controller (its inputs, diagnostics and control period are kept).
        measure: plant state -> the inner law's state: a Python callable returning floats,
            or a compiled map, an object with ``kernel`` (signature ``osmc.kernels.MAP``),
            its parameters ``p`` and the number of values it writes ``size`` (e.g. an
            ``osmc.kernels.Terms``).

    Compiled (kernel ``_observed``) when ``inner`` is and ``measure`` is a compiled map;
    the inner law's state then lives in this law's ``z`` (the inner law's vector is a view
    of it). Otherwise the law runs from Python, as ``inner(t, measure(x))``.
    """

    def __init__(
        self, inner: Controller, measure: Callable[[Sequence[float]], Sequence[float]]
    ) -> None:
        self.inner = inner
        self.measure = measure
        self.input_names = inner.input_names
        self.diagnostic_names = inner.diagnostic_names
        self.control_dt = inner.control_dt
        kernel_ = getattr(measure, "kernel", None)
        self._map = kernel_ if signature_of(kernel_) == MAP else None  # a compiled map
        self._map_p = vector(measure.p) if self._map is not None else vector([])
        self._size = int(measure.size) if self._map is not None else 0
        inside = inner.compiled()
        if self._map is None or inside is None:
            self._kernel = None
            return
        m, map_p = self._size, self._map_p
        z = vector([*np.zeros(m), *inside.z])
        self._use(
            _observed,
            vector([m, 2 + len(map_p), *map_p, *inside.p]),
            z,
            [*address(self._map), *inside.address, *inside.parts],
        )
        inner._share(z[m:])

    def compiled(self) -> LawKernel | None:
        return self._kernel

    def _measured(self, x: Sequence[float]) -> Sequence[float]:
        if self._map is None:
            return self.measure(x)
        y = np.empty(self._size)
        entry(self._map)(vector(x), self._map_p, y)
        return y.tolist()

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.inner.reset(list(self._measured(x0)), t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if self._kernel is not None:
            return super().__call__(t, x)
        return self.inner(t, self._measured(x))


@kernel(LAW)
def _saturated(t, x, p, z, u, g, parts):
    """The inner law (parts[:2], its parameters p[2 + 2 n_u:], its parts parts[2:]); then
    its commands kept in g[n_g:] and u clipped to [p[2:2 + n_u], p[2 + n_u:2 + 2 n_u]]."""
    n_u, n_g = int(p[0]), int(p[1])
    inner = as_law(parts[0], parts[1])
    inner(t, x, p[2 + 2 * n_u :], z, u, g[:n_g], parts[2:])
    for i in range(n_u):
        g[n_g + i] = u[i]
        lower, upper = p[2 + i], p[2 + n_u + i]
        v = lower if lower > u[i] else u[i]  # max(u, lower), as Python's max orders it
        u[i] = upper if upper < v else v  # min(v, upper)


class SaturatedControl(CompiledController):
    """``inner`` behind actuators with a range: each input clipped to [lower_i, upper_i]
    (``-inf``/``inf`` where there is none) before any plant sees it, so that every backend
    is driven by the same saturated input. The commands before the clip are appended to
    the diagnostics as ``<input>_cmd``. Compiled when ``inner`` is; a law written in Python
    is clipped by the same kernel, called from Python.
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
        inside = inner.compiled()
        head = [n, len(inner.diagnostic_names), *lower, *upper]
        if inside is None:  # a Python law: the kernel runs on its output (a pass-through law)
            inside = _PASS
            self._python = inner
        else:
            self._python = None
        self._use(
            _saturated,
            vector([*head, *inside.p]),
            inside.z,
            [*inside.address, *inside.parts],
        )

    def compiled(self) -> LawKernel | None:
        return None if self._python is not None else self._kernel

    def reset(self, x0: Sequence[float], t0: float = 0.0) -> None:
        self.inner.reset(x0, t0)

    def __call__(self, t: float, x: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        if self._python is None:
            return super().__call__(t, x)
        u, diag = self._python(t, x)
        # The pass-through law reads the command and the diagnostics from z.
        z = vector([*u, *diag])
        k, out_u, out_g = self._kernel, self._u, self._g
        self._entry(float(t), z, k.p, z, out_u, out_g, k.parts)
        return tuple(out_u.tolist()), tuple(out_g.tolist())


@kernel(LAW)
def _pass(t, x, p, z, u, g, parts):
    """u and g read from x = (u, g): a law written in Python, clipped by ``_saturated``."""
    n_u = u.shape[0]
    for i in range(n_u):
        u[i] = x[i]
    for i in range(g.shape[0]):
        g[i] = x[n_u + i]


_PASS = LawKernel(_pass, vector([]), vector([]), np.zeros(0, dtype=np.int64))
