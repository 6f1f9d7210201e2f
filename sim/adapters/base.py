"""The adapter interface between a reduced model and its MJCF twin.

An adapter is built from a compiled ``MjModel``; it resolves every joint, actuator, body,
site and dof by name once (MuJoCo's own KeyError lists the valid names on a typo) and then
maps:

- ``state_from(qpos, qvel)`` / ``state(data)``: MuJoCo state -> the reduced state, a list of
  Python floats in the reduced model's order and units;
- ``set_state(data, x)``: the reduced state -> qpos/qvel (a right inverse of ``state``:
  ``state(set_state(x)) == x``, tested per adapter);
- ``apply(data, u, d)``: once per control period, the reduced control -> ``ctrl`` and the
  disturbance (reduced-model units) -> ``qfrc_applied`` (a generalised force);
  ``writer(data)`` returns the same map as a one-argument-pair function bound to ``data``
  (the backend's hot loop calls it; adapters override it with the views of ``data`` cached,
  since every ``data.ctrl`` attribute lookup builds a new numpy view, ~0.2 us, and held as
  memoryviews, whose item assignment costs half a numpy one);
- ``compiled()``: the same maps as kernels (:class:`AdapterKernel`; with the step forces
  where ``has_step_forces``), for the compiled loop, or None;
- ``before_step(data)``: only where ``has_step_forces`` is true, called before every
  physics step for forces that depend on the state within a control period (tire forces,
  aerodynamic drag not expressible as MuJoCo damping);
- ``reduced_plant(model)`` (a classmethod): the reduced model (an ``osmc`` plant) whose
  parameters the controller is designed with, read from the compiled model (masses,
  inertias, COM offsets, damping, gear, geometry): the one source of truth, never typed a
  second time.

Conventions are stated in each adapter's docstring (frames, signs, the free joint's
quaternion order w, x, y, z, its angular velocity in the body frame, its linear velocity in
the world frame).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numba import types as nt

from osmc.kernels import VEC, address, as_read, entry, kernel, no_forces, vector

__all__ = ["Adapter", "AdapterKernel"]


@dataclass(frozen=True)
class AdapterKernel:
    """An adapter's maps as the compiled loop runs them: ``read`` (``osmc.kernels.READ``:
    qpos, qvel -> x), ``write`` (``WRITE``: u, d -> ctrl, qfrc_applied) and, for an adapter
    with step forces, ``forces`` (``FORCES``: qpos, qvel, ctrl -> xfrc_applied before each
    physics step), all with parameters ``p``."""

    read: Any
    write: Any
    p: np.ndarray
    n_x: int  # the reduced state's, the inputs' and the disturbances' sizes
    n_u: int
    n_d: int
    forces: Any = no_forces

    @property
    def forces_address(self) -> np.ndarray:
        return np.array(address(self.forces), dtype=np.int64)

    @property
    def read_address(self) -> np.ndarray:
        return np.array(address(self.read), dtype=np.int64)

    @property
    def write_address(self) -> np.ndarray:
        return np.array(address(self.write), dtype=np.int64)


@kernel(nt.void(nt.int64[::1], VEC, nt.float64[:, ::1], nt.float64[:, ::1], nt.float64[:, ::1]))
def read_rows(read_at, p, qpos, qvel, x):
    """x[i] = read(qpos[i], qvel[i]) for every recorded row (the read kernel at read_at)."""
    read = as_read(read_at[0], read_at[1])
    for i in range(qpos.shape[0]):
        read(qpos[i], qvel[i], p, x[i])


class Adapter:
    stem: str = ""
    has_step_forces: bool = False

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> Any:
        """The reduced model (an ``osmc`` plant) with parameters read from ``model``."""
        raise NotImplementedError

    def state_from(self, qpos, qvel) -> list[float]:
        """The reduced state from one (qpos, qvel) pair: the read kernel's, for a compiled
        adapter."""
        kernels = self.compiled()
        if kernels is None:
            raise NotImplementedError
        qpos, qvel = vector(qpos), vector(qvel)
        if qpos.shape[0] != self.model.nq or qvel.shape[0] != self.model.nv:
            raise ValueError(
                f"qpos and qvel must have {self.model.nq} and {self.model.nv} values, got "
                f"{qpos.shape[0]} and {qvel.shape[0]}"
            )
        x = np.empty(kernels.n_x)
        entry(kernels.read)(qpos, qvel, kernels.p, x)
        return x.tolist()

    def state(self, data: mujoco.MjData) -> list[float]:
        return self.state_from(data.qpos, data.qvel)

    def states_from(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Reduced states of recorded rows (``qpos`` (N, nq), ``qvel`` (N, nv)) -> (N, n):
        the read kernel over the rows (:func:`read_rows`; the states the law was given,
        bit for bit), or ``state_from`` row by row for an adapter written in Python."""
        kernels = self.compiled()
        if kernels is None:
            return np.array([self.state_from(q, v) for q, v in zip(qpos, qvel, strict=True)])
        qpos = np.ascontiguousarray(qpos, dtype=float)
        qvel = np.ascontiguousarray(qvel, dtype=float)
        x = np.empty((qpos.shape[0], kernels.n_x))
        entry(read_rows)(kernels.read_address, kernels.p, qpos, qvel, x)
        return x

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        raise NotImplementedError

    def apply(self, data: mujoco.MjData, u: Sequence[float], d: Sequence[float]) -> None:
        if self.compiled() is None:
            raise NotImplementedError
        self.writer(data)(u, d)

    def writer(self, data: mujoco.MjData) -> Callable[[Sequence[float], Sequence[float]], None]:
        """``apply`` bound to ``data``: ``write(u, d)`` (the write kernel, for a compiled
        adapter)."""
        kernels = self.compiled()
        if kernels is None:
            return functools.partial(self.apply, data)
        write, p, ctrl, qfrc = entry(kernels.write), kernels.p, data.ctrl, data.qfrc_applied
        n_u, n_d = kernels.n_u, kernels.n_d

        def write_kernel(u: Sequence[float], d: Sequence[float]) -> None:
            u, d = vector(u), vector(d)
            if u.shape[0] != n_u or d.shape[0] != n_d:  # the kernel does not check bounds
                raise ValueError(
                    f"u and d must have {n_u} and {n_d} values, got {u.shape[0]}, {d.shape[0]}"
                )
            write(u, d, p, ctrl, qfrc)

        return write_kernel

    def compiled(self) -> AdapterKernel | None:
        """The kernels of ``state_from`` and ``writer``, or None (the backend's loop then
        calls them from Python)."""
        return None

    def before_step(self, data: mujoco.MjData) -> None:
        """State-dependent forces within a control period (only if ``has_step_forces``)."""
