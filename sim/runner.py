"""One way to run anything: scenario -> backend -> rollout.

``run(scenario, backend)`` returns the same :class:`~osmc.rollout.Rollout` type for every
backend; backends are the modules of :mod:`sim.backends`, named by a key of
:data:`BACKENDS` (:func:`backend_module`), with the same ``run(prepared, *, duration,
seed)`` and ``run_chunks(prepared, *, duration, seed, chunk_periods)`` functions, and this
module never switches on their type. They take a :class:`~sim.prepared.Prepared` (its own
module, so that the backends import nothing of this one; re-exported here).

:func:`stream` runs several backends in lockstep, piece by piece (``CHUNK_SECONDS`` of
simulated time each), handing every piece to a consumer as it is made (the log writer, the
comparison's :class:`~sim.comparison.Accumulator`) and keeping of each piece only what
``keep`` returns: a long run then costs the memory of what is kept, and an interrupted or
failed run has handed on everything up to its last piece. :func:`validate` is
:func:`stream` of both backends with the comparison fed as it goes.
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import replace
from types import ModuleType
from typing import Any

import mujoco

from osmc.controllers.base import Controller
from osmc.rollout import Joiner, Rollout, RolloutError, Status
from sim import signals
from sim.models import load_model
from sim.perturb import perturb_model
from sim.prepared import Prepared
from sim.scenario import Case, ParameterError, Scenario

__all__ = [
    "BACKENDS",
    "CHUNK_SECONDS",
    "Prepared",
    "RunInterrupted",
    "backend_module",
    "lean",
    "prepare",
    "run",
    "stream",
    "validate",
]

BACKENDS = ("analytic", "mujoco")
CHUNK_SECONDS = 1.0
"""Simulated seconds of one piece of :func:`stream`: what a SIGKILL can lose of a log (with
the MCAP chunk in progress), and the unit a long run's memory is bounded by. Pieces cost
nothing measurable: ``validate`` of the 20 s pendulum in pieces of 1 s or 0.1 s takes 0.91
of its CPU time in one piece (``bench/stream.py``: smaller lists of Python floats)."""


def backend_module(name: str) -> ModuleType:
    """The module of backend ``name`` (a key of :data:`BACKENDS`), with ``run`` and
    ``run_chunks``. The backends are imported here, when a run first needs one, not with
    this module: both import :mod:`osmc.simulate` and with it SciPy's integrators (~0.7 s)."""
    from sim.backends import analytic
    from sim.backends import mujoco as twin

    modules = {"analytic": analytic, "mujoco": twin}
    if name not in modules:
        raise ValueError(f"unknown backend {name!r}; valid backends: {', '.join(BACKENDS)}")
    return modules[name]


def prepare(
    scenario: str | Scenario,
    *,
    perturb: Mapping[str, float] | None = None,
    timestep: float | None = None,
    integrator: str | None = None,
    params: Mapping[str, float | str] | None = None,
    controller: Controller | Callable[[], Controller] | None = None,
) -> Prepared:
    """Load the scenario's model, read the reduced plant from it, build the Case with the
    scenario's parameters (``params`` overrides some defaults: numbers, or text parsed as a
    float; :class:`sim.scenario.ParameterError` for an unknown name or a bad value); then
    perturb a copy of the model and set its timestep/integrator (``"Euler"``,
    ``"implicitfast"``, ``"implicit"``, ``"RK4"``) when asked. A design that fails on
    overridden parameters raises ParameterError naming them (see :func:`_build`).

    ``controller`` runs a law of one's own instead of the scenario's: a
    :class:`~osmc.controllers.base.Controller` (each run gets a copy of it, so that two
    backends in lockstep never share its internal state) or a function of no arguments
    returning a fresh one. Its inputs must be the reduced model's (``plant.input_names``,
    in the reduced model's units); checked here, before any run."""
    from sim.scenarios import load

    sc = load(scenario) if isinstance(scenario, str) else scenario
    values = sc.resolve(params)  # before any loading: a bad name fails at once
    nominal = load_model(sc.model)
    case = _build(sc, sc.adapter.reduced_plant(nominal), values, params or {})
    if controller is not None:
        case = replace(case, make_controller=_controller_factory(controller, case.plant))
    model = perturb_model(nominal, perturb or {})
    if timestep is not None:
        if not (math.isfinite(timestep) and timestep > 0.0):
            raise ValueError(f"timestep must be a finite number > 0 s, got {timestep!r}")
        model.opt.timestep = timestep
    if integrator is not None:
        names = {m.removeprefix("mjINT_"): v for m, v in mujoco.mjtIntegrator.__members__.items()}
        lookup = {k.lower(): v for k, v in names.items()}
        if integrator.lower() not in lookup:
            raise ValueError(f"unknown integrator {integrator!r}; valid: {', '.join(names)}")
        model.opt.integrator = lookup[integrator.lower()]
    meta = {"model": sc.model, "perturbation": dict(perturb or {}), "parameters": dict(values)}
    if controller is not None:  # the log says whose law ran
        law = type(case.make_controller())
        meta["controller"] = f"own: {law.__module__}.{law.__qualname__}"
    return Prepared(
        scenario=sc, nominal=nominal, model=model, case=case, model_metadata=meta, params=values
    )


