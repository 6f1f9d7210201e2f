"""Monte-Carlo sweeps: independent cases, each a pure function of its specification.

A sweep is a list of :class:`CaseSpec` (scenario name, backend, seed, perturbation,
initial-state override, duration): frozen and picklable, with the seed part of the spec
(the scenario's disturbance factory builds its noise from it; nothing reads a global RNG).
A module-level function maps one spec to a :class:`CaseResult` (metrics and status), so a
case's result depends on its spec only, never on which process ran it, in what order or
next to which other cases. :func:`run_sweep` runs such a function over the cases through a
``concurrent.futures.Executor`` and gives the results back in case order:

- ``executor=None`` (default): a local process pool of ``workers`` processes (default:
  the cores this process may use) started with ``fork``, so the workers inherit the
  imported modules and caches (``spawn`` re-imports numpy, scipy and MuJoCo in every
  worker and loses on a 2-core machine); ``"process"`` is the same pool explicitly; with
  one worker ``None`` runs serially;
- ``"serial"``: in this process, one case after the other;
- ``"dask://HOST:PORT"``: the Dask scheduler at that address
  (``dask.distributed.Client(address).get_executor()``; the optional dependency of the
  ``dask`` extra, ``pip install -e '.[dask]'``);
- any ``concurrent.futures.Executor`` (a ``ProcessPoolExecutor``, a Dask
  ``ClientExecutor``, ...): used as given and left open.

Cases travel in chunks (``chunksize`` cases per task, by default about four tasks per
worker and at most 16 cases), so that a task's overhead (pickling, scheduling:
milliseconds in a local pool, more on a cluster) stays small beside the cases' run time
(a 10 s pendulum case takes about 3 ms on the analytic backend, 0.1 s on MuJoCo, both
compiled) while the last chunks still balance. A chunk runs with one OpenBLAS thread
(restored after): a case is single-threaded, and the idle BLAS threads otherwise slow it
and crowd the other workers. Every case is the same compiled run as its solo run, so its
metrics equal the solo run's bit for bit, whichever worker ran it.

A case that stops early (:class:`~osmc.rollout.RolloutError`: divergence, a MuJoCo
warning, a left validity domain) gives its status and message and the metrics of the
rollout recorded up to the failure; it never stops the sweep. Any other exception is a
bug and propagates.

Example::

    from sim.sweep import CaseSpec, Evaluate, run_sweep
    from osmc.published.ch3_inverted_pendulum import costs as cost

    cases = [CaseSpec("inverted-pendulum/hjb", "analytic", seed=s) for s in range(100)]
    results = run_sweep(cases, Evaluate(cost), workers=2)
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import multiprocessing
import os
from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

from osmc.rollout import Rollout, RolloutError, Status
from sim.runner import BACKENDS, Prepared, backend_module, prepare, run
from sim.scenarios import load

__all__ = [
    "EXECUTOR_FORMS",
    "CaseResult",
    "CaseSpec",
    "Evaluate",
    "available_workers",
    "evaluate",
    "observables",
    "run_spec",
    "run_sweep",
]

EXECUTOR_FORMS = (
    "None (a local fork process pool)",
    "'serial'",
    "'process'",
    "'dask://HOST:PORT'",
    "a concurrent.futures.Executor",
)
DASK_SCHEME = "dask://"
_TASKS_PER_WORKER = 4  # chunks per worker: load balance against per-task overhead
_MAX_CHUNK = 64  # cases: 64 analytic pendulum cases take ~0.3 s, a task's overhead ~1-50 ms
_PREPARED_CACHE_SIZE = 32


# ------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class CaseSpec:
    """One case of a sweep, everything its result depends on.

    Attributes:
        scenario: a registered scenario name (``sim.scenarios.names()``).
        backend: one of ``sim.runner.BACKENDS``.
        seed: the disturbance realisation (the scenario's ``make_disturbance(seed)``).
        perturbation: model mismatch, ``{key: factor}`` as in :mod:`sim.perturb` (stored
            as sorted ``(key, factor)`` pairs, so that equal perturbations compare and
            hash equal whatever the order they were given in). It changes the MuJoCo
            physics only; the design, and the analytic backend, stay nominal.
        x0: the initial reduced state, or ``None`` for the scenario's.
        duration: simulated time (s), or ``None`` for the scenario's.
    """

    scenario: str
    backend: str = "mujoco"
    seed: int = 0
    perturbation: Mapping[str, float] | tuple[tuple[str, float], ...] = ()
    x0: tuple[float, ...] | None = None
    duration: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, str):
            raise TypeError(f"scenario must be a registered name, got {self.scenario!r}")
        if self.backend not in BACKENDS:
            raise ValueError(
                f"unknown backend {self.backend!r}; valid backends: {', '.join(BACKENDS)}"
            )
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        items = (
            self.perturbation.items()
            if isinstance(self.perturbation, Mapping)
            else self.perturbation
        )
        pairs = tuple(sorted((str(k), float(v)) for k, v in items))
        if len({k for k, _ in pairs}) != len(pairs):
            raise ValueError(f"perturbation names a key twice: {pairs!r}")
        object.__setattr__(self, "perturbation", pairs)
        if self.x0 is not None:
            object.__setattr__(self, "x0", tuple(float(v) for v in self.x0))
        if self.duration is not None:
            duration = float(self.duration)
            if not (math.isfinite(duration) and duration > 0.0):
                raise ValueError(f"duration must be > 0 s, got {self.duration!r}")
            object.__setattr__(self, "duration", duration)

    @property
    def perturb(self) -> dict[str, float]:
        """The perturbation as the mapping :func:`sim.runner.prepare` takes."""
        return dict(self.perturbation)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "scenario": self.scenario,
            "backend": self.backend,
            "seed": self.seed,
            "perturbation": self.perturb,
            "x0": None if self.x0 is None else list(self.x0),
            "duration": self.duration,
        }


@dataclass(frozen=True)
class CaseResult:
    """A case's outcome: ``status`` is ``"completed"`` or the rollout's early-stop status
    (``"diverged"``, ``"left-domain"``, ``"failed"``), ``message`` says why, and
    ``metrics`` were evaluated on what was recorded (the partial rollout of a failure)."""

    spec: Any
    metrics: Mapping[str, float] = field(default_factory=dict)
    status: str = "completed"
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "completed"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (the metrics as floats; NaN and inf stay as Python floats)."""
        spec = self.spec.to_dict() if hasattr(self.spec, "to_dict") else self.spec
        return {
            "spec": spec,
            "metrics": {k: float(v) for k, v in self.metrics.items()},
            "status": self.status,
            "message": self.message,
        }


# ------------------------------------------------------------- one case
_PREPARED: OrderedDict[tuple[str, tuple[tuple[str, float], ...]], Prepared] = OrderedDict()


def _prepared(scenario: str, perturbation: tuple[tuple[str, float], ...]) -> Prepared:
    """``prepare(scenario, perturb=...)``, memoised per process (least recently used).

    A Prepared is read-only for the backends (each run builds its own MjData, controller
    and disturbance), so reusing it cannot couple cases. One made for a scenario that has
    since been replaced under its name (``register(..., replace=True)``) is made again.
    """
    key = (scenario, perturbation)
    if key in _PREPARED and _PREPARED[key].scenario is load(scenario):
        _PREPARED.move_to_end(key)
        return _PREPARED[key]
    p = prepare(scenario, perturb=dict(perturbation))
    _PREPARED[key] = p
    if len(_PREPARED) > _PREPARED_CACHE_SIZE:
        _PREPARED.popitem(last=False)
    return p


def run_spec(spec: CaseSpec) -> Rollout:
    """The rollout of one case; raises RolloutError (holding the partial rollout) when the
    run stops early."""
    p = _prepared(spec.scenario, spec.perturbation)
    if spec.x0 is not None:
        n = len(p.case.x0)
        if len(spec.x0) != n:
            raise ValueError(f"x0 of {spec.scenario} has {n} states, got {len(spec.x0)}")
        p = dataclasses.replace(p, case=dataclasses.replace(p.case, x0=spec.x0))
    return run(p, spec.backend, seed=spec.seed, duration=spec.duration)


def _score(spec: Any, rollout: Rollout, metrics, message: str = "") -> CaseResult:
    """The CaseResult of ``rollout`` (complete, or the partial one of an early stop)."""
    status = rollout.status.value
    if status != Status.COMPLETED.value:
        message = rollout.message or message
    try:
        values = {str(k): float(v) for k, v in metrics(rollout).items()}
    except Exception as err:  # a metric undefined on a too-short partial rollout
        if status == Status.COMPLETED.value:
            raise
        values = {}
        message += f"; metrics not evaluated on the partial rollout: {err!r}"
    return CaseResult(spec=spec, metrics=values, status=status, message=message)


def evaluate(spec: CaseSpec, metrics: Callable[[Rollout], Mapping[str, float]]) -> CaseResult:
    """Run one case and evaluate ``metrics`` (a module-level function, so that it pickles)
    on its rollout, or on the partial rollout when the run stopped early.

    ``Evaluate(metrics)`` is the usual ``fn`` of :func:`run_sweep`.
    """
    try:
        return _score(spec, run_spec(spec), metrics)
    except RolloutError as err:
        return _score(spec, err.rollout, metrics, str(err))


@dataclass(frozen=True)
class Evaluate:
    """The ``fn`` of :func:`run_sweep` that scores each case with ``metrics`` (a
    module-level function): ``Evaluate(m)(spec)`` is ``evaluate(spec, m)``."""

    metrics: Callable[[Rollout], Mapping[str, float]]

    def __call__(self, spec: CaseSpec) -> CaseResult:
        return evaluate(spec, self.metrics)


def observables(spec: CaseSpec) -> CaseResult:
    """A ready ``fn`` for :func:`run_sweep`: the scenario's own observables
    (:meth:`sim.scenario.Scenario.figures`: every state's final value, every input's peak,
    the scenario's costs) on the case's rollout."""
    from sim.scenarios import load

    return evaluate(spec, load(spec.scenario).figures)


# OpenBLAS (numpy's and scipy's copies) by default keeps a pool of threads that spin
# after each call; a case is single-threaded Python with small array operations, so those
# threads only compete with it for the cores (measured: a double-integrator case on the
# analytic backend takes 200 ms with them, 140 ms with one thread) and with the sweep's
# other workers. A sweep therefore runs with one BLAS thread, set once in this process
# before the fork pool starts (its workers inherit it) and restored at the end; a chunk on
# another executor's worker (Dask) sets it for the chunk, which costs a call where it is
# one already. Setting and restoring per chunk cost 2.5 ms a chunk here (the libraries
# found in /proc/self/maps), and the threads a restore brings back spin between chunks:
# 0.1-0.2 s of CPU per worker in a 200-case MuJoCo sweep.
_BLAS_NAMES = (
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
    ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),
)


