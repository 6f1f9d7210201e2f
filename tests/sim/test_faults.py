"""Faults injected into real CLI runs: a signal at a random point, a full disk, a second
writer of the same log. Every run leaves a log that replay reads; none prints a traceback.
"""

from __future__ import annotations

import random
import resource
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from sim.log import PARTIAL_SUFFIX
from sim.replay import open_log, replay_check, summary

pytestmark = [pytest.mark.slow, pytest.mark.subprocess]

ROOT = Path(__file__).resolve().parents[2]
RUN = (sys.executable, "-m", "sim", "run", "inverted-pendulum/hjb", "--quiet")
TRIALS = 20


def _partial(log: Path) -> Path:
    return log.with_name(log.name + PARTIAL_SUFFIX)


def _started(proc: subprocess.Popen, log: Path, timeout: float = 60.0) -> None:
    """Wait until the run has opened its log (its imports take about 1.5 s)."""
    end = time.monotonic() + timeout
    while not _partial(log).exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "the run never opened its log"
        time.sleep(0.01)


def _start(duration: float, log: Path) -> subprocess.Popen:
    """A run of ``duration`` s logging to ``log``, its stderr captured."""
    return subprocess.Popen(
        [*RUN, "--duration", f"{duration:g}", "--log", str(log)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _trial(sig: int, delay: float, log: Path) -> tuple[int, str, float]:
    # Long enough that no run ends before its signal (2 s at most after its log opens):
    # compiled, 60 s of the pendulum take under 2 s here, 3000 s about a minute.
    proc = _start(3000, log)
    try:
        _started(proc, log)
        time.sleep(delay)
        sent = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        return proc.returncode, err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=str)
def test_a_signal_at_a_random_point_leaves_a_log_that_replays(tmp_path, sig):
    rng = random.Random(int(sig))  # the same random points every time
    delays = [rng.uniform(0.0, 2.0) for _ in range(TRIALS)]
    logs = [tmp_path / f"run{i}.mcap" for i in range(TRIALS)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_trial, [sig] * TRIALS, delays, logs))
    for delay, log, (code, err, took) in zip(delays, logs, results, strict=True):
        where = f"{signal.Signals(sig).name} {delay:.2f} s after the log opened"
        assert "Traceback" not in err, (where, err)
        if sig == signal.SIGKILL:
            assert code == -signal.SIGKILL, where
            path = log if log.exists() else _partial(log)  # killed: the unfinished file
            assert path.exists(), where
            data = open_log(path)
            assert data.status is None or path == log, where
        else:
            assert code == 128 + sig, (where, code, err)
            assert took < 10.0, where  # stopped within a piece, not at the end of the run
            assert err.count("\n") == 1 and "stopped" in err, (where, err)
            assert log.exists() and not _partial(log).exists(), where
            data = open_log(log)
            assert not data.warnings, (where, data.warnings)
            ends = {b: s["status"] for b, s in data.status["backends"].items()}
            assert data.status["status"] == "interrupted", where
            # (none when the signal came while the log was being opened: nothing ran)
            assert set(ends.values()) <= {"interrupted"}, (where, ends)
        summary(data)
        if "/mujoco/qpos_qvel" in data.channels and data["/mujoco/qpos_qvel"].t.size > 1:
            # (a run killed before its first chunk reached the disk has none to re-step)
            check = replay_check(data)
            assert check["ok"], (where, check)


def test_a_full_disk_keeps_the_good_log_and_says_where_the_partial_one_is(tmp_path):
    log = tmp_path / "run.mcap"
    first = subprocess.run([*RUN, "--duration", "5", "--log", str(log)], cwd=ROOT, timeout=300)
    assert first.returncode == 0
    good = log.read_bytes()
    limit = 200_000  # bytes a file may grow to: the second run's log is 1.9 MB

    def small_disk() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    second = subprocess.run(
        [*RUN, "--duration", "5", "--log", str(log)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=small_disk,
    )
    assert second.returncode == 1, second.stderr
    err = second.stderr
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert str(log) in err and "File too large" in err and PARTIAL_SUFFIX in err, err
    assert log.read_bytes() == good
    recovered = open_log(_partial(log))
    assert recovered["/mujoco/state"].t.size > 0


def test_a_second_run_onto_the_same_log_is_refused_before_it_simulates(tmp_path):
    pytest.importorskip("fcntl")
    log = tmp_path / "same.mcap"
    first = _start(3000, log)  # still running when the second one is refused
    try:
        _started(first, log)
        second = subprocess.run(
            [*RUN, "--duration", "3000", "--log", str(log)],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=60,  # refused at once, not after 3000 s of simulation
        )
        assert second.returncode == 1
        assert second.stderr.count("\n") == 1 and "another process is writing" in second.stderr
        first.send_signal(signal.SIGTERM)
        _, err = first.communicate(timeout=60)
        assert first.returncode == 143, err
    finally:
        if first.poll() is None:
            first.kill()
    assert open_log(log).status["status"] == "interrupted"


def test_an_interrupt_before_the_first_piece_ends_the_run_interrupted(
    tmp_path, monkeypatch, capsys
):
    # The signal came after the log opened and before either backend made a piece: no
    # rollout at all. The run must still end interrupted (it exited 0 as if completed).
    import sim.api
    from sim.cli import main
    from sim.runner import RunInterrupted

    def stopped_at_once(*args, **kwargs):
        raise RunInterrupted({})

    monkeypatch.setattr(sim.api, "validate", stopped_at_once)
    log = tmp_path / "early.mcap"
    code = main(["run", "inverted-pendulum/hjb", "--quiet", "--log", str(log)])
    err = capsys.readouterr().err
    assert code == 130  # no signal was received: the interrupt convention's code
    assert err.count("\n") == 1 and "stopped (before the first piece)" in err
    assert open_log(log).status["status"] == "interrupted"
