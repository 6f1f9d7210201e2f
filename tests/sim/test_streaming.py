"""Runs in pieces: every backend's pieces join to its whole run bit for bit, the comparison
fed piece by piece equals the one of the whole rollouts, and the log streamed as the run
goes equals what replay reads back; the log is written beside its path and renamed when
finished, locked against a second writer, and never replaces a good log with a broken one.
"""

from __future__ import annotations

import dataclasses
import errno
import importlib
import itertools
import math

import numpy as np
import pytest

from osmc.rollout import Joiner, Rollout, RolloutError, Status, join
from sim.backends import mujoco as mujoco_backend
from sim.comparison import Accumulator, compare
from sim.log import PARTIAL_SUFFIX, LogError, LogWriter, _McapFile
from sim.replay import open_log, replay_check
from sim.runner import RunInterrupted, lean, prepare, run, stream, validate
from sim.scenarios import names

BACKENDS = ("mujoco", "analytic")


def _same(a: Rollout, b: Rollout) -> None:
    for key in ("t", "x", "u", "d", "diagnostics"):
        assert np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True), key
    assert a.channels.keys() == b.channels.keys()
    for key in a.channels:
        assert np.array_equal(a.channels[key], b.channels[key], equal_nan=True), key
    assert (a.status, a.message) == (b.status, b.message)


@pytest.mark.parametrize("name", names())
@pytest.mark.parametrize("backend", BACKENDS)
def test_pieces_join_to_the_whole_run_bit_for_bit(name, backend):
    p = prepare(name)
    duration = 25 * p.case.control_dt
    module = importlib.import_module(f"sim.backends.{backend}")
    whole = run(p, backend, duration=duration)
    pieces = list(
        module.run_chunks(p, duration=duration, seed=p.scenario.default_seed, chunk_periods=7)
    )
    assert len(pieces) == 4  # 7 + 7 + 7 + 4 periods
    for a, b in itertools.pairwise(pieces):
        assert b.t[0] == a.t[-1]
    _same(join(pieces), whole)


def test_a_run_that_stops_keeps_every_piece_up_to_the_stop():
    # The pendulum from 1e6 rad/s diverges on the analytic backend at once: the error
    # carries the last piece, and collecting joins it to the ones before.
    p = prepare("inverted-pendulum/hjb", params={"x0.x2": 50.0})
    with pytest.raises(RolloutError) as whole:
        run(p, "analytic", duration=2.0)
    r = whole.value.rollout
    assert r.status is Status.DIVERGED
    streamed = stream(p, ("analytic",), duration=2.0, chunk_seconds=0.01)["analytic"]
    _same(streamed, r)


def test_joiner_grows_past_its_capacity_and_keeps_the_arrays_without_a_copy():
    p = prepare("tora/published")
    whole = run(p, "mujoco", duration=0.5)
    pieces = list(mujoco_backend.run_chunks(p, duration=0.5, seed=0, chunk_periods=3))
    j = Joiner(capacity=5)  # far too small: doubles
    for piece in pieces:
        j.add(piece)
    joined = j.rollout()
    _same(joined, whole)
    assert not joined.x.flags.writeable and not joined.x.base.flags.writeable
    assert dataclasses.replace(joined).x.base is joined.x.base  # kept without a copy
    with pytest.raises(ValueError, match="do not join"):
        bad = Joiner()
        bad.add(pieces[0])
        bad.add(pieces[2])


@pytest.mark.parametrize(
    "name",
    ["inverted-pendulum/hjb", "tora/published", "quadrotor/published", "dubins-car/published"],
)
def test_the_comparison_fed_piece_by_piece_equals_the_whole_one(name):
    p = prepare(name)
    duration = min(p.case.duration, 2.0)
    a = run(p, "mujoco", duration=duration)
    b = run(p, "analytic", duration=duration)
    whole = compare(a, b, thresholds=1e-9, observables=p.scenario.figures)
    acc = Accumulator(thresholds=1e-9)
    rollouts = stream(
        p,
        duration=duration,
        chunk_seconds=0.05,
        on_piece=lambda backend, piece: acc.add(**{"a" if backend == "mujoco" else "b": piece}),
        keep=lean,
    )
    pieces = acc.result(p.scenario.figures, rollouts["mujoco"], rollouts["analytic"])
    assert pieces.n_shared_states == whole.n_shared_states
    assert pieces.n_shared_controls == whole.n_shared_controls
    assert pieces.signals.keys() == whole.signals.keys()
    for key, w in whole.signals.items():
        s = pieces[key]
        # max, final and the first time over are the same numbers; the RMS's sum of squares
        # is added piece by piece (a different order of the same additions).
        assert (s.max_abs, s.final) == (w.max_abs, w.final), key
        assert s.time_to_divergence == w.time_to_divergence or (
            math.isnan(s.time_to_divergence) and math.isnan(w.time_to_divergence)
        )
        assert s.rms == pytest.approx(w.rms, rel=1e-12, abs=1e-300)
    # The observables on the lean rollouts (t, x, u) equal those on the whole ones (a
    # settling time not reached in 2 s is NaN on both).
    for side in ("a", "b"):
        got, want = pieces.observables[side], whole.observables[side]
        assert got.keys() == want.keys()
        for key in want:
            assert got[key] == want[key] or (math.isnan(got[key]) and math.isnan(want[key])), key