_CONTROLS: dict[int, list[tuple[Any, Any]]] = {}


def _blas_controls() -> list[tuple[Any, Any]]:
    """(set, get) of every OpenBLAS loaded in this process (Linux; elsewhere none), found
    once per process (numpy and scipy load theirs when imported, before any case runs)."""
    found = _CONTROLS.get(os.getpid())
    if found is None:
        found = _CONTROLS[os.getpid()] = _find_blas_controls()
    return found


def _find_blas_controls() -> list[tuple[Any, Any]]:
    import ctypes

    found: list[tuple[Any, Any]] = []
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "openblas" in line.lower()}
    except OSError:
        return found
    for path in sorted(p for p in paths if ".so" in p):
        try:
            lib = ctypes.CDLL(path)  # already loaded: the same handle
        except OSError:
            continue
        for set_name, get_name in _BLAS_NAMES:
            setter, getter = getattr(lib, set_name, None), getattr(lib, get_name, None)
            if setter is not None and getter is not None:
                setter.argtypes, setter.restype = [ctypes.c_int], None
                getter.argtypes, getter.restype = [], ctypes.c_int
                found.append((setter, getter))
                break
    return found


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    controls = [(s, g, g()) for s, g in _blas_controls()]
    controls = [c for c in controls if c[2] != 1]
    for setter, _, _ in controls:
        setter(1)
    try:
        yield
    finally:
        for setter, _, n in controls:
            setter(n)