def _controller_factory(controller: Any, plant: Any) -> Callable[[], Controller]:
    """A factory of fresh copies of ``controller`` (an instance, or a factory checked by
    calling it once), refused in one line when it is not a Controller for ``plant``."""
    if isinstance(controller, Controller):

        def make() -> Controller:
            return copy.deepcopy(controller)

        sample = controller
    elif callable(controller):
        make = controller
        try:
            sample = controller()
        except Exception as exc:  # a user's factory may raise anything
            name = getattr(controller, "__name__", repr(controller))
            raise ValueError(
                f"the controller factory {name!r} raised {type(exc).__name__}: {exc}"
            ) from exc
    else:
        raise TypeError(
            f"controller must be a Controller or a function returning one, got "
            f"{type(controller).__name__}"
        )
    if not isinstance(sample, Controller):
        raise TypeError(
            f"the controller factory {getattr(controller, '__name__', controller)!r} returned "
            f"{type(sample).__name__}, not an osmc.controllers.base.Controller"
        )
    if len(sample.input_names) != plant.n_inputs:
        raise ValueError(
            f"controller {type(sample).__name__} returns {len(sample.input_names)} inputs "
            f"{sample.input_names}; the reduced model takes {plant.n_inputs} {plant.input_names}"
        )
    return make


def _build(sc: Scenario, plant: Any, values: Mapping[str, float], overrides: Mapping) -> Case:
    """``sc.build(plant, values)``; when the design fails (ValueError, LinAlgError,
    ArithmeticError) on parameters that differ from the scenario's defaults, a
    ParameterError that names them with their values, and the floating-point warnings the
    failed design raised on the way (overflow, invalid value) dropped: the error says it.
    A design that succeeds passes its warnings on unchanged."""
    defaults = sc.defaults()
    changed = {k: values[k] for k in overrides if k in values and values[k] != defaults.get(k)}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            case = sc.build(plant, values)
        except (ValueError, ArithmeticError) as exc:
            if not changed:
                raise
            given = ", ".join(f"{k}={v:g}" for k, v in changed.items())
            noun = "parameter" if len(changed) == 1 else "parameters"
            raise ParameterError(
                f"{noun} {given} of scenario {sc.name}: the design failed: {exc}"
            ) from exc
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)
    return case