def test_validate_of_lean_pieces_keeps_t_x_u_and_nothing_else():
    p = prepare("inverted-pendulum/hjb")
    comparison, rollouts = validate(p, duration=1.0, keep=lean)
    whole = run(p, "mujoco", duration=1.0)
    m = rollouts["mujoco"]
    assert np.array_equal(m.x, whole.x) and np.array_equal(m.u, whole.u)
    assert m.diagnostics.shape == (whole.n_intervals, 0) and m.d.shape[1] == 0
    assert m.channels == {}
    assert comparison.n_shared_states == 1001


def test_an_interrupt_stops_every_backend_at_its_last_piece(monkeypatch):
    import sim.backends.analytic as analytic

    p = prepare("inverted-pendulum/hjb")
    real = analytic.run_chunks

    def interrupted_after_two(*args, **kwargs):
        for i, piece in enumerate(real(*args, **kwargs)):
            if i == 2:
                raise KeyboardInterrupt
            yield piece

    monkeypatch.setattr(analytic, "run_chunks", interrupted_after_two)
    logged: list[tuple[str, float]] = []
    # A KeyboardInterrupt, so that a loop over runs stops too; it carries what ran.
    with pytest.raises(KeyboardInterrupt) as stop:
        stream(p, on_piece=lambda b, piece: logged.append((b, piece.t[-1])), chunk_seconds=0.5)
    assert isinstance(stop.value, RunInterrupted)
    rollouts = stop.value.rollouts
    assert rollouts["mujoco"].status is Status.INTERRUPTED
    assert rollouts["analytic"].status is Status.INTERRUPTED
    # MuJoCo made its third piece (to 1.5 s) before the analytic backend was interrupted.
    assert rollouts["mujoco"].t[-1] == pytest.approx(1.5)
    assert rollouts["analytic"].t[-1] == pytest.approx(1.0)
    assert logged[-1] == ("mujoco", pytest.approx(1.5))


def _log_run(path, p, duration=1.0, **kwargs):
    with LogWriter(path, prepared=p, seed=0, **kwargs) as w:
        comparison, rollouts = validate(p, duration=duration, on_piece=w.write_piece, keep=lean)
        w.write_comparison(comparison)
    return rollouts


def test_the_streamed_log_replays_bit_for_bit(tmp_path):
    p = prepare("dubins-car/published")  # contacts: qacc_warmstart is logged piece by piece
    path = tmp_path / "car.mcap"
    _log_run(path, p, duration=1.5)
    assert path.exists() and not path.with_name(path.name + PARTIAL_SUFFIX).exists()
    log = open_log(path)
    assert not log.warnings
    whole = run(p, "mujoco", duration=1.5)
    assert np.array_equal(log["/mujoco/qpos_qvel"].field("qpos[0]"), whole.channels["qpos"][:, 0])
    assert log["/mujoco/qacc_warmstart"].t.size == round(1.5 / p.case.control_dt)
    check = replay_check(log)
    assert check["ok"], check


def test_an_unfinished_log_never_replaces_a_good_one(tmp_path, monkeypatch):
    p = prepare("inverted-pendulum/hjb")
    path = tmp_path / "run.mcap"
    _log_run(path, p)
    good = path.read_bytes()
    real = _McapFile._write
    written = [0]

    def disk_full(self, data):
        written[0] += len(data)
        if written[0] > 200_000:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(self, data)

    monkeypatch.setattr(_McapFile, "_write", disk_full)
    with pytest.raises(LogError) as err:
        _log_run(path, p)
    message = str(err.value)
    assert str(path) in message and "No space left on device" in message
    assert PARTIAL_SUFFIX in message
    assert path.read_bytes() == good  # untouched
    partial = path.with_name(path.name + PARTIAL_SUFFIX)
    assert partial.exists()
    monkeypatch.undo()
    recovered = open_log(partial)  # readable up to its last chunk
    assert recovered.warnings and recovered["/mujoco/state"].t.size > 0


def test_a_second_writer_of_the_same_log_is_refused(tmp_path):
    pytest.importorskip("fcntl")
    p = prepare("double-integrator/smc")
    path = tmp_path / "same.mcap"
    with LogWriter(path, prepared=p, seed=0):
        with pytest.raises(LogError, match="another process is writing"):
            LogWriter(path, prepared=p, seed=0).__enter__()
    assert open_log(path)  # the first one finished


