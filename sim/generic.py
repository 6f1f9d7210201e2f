"""Any MJCF with hinge/slide joints and motor actuators as a Scenario, with no scenario module.

:func:`scenario_for` linearises the model about a rest state (:mod:`sim.linearise`) and
builds a :class:`~sim.scenario.Scenario` whose

- **adapter** is a :class:`GenericAdapter` subclass bound to the file: the reduced state is
  ``x = (qpos - qpos_eq, qvel)`` in joint order (the names of :mod:`sim.linearise`: each
  joint's name, then ``<joint>_dot``), the input is ``ctrl`` in actuator order (the
  actuator's own units, N or N m per unit of gear), and there are no disturbance channels;
- **reduced plant** is the linearisation, a :class:`LinearisedPlant` (x' = A x + B u, E with
  no columns), so that the analytic backend runs the same law on the linear model by the
  exact zero-order-hold method: the comparison of the two backends *is* the check of the
  linearisation along the run;
- **controller** is one of :data:`CONTROLLERS`, designed on (A, B); ``lqr`` and
  ``osmc-lqr`` with the weights ``Q = q I`` and ``R = r I`` (parameters ``Q`` and ``R``,
  default 1):

  - ``lqr``: u = -K x, K from :func:`osmc.design.lqr.lqr` (scipy's
    ``solve_continuous_are``);
  - ``smc`` (single input): the conventional sliding-mode law
    u = -(CB)^-1 (C A x + M sat(s / epsilon)) on s = C x, C the optimal sliding surface of
    :func:`sliding_surface` scaled to CB = 1 (so the switching gain M is in the actuator's
    ctrl units and |u_sw| <= M);
  - ``osmc-lqr`` (single input): the optimal sliding-mode control of eqs 2.15-2.26
    (:func:`osmc.design.osmc_lqr.osmc_lqr`) on the same C, phi(0) = -C x(0); inside the
    boundary layer it applies u = -K_lqr x identically, whatever C (that module's
    docstring): C only shapes the law where the run leaves the layer.

  Each law's u is clipped to the actuators' ctrlrange (:class:`~osmc.controllers.base.
  SaturatedControl`, where the model limits them) before either backend sees it, so the
  linear model is driven by the input MuJoCo applies; the command before the clip is the
  diagnostic ``<actuator>_cmd``.

  The sliding surface (a decision). A surface is designed by its sliding motion: on s = 0
  the state moves by x' = (I - B (CB)^-1 C) A x, whose eigenvalues are a zero (along s)
  and the n - 1 sliding poles, and these are what the surface has to prescribe. The
  surface is the optimal one of Utkin and Young (1978; Edwards and Spurgeon, *Sliding Mode
  Control: Theory and Applications*, 1998, ch. 4): in the regular form z = T x = [z1; z2],
  T orthogonal with T B = [0; b2], z2 is the input of z1' = A11 z1 + A12 z2, and
  z2 = -K z1 is the LQR law of that reduced problem for the cost of x' Q x written in z
  (T Q T': state weight Q11, cross weight Q12, input weight Q22); s = (z2 + K z1) / b2,
  sliding poles eig(A11 - A12 K). With Q = q I the surface depends on neither q (a scale
  of the cost) nor R (u does not enter the sliding motion), so ``smc`` has no ``Q``, ``R``
  parameters: its surface is computed with Q = I. The earlier choice, C proportional to
  B^T P (P the LQR Riccati solution, the direction of the LQR's own u = -R^-1 B^T P x),
  is not a surface with prescribed sliding poles: s = B^T P x = 0 is where the LQR asks
  for no control, and V = x' P x only shows the motion on it stable (V' = -x' Q x there),
  at no stated rate. Its sliding poles are what (A, B, P) happen to give: -5.32,
  -0.55 +- 0.54j 1/s on the cart-pole, but -5.73, -2.24, -0.013 1/s on the acrobot, whose
  linear run was still at |x| = 1.9 after 5 s. The optimal surface's sliding poles: -1,
  -2.50 +- 1.69j 1/s (cart-pole), -1, -2.25 +- 0.09j 1/s (acrobot).

  Defaults of the sliding-mode parameters (decisions, not published data): M = half the
  half-width of the first actuator's ctrlrange (1 where it has none): the switching term
  may take half the actuator's authority (|u_sw| <= M), the other half is left to the
  equivalent control. M must exceed what the linear design leaves out, the residual of the
  linearisation along the surface, C (f(x, u) - A x - B u): from the acrobot's ``offset``
  keyframe (0.1 rad on the shoulder) it reaches 6.7 N m (smc) and 5.8 N m (osmc-lqr) as the
  elbow swings to 1.7-1.9 rad, so a tenth of the authority (M = 5 N m, the earlier rule)
  lost the boundary layer on MuJoCo and the arm fell, where M = 25 N m holds it with peak
  |u| 28 N m (smc) and 36 N m (osmc-lqr) inside +-50 N m; the cart-pole balances at either.
  epsilon = 0.05 (units of s = C x, i.e. ctrl units times s): the boundary layer's closed
  loop s' = -(M / epsilon) s then has the rate 10 x the half-width per second, e.g. 100 1/s
  on the cart-pole's +-10 N, 500 1/s on the acrobot's +-50 N m, inside 1 / control_dt.

- **parameters**: ``x0.<state>`` (default: the qpos of a keyframe named ``offset``, minus
  the rest qpos, with its qvel, where the model has one and it is not the rest state; else
  0.1 on the first hinge's angle, rad, or on the first joint's displacement, m, where there
  is no hinge; zero elsewhere), ``duration`` (10 s), ``control_dt`` (the model's timestep),
  ``Q`` and ``R`` for ``lqr`` and ``osmc-lqr``, ``M`` and ``epsilon`` for the sliding-mode
  laws.

Refusals are one-line ValueErrors: what :func:`sim.linearise.linearise` refuses (ball and
free joints, non-motor actuators, an unknown keyframe: the valid ones listed), a rest state
that is not an equilibrium, an uncontrollable linearisation (its modes named by
:func:`sim.linearise.controllability`), more than one input for ``smc``/``osmc-lqr``, an
unknown controller.

:func:`register_mjcf` builds the scenario and registers it (replacing one of the same name)
so that the CLI, logs and replay in this process find it by name.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from osmc.controllers.base import SaturatedControl
from osmc.controllers.sliding_mode import LinearForm, LinearSurfaceRate, SlidingModeControl
from osmc.controllers.state_feedback import LinearStateFeedback
from osmc.design.lqr import lqr
from osmc.design.osmc_lqr import osmc_lqr
from osmc.kernels import READ, WRITE, kernel, vector
from osmc.systems.base import LinearPlant
from sim.adapters.base import Adapter, AdapterKernel
from sim.linearise import Linearisation, controllability, linearise
from sim.models import load_model
from sim.scenario import Case, Parameter, Scenario, state_parameters

__all__ = [
    "CONTROLLERS",
    "DEFAULT_DURATION",
    "DEFAULT_EPSILON",
    "DEFAULT_OFFSET",
    "DEFAULT_SWITCHING_FRACTION",
    "GenericAdapter",
    "LinearisedPlant",
    "SlidingSurface",
    "adapter_for",
    "linearised_plant",
    "register_mjcf",
    "scenario_for",
    "sliding_surface",
]

CONTROLLERS = ("lqr", "smc", "osmc-lqr")
DEFAULT_DURATION = 10.0
"""s, the default ``duration``."""
DEFAULT_OFFSET = 0.1
"""rad (or m where the model has no hinge): the default initial offset of the first hinge."""
DEFAULT_SWITCHING_FRACTION = 0.5
"""M's default as a fraction of the first actuator's ctrlrange half-width."""
DEFAULT_EPSILON = 0.05
"""The default boundary layer, units of s = C x (ctrl units times s, since CB = 1)."""

_OFFSET_KEY = "offset"
_EQUILIBRIUM_RTOL = 1e-8  # sim.linearise's own test: |qacc| <= 1e-8 max(1, ||[A, B]||_F)


@dataclass(frozen=True, eq=False)
class LinearisedPlant(LinearPlant):
    """x' = A x + B u, the linearisation of an MJCF model about a rest state.

    Attributes:
        A: (n, n), B: (n, m): as :class:`sim.linearise.Linearisation`.
        state_names: joint names, then ``<joint>_dot``; input_names: actuator names.
        units: state and input name -> unit (m, rad, m/s, rad/s; ``"ctrl"`` for inputs:
            the actuator's ctrl, N or N m per unit of gear).
    """

    A: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    B: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    units: Mapping[str, str] = field(default_factory=dict)
    disturbance_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        a, b = np.array(self.A, dtype=float), np.array(self.B, dtype=float)
        n, m = len(self.state_names), len(self.input_names)
        if a.shape != (n, n) or b.shape != (n, m):
            raise ValueError(f"A {a.shape} and B {b.shape} do not fit {n} states, {m} inputs")
        a.flags.writeable = b.flags.writeable = False
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.A, self.B, np.zeros((self.n_states, 0))


def _units(model: mujoco.MjModel, lin: Linearisation) -> dict[str, str]:
    hinge = int(mujoco.mjtJoint.mjJNT_HINGE)
    joint_units = ["rad" if int(t) == hinge else "m" for t in model.jnt_type]
    names = lin.state_names
    units = {n: u for n, u in zip(names[: model.njnt], joint_units, strict=True)}
    units.update({n: f"{u}/s" for n, u in zip(names[model.njnt :], joint_units, strict=True)})
    units.update(dict.fromkeys(lin.input_names, "ctrl"))
    return units


def _linearise(model: mujoco.MjModel, keyframe: str | None) -> Linearisation:
    """:func:`sim.linearise.linearise`, with a rest state that is not an equilibrium refused
    (a ValueError naming the keyframe and qacc) instead of warned about."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lin = linearise(model, keyframe=keyframe)
    scale = float(np.linalg.norm(np.hstack([lin.A, lin.B])))
    if np.max(np.abs(lin.drift), initial=0.0) > _EQUILIBRIUM_RTOL * max(1.0, scale):
        where = f"keyframe {keyframe!r}" if keyframe is not None else "qpos0"
        qacc = np.round(lin.drift[model.nv :], 6).tolist()
        raise ValueError(
            f"the rest state ({where}) is not an equilibrium (qacc = {qacc} at zero velocity "
            "and control); name a keyframe at one"
        )
    for w in caught:  # any other warning (an active constraint) passes on
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return lin


def linearised_plant(model: mujoco.MjModel, keyframe: str | None = None) -> LinearisedPlant:
    """The :class:`LinearisedPlant` of ``model`` about ``keyframe`` (None: qpos0)."""
    lin = _linearise(model, keyframe)
    return LinearisedPlant(
        A=lin.A,
        B=lin.B,
        state_names=lin.state_names,
        input_names=lin.input_names,
        units=_units(model, lin),
    )


def _rest_qpos(model: mujoco.MjModel, keyframe: str | None) -> np.ndarray:
    if keyframe is None:
        return np.array(model.qpos0, dtype=float)
    return np.array(model.key(keyframe).qpos, dtype=float)  # KeyError lists the valid names


class GenericAdapter(Adapter):
    """x = (qpos - qpos_eq, qvel) in joint order; u -> ctrl in actuator order, one to one.

    Subclasses (made by :func:`adapter_for`) set ``path`` (the MJCF file) and ``keyframe``
    (the rest state's keyframe, None for qpos0). Joints and actuators are resolved by name
    on the model given (the scene, a perturbed copy), or by index where the MJCF leaves
    them unnamed; qpos_eq is read from the nominal model. No disturbance channels: ``d`` is
    empty and ignored. Hinge and slide joints only, so nq = nv and the offset is the
    tangent-space displacement."""

    path: str = ""
    keyframe: str | None = None
    has_step_forces = False

    def __init__(self, model: mujoco.MjModel, nominal: mujoco.MjModel | None = None) -> None:
        super().__init__(model)
        reference = nominal if nominal is not None else model
        joints = [_joint_name(reference, j) for j in range(reference.njnt)]
        actuators = [_actuator_name(reference, a) for a in range(reference.nu)]
        ids = [_resolve(model, mujoco.mjtObj.mjOBJ_JOINT, n, "joint") for n in joints]
        self._qpos = tuple(int(model.jnt_qposadr[j]) for j in ids)
        self._dofs = tuple(int(model.jnt_dofadr[j]) for j in ids)
        self._acts = tuple(
            _resolve(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n, "actuator") for n in actuators
        )
        rest = _rest_qpos(reference, self.keyframe)
        ref_adr = [int(reference.jnt_qposadr[j]) for j in range(reference.njnt)]
        self._eq = tuple(float(rest[a]) for a in ref_adr)
        n, m = len(self._qpos), len(self._acts)
        self._p = vector([n, m, *self._qpos, *self._eq, *self._dofs, *self._acts])

    @classmethod
    def reduced_plant(cls, model: mujoco.MjModel) -> LinearisedPlant:
        return linearised_plant(model, cls.keyframe)

    def compiled(self) -> AdapterKernel:
        n, m = len(self._qpos), len(self._acts)
        return AdapterKernel(joints_read, actuators_write, self._p, n_x=2 * n, n_u=m, n_d=0)

    def set_state(self, data: mujoco.MjData, x: Sequence[float]) -> None:
        n = len(self._qpos)
        for k, (i, e) in enumerate(zip(self._qpos, self._eq, strict=True)):
            data.qpos[i] = e + x[k]
        for k, i in enumerate(self._dofs):
            data.qvel[i] = x[n + k]


@kernel(READ)
def joints_read(qpos, qvel, p, x):
    """x = (qpos[a_k] - rest_k ..., qvel[dof_k] ...); p = (n, m, a, rest, dof, actuators)."""
    n = int(p[0])
    for k in range(n):
        x[k] = qpos[int(p[2 + k])] - p[2 + n + k]
        x[n + k] = qvel[int(p[2 + 2 * n + k])]


@kernel(WRITE)
def actuators_write(u, d, p, ctrl, qfrc):
    """ctrl[actuator_k] = u[k] (the model's own units; no disturbance channel)."""
    n, m = int(p[0]), int(p[1])
    for k in range(m):
        ctrl[int(p[2 + 3 * n + k])] = u[k]


def _joint_name(model: mujoco.MjModel, j: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"


def _actuator_name(model: mujoco.MjModel, a: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"


def _resolve(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str, kind: str) -> int:
    if name.startswith("#"):
        return int(name[1:])
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        count = model.njnt if kind == "joint" else model.nu
        valid = [mujoco.mj_id2name(model, obj, k) or f"#{k}" for k in range(count)]
        raise KeyError(f"the model has no {kind} {name!r}; valid: {', '.join(valid)}")
    return i


def adapter_for(path: str | Path, keyframe: str | None = None) -> type[GenericAdapter]:
    """A :class:`GenericAdapter` subclass bound to the MJCF file ``path`` and ``keyframe``."""
    stem = Path(path).stem
    return type(
        "GenericAdapter_" + re.sub(r"\W", "_", stem),
        (GenericAdapter,),
        {"stem": stem, "path": str(path), "keyframe": keyframe, "__module__": __name__},
    )


# ---------------------------------------------------------------- the scenario
def _default_x0(
    model: mujoco.MjModel, lin: Linearisation, keyframe: str | None
) -> tuple[float, ...]:
    n, nv = len(lin.state_names), model.nv
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, _OFFSET_KEY)
    if key >= 0 and _OFFSET_KEY != keyframe:
        x0 = np.concatenate([model.key_qpos[key] - lin.x_eq[:nv], model.key_qvel[key]])
        if np.any(x0 != 0.0):
            return tuple(float(v) for v in x0)
    x0 = np.zeros(n)
    hinges = np.flatnonzero(model.jnt_type == int(mujoco.mjtJoint.mjJNT_HINGE))
    x0[int(model.jnt_dofadr[hinges[0]]) if hinges.size else 0] = DEFAULT_OFFSET
    return tuple(float(v) for v in x0)


def _parameters(
    model: mujoco.MjModel, lin: Linearisation, keyframe: str | None, controller: str
) -> dict[str, Parameter]:
    units = _units(model, lin)
    out = {
        **state_parameters(
            lin.state_names, _default_x0(model, lin, keyframe), [units[n] for n in lin.state_names]
        ),
        "duration": Parameter(DEFAULT_DURATION, "s", "simulated time"),
        "control_dt": Parameter(float(model.opt.timestep), "s", "control period (u held over it)"),
    }
    if controller != "smc":  # the smc surface does not depend on them (module docstring)
        out["Q"] = Parameter(1.0, "", "state weight: Q = q I in the design's cost")
        out["R"] = Parameter(1.0, "", "control weight: R = r I in the design's cost")
    if controller != "lqr":
        half = (
            0.5 * float(model.actuator_ctrlrange[0, 1] - model.actuator_ctrlrange[0, 0])
            if model.actuator_ctrllimited[0]
            else 1.0
        )
        out["M"] = Parameter(
            DEFAULT_SWITCHING_FRACTION * half,
            "ctrl",
            "switching gain: |u_sw| <= M (0.5 x the ctrlrange half-width by default)",
        )
        out["epsilon"] = Parameter(
            DEFAULT_EPSILON, "ctrl s", "boundary layer of sat(s / epsilon), s = C x, CB = 1"
        )
    return out


@dataclass(frozen=True, eq=False)
class SlidingSurface:
    """s = C x, the optimal sliding surface of a single-input (A, B) in regular form.

    Attributes (n states):
        C (n,): the surface row, scaled to C B = 1.
        T (n, n): the orthogonal change of coordinates z = T x with T B = [0; b2].
        b2: the last entry of T B (the others are zero).
        K (n-1,): z2 = -K z1 on s = 0, the LQR gain of (A11, A12) under the weights of
            x' Q x in z (T Q T').
        poles (n-1,): the sliding poles, the eigenvalues of A11 - A12 K.
    """

    C: np.ndarray
    T: np.ndarray
    b2: float
    K: np.ndarray
    poles: np.ndarray


def sliding_surface(A: np.ndarray, B: np.ndarray, Q: np.ndarray) -> SlidingSurface:
    """The optimal sliding surface of the single-input pair (A, B) for the weight ``Q``
    (Utkin and Young 1978; Edwards and Spurgeon 1998, ch. 4).

    T is the transpose of the orthogonal factor of B's complete QR decomposition, rows
    reversed, so that T B = [0; b2]. In z = T x = [z1; z2] (z2 scalar)

        z1' = A11 z1 + A12 z2,   z2' = A21 z1 + A22 z2 + b2 u,

    and on s = 0 the motion of z1 is that of the first row with z2 as its input. The cost
    of the sliding motion, the integral of x' Q x = z' (T Q T') z, has the blocks Q11,
    Q12, Q22 of T Q T' as the state, cross and input weights of that reduced problem; its
    LQR gain K (:func:`osmc.design.lqr.lqr`) gives the surface s = (z2 + K z1) / b2, i.e.
    C = [K, 1] T / b2 with C B = 1, and the sliding poles eig(A11 - A12 K). (A11, A12) is
    controllable when (A, B) is; Q22 must be positive (Q positive definite suffices)."""
    A = np.asarray(A, dtype=float)
    b = np.asarray(B, dtype=float).reshape(-1, 1)
    n = A.shape[0]
    if b.shape != (n, 1):
        raise ValueError(f"sliding_surface takes a single input; B has shape {np.shape(B)}")
    U, _ = np.linalg.qr(b, mode="complete")  # U' b = [r; 0]
    T = U.T[::-1]
    tb = T @ b
    b2 = float(tb[-1, 0])
    Az, Qz = T @ A @ T.T, T @ np.asarray(Q, dtype=float) @ T.T
    A11, A12 = Az[:-1, :-1], Az[:-1, -1:]
    Q11, Q12, Q22 = Qz[:-1, :-1], Qz[:-1, -1:], Qz[-1:, -1:]
    if not Q22[0, 0] > 0.0:
        raise ValueError(
            f"the sliding surface needs a positive weight on z2 (T Q T')[n, n], got {Q22[0, 0]}"
        )
    design = lqr(A11, A12, 0.5 * (Q11 + Q11.T), Q22, N=Q12)
    K = design.K[0]
    C = np.append(K, 1.0) @ T / b2
    return SlidingSurface(C=C, T=T, b2=b2, K=K, poles=design.E)


def _controller_factory(name: str, plant: LinearisedPlant, params: Mapping[str, float]):
    A, B, _ = plant.matrices()
    n, m = B.shape
    if name == "lqr":
        K = lqr(A, B, params["Q"] * np.eye(n), params["R"] * np.eye(m)).K
        return lambda: LinearStateFeedback(K, input_names=plant.input_names)
    C = sliding_surface(A, B, np.eye(n)).C  # any q I: the same surface
    drift = LinearForm(C @ A)
    M, eps = params["M"], params["epsilon"]
    (u_name,) = plant.input_names
    if name == "smc":
        return lambda: SlidingModeControl(
            C=C, CB=1.0, drift=drift, M=M, epsilon=eps, input_name=u_name
        )
    d = osmc_lqr(A, B, C, M=M, epsilon=eps, Q=params["Q"] * np.eye(n), R=params["R"])
    rate = LinearSurfaceRate(d.k)
    return lambda: SlidingModeControl(
        C=d.C, CB=d.CB, drift=drift, M=d.M, epsilon=eps, surface_rate=rate, input_name=u_name
    )


def actuator_range(model: mujoco.MjModel) -> tuple[list[float], list[float]]:
    """Each actuator's ctrlrange (``-inf, inf`` where it is not limited): the saturation
    the model-file laws apply themselves, so that both backends see the same input."""
    lower, upper = [], []
    for i in range(model.nu):
        limited = bool(model.actuator_ctrllimited[i])
        lo, hi = model.actuator_ctrlrange[i]
        lower.append(float(lo) if limited else -math.inf)
        upper.append(float(hi) if limited else math.inf)
    return lower, upper


def _check_controllable(lin: Linearisation, path: str) -> None:
    rank, modes = controllability(lin.A, lin.B)
    if rank == lin.A.shape[0]:
        return
    described = []
    for mode in modes:
        lam = mode.eigenvalue
        value = f"{lam.real:.4g}" if lam.imag == 0.0 else f"{lam.real:.4g}{lam.imag:+.4g}j"
        w = np.real_if_close(mode.left_eigenvectors[:, 0])
        terms = [
            f"{float(np.real(c)):+.3g} {s}"
            for c, s in zip(w, lin.state_names, strict=True)
            if abs(c) > 1e-6
        ]
        described.append(f"lambda={value} on {' '.join(terms)}")
    raise ValueError(
        f"{path}: the linearisation is not controllable (rank {rank} of {lin.A.shape[0]}); "
        f"uncontrollable modes: {'; '.join(described)}"
    )


def _scenario_name(stem: str, controller: str) -> str:
    system = re.sub(r"[^a-z0-9_.-]", "_", stem.lower()).lstrip("_.-") or "model"
    return f"mjcf/{system}-{controller}"


def scenario_for(
    path: str | Path, *, controller: str = "lqr", keyframe: str | None = None
) -> Scenario:
    """A Scenario for the MJCF file ``path``: its linearisation about ``keyframe`` (None:
    qpos0) as the reduced plant, ``controller`` (one of :data:`CONTROLLERS`) designed on it.

    Raises ValueError in one line for an unknown controller, a model :mod:`sim.linearise`
    refuses, a rest state that is not an equilibrium, an uncontrollable linearisation, or a
    sliding-mode law on more than one input; KeyError for a file that does not exist."""
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; valid: {', '.join(CONTROLLERS)}")
    path = str(path)
    if not path.endswith(".xml"):
        raise ValueError(f"{path!r} is not an MJCF file (.xml)")
    model = load_model(path)
    lin = _linearise(model, keyframe)
    _check_controllable(lin, path)
    if controller != "lqr" and model.nu != 1:
        raise ValueError(
            f"{path}: {controller} is a single-input law; the model has {model.nu} actuators "
            f"({', '.join(lin.input_names)}); use lqr"
        )
    parameters = _parameters(model, lin, keyframe, controller)
    stem = Path(path).stem
    lower, upper = actuator_range(model)

    def build(plant: Any, params: Mapping[str, float]) -> Case:
        law = _controller_factory(controller, plant, params)
        if np.all(np.isinf(lower)) and np.all(np.isinf(upper)):
            return Case.of(plant, params, law, analytic_method="exact")
        return Case.of(
            plant,
            params,
            lambda: SaturatedControl(law(), lower, upper),
            analytic_method="exact",
        )

    where = f"keyframe {keyframe!r}" if keyframe is not None else "qpos0"
    return Scenario(
        name=_scenario_name(stem, controller),
        description=f"{controller} on the linearisation of {path} about {where}",
        # The keyframe as a tag: the log's metadata keeps it, so a replay in another
        # process rebuilds the adapter (sim.replay: adapter_from_metadata).
        tags=("mjcf", stem, controller, *((f"keyframe:{keyframe}",) if keyframe else ())),
        model=path,
        adapter=adapter_for(path, keyframe),
        build=build,
        parameters=parameters,
    )


def register_mjcf(
    path: str | Path, controller: str = "lqr", keyframe: str | None = None
) -> Scenario:
    """:func:`scenario_for`, registered (replacing a scenario of the same name) so that the
    CLI, logs and replay in this process find it; returns it."""
    from sim.scenarios import register

    scenario = scenario_for(path, controller=controller, keyframe=keyframe)
    register(scenario, replace=True)
    return scenario


def adapter_from_metadata(metadata: Mapping[str, Any]) -> type[GenericAdapter] | None:
    """The adapter of a log written by a scenario of :func:`scenario_for` (its metadata:
    scenario ``mjcf/...``, model an ``.xml`` path, the keyframe among its tags), for a
    replay in a process where that scenario is not registered; None for any other log. The
    adapter resolves joints, actuators and the keyframe by name on the model it is given
    (the one compiled from the log's attachments): the file itself need not exist."""
    name, model = metadata.get("scenario"), metadata.get("model")
    if not (isinstance(name, str) and name.startswith("mjcf/")):
        return None
    if not (isinstance(model, str) and model.endswith(".xml")):
        return None
    tags = metadata.get("tags") if isinstance(metadata.get("tags"), list) else []
    keyframe = next(
        (t.split(":", 1)[1] for t in tags if isinstance(t, str) and t.startswith("keyframe:")),
        None,
    )
    return adapter_for(model, keyframe)