def _run_chunk(fn: Callable[[Any], CaseResult | Mapping[str, float]], specs: Sequence[Any]):
    out = []
    with _one_blas_thread():
        for spec in specs:
            try:
                result = fn(spec)
            except RolloutError as err:  # fn left it to us: status, no metrics
                result = CaseResult(spec, {}, err.rollout.status.value, str(err))
            if not isinstance(result, CaseResult):
                result = CaseResult(spec, {str(k): float(v) for k, v in dict(result).items()})
            out.append(result)
    return out


# ----------------------------------------------------------- executors
def available_workers() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _bad_executor(executor: Any) -> ValueError:
    return ValueError(f"unknown executor {executor!r}; valid forms: {', '.join(EXECUTOR_FORMS)}")


def _dask_client(address: str):
    try:
        from dask.distributed import Client
    except ImportError as err:
        raise ImportError(
            f"executor {address!r} needs dask.distributed, an optional dependency: "
            "pip install -e '.[dask]' (the 'dask' extra)"
        ) from err
    return Client("tcp://" + address.removeprefix(DASK_SCHEME))


@contextlib.contextmanager
def _open(executor: Any, workers: int | None) -> Iterator[tuple[Executor | None, int]]:
    """(an executor or None for serial, the number of workers to size chunks for)."""
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if isinstance(executor, Executor):
        yield executor, workers or getattr(executor, "_max_workers", None) or 1
        return
    if executor is not None and not isinstance(executor, str):
        raise _bad_executor(executor)
    if executor == "serial" or (executor is None and (workers or available_workers()) == 1):
        yield None, 1
        return
    if executor in (None, "process"):
        n = workers or available_workers()
        for backend in BACKENDS:  # imported once here, inherited by every forked worker
            backend_module(backend)
        pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("fork"))
        try:
            yield pool, n
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        return
    if executor.startswith(DASK_SCHEME):
        host, sep, port = executor.removeprefix(DASK_SCHEME).rpartition(":")
        if not (host and sep and port.isdigit()):
            raise _bad_executor(executor)
        client = _dask_client(executor)
        try:
            n = workers or max(1, sum(client.nthreads().values()))
            yield client.get_executor(pure=False), n
        finally:
            client.close()
        return
    raise _bad_executor(executor)