def test_a_log_path_that_is_not_a_file_is_refused_in_one_line(tmp_path, capsys):
    import os

    from sim.cli import main

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    argv = ["run", "double-integrator/smc", "--duration", "0.1", "--quiet", "--log", str(fifo)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a regular file" in err and "Traceback" not in err


def test_a_signal_inside_a_pieces_bookkeeping_waits_for_it(monkeypatch):
    """SIGTERM while a piece is being kept (between its t and x rows reaching the joined
    arrays: the race a fault-injection run once hit) is held until the piece is whole: the
    run stops with consistent rollouts, every backend interrupted."""
    import os
    import signal

    from osmc import rollout as rollout_module
    from sim import signals

    real = rollout_module.Joiner._append
    sent = []

    def append_then_signal(self, key, rows, samples, hint):
        real(self, key, rows, samples, hint)
        if key == "t" and len(sent) == 0 and self._rows["t"] > 600:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGTERM)  # delivered before x is appended

    monkeypatch.setattr(rollout_module.Joiner, "_append", append_then_signal)
    p = prepare("inverted-pendulum/hjb")
    with signals.interruptible(), pytest.raises(RunInterrupted) as stop:
        stream(p, chunk_seconds=0.5)
    assert sent and signals.exit_code() == 143
    for r in stop.value.rollouts.values():  # built at all: t and x rows agree
        assert r.status is Status.INTERRUPTED and r.x.shape[0] == r.t.shape[0]


@pytest.mark.parametrize("name", ["inverted-pendulum/hjb", "dubins-car/published"])
def test_an_interrupt_before_a_pieces_first_period_keeps_its_one_sample(name):
    """An interrupt after a piece's arrays are made and before its compiled loop has run a
    period (here from the progress callback, called there) stops the run with a piece of
    one sample: the time and state the previous piece ended at, bit for bit (a fault
    injection once logged a piece whose time was uninitialised memory). Both compiled
    loops: by address (the pendulum) and by the bindings (the car, whose loop calls
    progress every 1000 periods: pieces of 1000)."""
    prepared = prepare(name)
    periods = 1000 if name.startswith("dubins-car") else 20

    def progress(fraction):
        if fraction > 0.0:  # the second piece's start
            raise KeyboardInterrupt

    duration = 2 * periods * prepared.case.control_dt
    chunks = mujoco_backend.run_chunks(
        prepared, duration=duration, seed=0, chunk_periods=periods, progress=progress
    )
    first = next(chunks)
    with pytest.raises(RolloutError) as stop:
        next(chunks)
    piece = stop.value.rollout
    assert piece.status is Status.INTERRUPTED and piece.n_intervals == 0
    assert piece.t.tolist() == first.t[-1:].tolist()
    assert piece.x.tolist() == first.x[-1:].tolist()


def test_a_signal_while_numba_runs_is_raised_once_its_code_has_returned():
    """SIGTERM handled while numba's or llvmlite's code runs (a kernel loaded from the cache
    when a run first needs it) is not raised there, where it can leave LLVM's objects freed
    twice (a double free, a segfault): it is delivered again once the main thread is back
    in other code, within the same interruptible block."""
    import os
    import signal
    import time

    from sim import signals

    compiler = {"__name__": "numba.core.stand_in"}  # a function of numba's, as Python sees it
    exec(
        "def compile_(send):\n"
        "    send()\n"
        "    total = 0\n"
        "    for i in range(200_000):  # the handler runs in here\n"
        "        total += i\n"
        "    return total\n",
        compiler,
    )
    returned = []
    with pytest.raises(signals.Interrupted) as stop, signals.interruptible():
        returned.append(compiler["compile_"](lambda: os.kill(os.getpid(), signal.SIGTERM)))
        time.sleep(2.0)  # delivered again in here
    assert returned == [sum(range(200_000))]
    assert stop.value.signum == signal.SIGTERM and signals.exit_code() == 143


def test_a_signal_that_a_finaliser_swallows_still_stops_the_run(monkeypatch):
    """SIGTERM handled while a ``__del__`` runs raises inside it, where Python only prints
    the exception (numba runs finalisers while it loads code): inside interruptible() it is
    delivered again once the finaliser has returned, so the run stops interrupted, not
    after its whole 20 s."""
    import os
    import signal

    from osmc import simulate
    from sim import signals

    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10_000):  # its handler runs, and raises, in here
                pass

    real = simulate._piece
    sent = []

    def piece_then_finalise(*args, **kwargs):
        piece = real(*args, **kwargs)
        if not sent:  # the analytic backend's first piece (outside any deferred block)
            sent.append(True)
            Finalised()  # dropped at once: its finaliser runs here
        return piece

    monkeypatch.setattr(simulate, "_piece", piece_then_finalise)
    p = prepare("inverted-pendulum/hjb")
    with signals.interruptible(), pytest.raises(RunInterrupted) as stop:
        stream(p, chunk_seconds=0.5)
    assert sent and signals.exit_code() == 143
    for r in stop.value.rollouts.values():
        assert r.status is Status.INTERRUPTED and r.t[-1] < 20.0