def run(
    scenario: str | Scenario | Prepared,
    backend: str = "mujoco",
    *,
    seed: int | None = None,
    duration: float | None = None,
    progress: Callable[[float], None] | None = None,
    **prepare_options: Any,
) -> Rollout:
    """Run ``scenario`` on ``backend`` (one of BACKENDS); raises RolloutError (with the
    partial rollout) when the run stops early. ``progress(fraction)`` is called every
    1000 control periods."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    prepared = scenario if isinstance(scenario, Prepared) else prepare(scenario, **prepare_options)
    return backend_module(backend).run(
        prepared,
        duration=prepared.case.duration if duration is None else duration,
        seed=prepared.scenario.default_seed if seed is None else seed,
        progress=progress,
    )


class RunInterrupted(KeyboardInterrupt):
    """An interrupt (Ctrl-C, SIGTERM) stopped :func:`stream` or :func:`validate`:
    ``rollouts`` holds what each backend made, ``interrupted`` at its last piece, and
    ``comparison`` (from :func:`validate`) the comparison of the span both covered, or None."""

    def __init__(self, rollouts: Mapping[str, Rollout], comparison: Any = None) -> None:
        super().__init__("interrupted")
        self.rollouts = dict(rollouts)
        self.comparison = comparison


def lean(piece: Rollout, channels: tuple[str, ...] = ()) -> Rollout:
    """``piece`` with only what a run's summary, observables and figures read: t, x and u,
    and the named ``channels`` (e.g. ``("qpos",)`` for a video); no disturbance and no
    diagnostics (a 1000 Hz pendulum run then keeps 32 bytes a step, not 150)."""
    return Rollout(
        t=piece.t,
        x=piece.x,
        u=piece.u,
        d=piece.d[:, :0],
        diagnostics=piece.diagnostics[:, :0],
        state_names=piece.state_names,
        input_names=piece.input_names,
        disturbance_names=(),
        diagnostic_names=(),
        status=piece.status,
        message=piece.message,
        metadata=piece.metadata,
        channels={k: v for k, v in piece.channels.items() if k in channels},
    )


def stream(
    scenario: str | Scenario | Prepared,
    backends: tuple[str, ...] = ("mujoco", "analytic"),
    *,
    seed: int | None = None,
    duration: float | None = None,
    on_piece: Callable[[str, Rollout], None] | None = None,
    keep: Callable[[Rollout], Rollout] | None = None,
    progress: Callable[[float], None] | None = None,
    chunk_seconds: float = CHUNK_SECONDS,
    **prepare_options: Any,
) -> dict[str, Rollout]:
    """Run ``backends`` on one prepared scenario in lockstep, piece by piece.

    Each piece (``chunk_seconds`` of simulated time, whole control periods) goes to
    ``on_piece(backend, piece)`` as soon as it is made; what ``keep(piece)`` returns (the
    piece itself by default; :func:`lean` for a long run) is joined into the backend's
    rollout. A backend that stops early (diverged, left its domain, failed) contributes
    what it made and the others go on; an interrupt (KeyboardInterrupt, or SIGTERM through
    :mod:`sim.signals`) stops every backend at once, each rollout ``interrupted`` at its last
    piece, and :class:`RunInterrupted` (a KeyboardInterrupt, so that a loop over runs stops
    too) carries them. Returns ``{backend: rollout}`` with each rollout's status; never
    raises RolloutError."""
    for backend in backends:
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    if not (math.isfinite(chunk_seconds) and chunk_seconds > 0):
        raise ValueError(f"chunk_seconds must be a finite number > 0 s, got {chunk_seconds!r}")
    prepared = scenario if isinstance(scenario, Prepared) else prepare(scenario, **prepare_options)
    duration = prepared.case.duration if duration is None else duration
    seed = prepared.scenario.default_seed if seed is None else seed
    periods = max(1, round(chunk_seconds / prepared.case.control_dt))
    gens = {
        b: backend_module(b).run_chunks(
            prepared, duration=duration, seed=seed, chunk_periods=periods
        )
        for b in backends
    }
    n_periods = round(duration / prepared.case.control_dt)
    kept: dict[str, Joiner] = {}
    ends: dict[str, tuple[Status, str]] = {}
    reached = dict.fromkeys(backends, 0.0)
    try:
        while len(ends) < len(backends):
            for b in backends:
                if b in ends:
                    continue
                try:
                    piece = next(gens[b])
                except StopIteration:
                    ends[b] = (Status.COMPLETED, "")
                    continue
                except RolloutError as err:
                    piece = err.rollout
                    ends[b] = (piece.status, piece.message)
                # Kept and handed on whole: an interrupt (SIGINT, SIGTERM) waits for this
                # piece's bookkeeping, so that what each backend holds is consistent.
                with signals.deferred():
                    kept_piece = piece if keep is None else keep(piece)
                    if b not in kept:
                        # Sized for the whole run from the first piece's samples per period.
                        whole = piece.status is Status.COMPLETED and piece.n_intervals
                        per_period = kept_piece.n_intervals / min(periods, n_periods)
                        capacity = round(n_periods * per_period) + 1 if whole else None
                        kept[b] = Joiner(capacity=capacity)
                    kept[b].add(kept_piece)
                    reached[b] = float(piece.t[-1])
                    if on_piece is not None:
                        on_piece(b, piece)
                if ends.get(b, (None,))[0] is Status.INTERRUPTED:
                    raise KeyboardInterrupt  # the others stop where they are
            running = [reached[b] for b in backends if b not in ends]
            if progress is not None:
                progress(min(running) / duration if running else 1.0)
    except KeyboardInterrupt:
        for b in backends:
            if b not in ends:
                ends[b] = (Status.INTERRUPTED, f"interrupted at t={reached[b]:.6g} s")
        interrupted = True
    else:
        interrupted = False
    finally:
        for gen in gens.values():
            gen.close()
    rollouts = {
        b: kept[b].rollout(status=ends[b][0], message=ends[b][1]) for b in backends if b in kept
    }
    if interrupted:
        raise RunInterrupted(rollouts) from None
    return rollouts


def validate(
    scenario: str | Scenario | Prepared,
    *,
    seed: int | None = None,
    duration: float | None = None,
    thresholds: float | Mapping[str, float] = 1e-6,
    on_piece: Callable[[str, Rollout], None] | None = None,
    keep: Callable[[Rollout], Rollout] | None = None,
    progress: Callable[[float], None] | None = None,
    **prepare_options: Any,
):
    """Run both backends on one prepared scenario (:func:`stream`) and compare them (MuJoCo
    as ``a``, analytic as ``b``) as the pieces come, with the scenario's observables on
    each side. A backend that stops early contributes its partial rollout; the comparison
    then covers the shared span. Returns ``(comparison, {backend: rollout})``; an interrupt
    raises :class:`RunInterrupted` with both (its comparison None when it came before both
    backends made a piece)."""
    from sim.comparison import Accumulator

    prepared = scenario if isinstance(scenario, Prepared) else prepare(scenario, **prepare_options)
    acc = Accumulator(thresholds=thresholds)

    def fed(backend: str, piece: Rollout) -> None:
        if backend == "mujoco":
            acc.add(a=piece)
        else:
            acc.add(b=piece)
        if on_piece is not None:
            on_piece(backend, piece)

    def compared(rollouts: Mapping[str, Rollout]):
        if len(rollouts) < 2:
            return None  # interrupted before one backend made a piece
        return acc.result(prepared.scenario.figures, rollouts["mujoco"], rollouts["analytic"])

    try:
        rollouts = stream(
            prepared, seed=seed, duration=duration, on_piece=fed, keep=keep, progress=progress
        )
    except RunInterrupted as stop:
        stop.comparison = compared(stop.rollouts)
        raise
    return compared(rollouts), rollouts