def run_sweep(
    cases: Iterable[Any],
    fn: Callable[[Any], CaseResult | Mapping[str, float]],
    *,
    executor: Executor | str | None = None,
    workers: int | None = None,
    chunksize: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[CaseResult]:
    """``fn`` over ``cases``, results in case order (see the module docstring).

    Args:
        cases: picklable specs (normally :class:`CaseSpec`).
        fn: a picklable (module-level, or a ``functools.partial`` of one) function from a
            spec to a :class:`CaseResult` or to a metrics mapping (taken as completed).
        executor: ``None``, ``"serial"``, ``"process"``, ``"dask://HOST:PORT"`` or an
            Executor; anything else is a ValueError listing the valid forms.
        workers: processes of the local pool (default: the usable cores); for a Dask
            cluster or a given Executor, only the number the chunks are sized for.
        chunksize: cases per task (default: about four tasks per worker, at most 16
            cases).
        progress: called as ``progress(done, total)`` in this process, with 0 first and
            then each time a task ends (``done`` counts the cases of the tasks ended, in
            the order they end); serially the cases then run in the same tasks as on one
            worker, each case's result unchanged (it depends on its spec alone).
    """
    cases = list(cases)
    if chunksize is not None and (isinstance(chunksize, bool) or int(chunksize) != chunksize):
        raise ValueError(f"chunksize must be a positive integer, got {chunksize!r}")
    if chunksize is not None and chunksize < 1:
        raise ValueError(f"chunksize must be a positive integer, got {chunksize!r}")
    with _one_blas_thread(), _open(executor, workers) as (ex, n_workers):
        if progress is not None:
            progress(0, len(cases))
        if not cases or (ex is None and progress is None):
            return _run_chunk(fn, cases)
        results: list[Any] = [None] * len(cases)
        done = 0

        def collect(task: list[int], chunk: list[Any]) -> None:
            nonlocal done
            for i, result in zip(task, chunk, strict=True):
                results[i] = result
            done += len(task)
            if progress is not None:
                progress(done, len(cases))

        if ex is None:  # serial: case by case, so that progress counts them
            for task in _tasks(cases, 1, chunksize, max_alone=1):
                collect(task, _run_chunk(fn, [cases[i] for i in task]))
            return results
        tasks = _tasks(cases, n_workers, chunksize)
        futures = [ex.submit(_run_chunk, fn, [cases[i] for i in task]) for task in tasks]
        task_of = {id(f): task for f, task in zip(futures, tasks, strict=True)}
        try:
            for future in as_completed(futures):
                collect(task_of[id(future)], future.result())
            return results
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _tasks(
    cases: Sequence[Any], n_workers: int, chunksize: int | None, *, max_alone: int = _MAX_CHUNK
) -> list[list[int]]:
    """The case indices of each task: runs of ``chunksize`` cases, else about four tasks per
    worker of at most ``max_alone`` (64) cases."""
    n = len(cases)
    size = chunksize or min(max_alone, max(1, math.ceil(n / (_TASKS_PER_WORKER * n_workers))))
    return [list(range(i, min(i + size, n))) for i in range(0, n, size)]
