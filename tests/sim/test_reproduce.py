"""``reproduce --verify`` against the committed full run (``results/summary.json``), and
the committed report against its files.

The comparison and its tolerances, one per kind of quantity, are :mod:`sim.verify`'s
(derived there): verdicts exactly, deterministic numbers to rounding, a quick run's
statistics within the full run's spread. These tests run it as a user does and check that
it catches an edited number.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import pytest

from sim.reproduce import RESULTS
from sim.verify import verify

COMMITTED = RESULTS / "summary.json"
pytestmark = [pytest.mark.subprocess, pytest.mark.numerics]


@pytest.fixture(scope="module")
def committed():
    return json.loads(COMMITTED.read_text())


def _reproduce(*args: str) -> subprocess.CompletedProcess:
    # A subprocess, as a user runs it: the CLI chooses the OpenGL backend before mujoco is
    # first imported (pytest has imported it already, without MUJOCO_GL).
    return subprocess.run(
        [sys.executable, "-m", "sim", "reproduce", *args],
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    proc = _reproduce("--verify", "--out", str(out), "--against", str(COMMITTED), "--quiet")
    return proc, json.loads((out / "summary.json").read_text())


def test_committed_summary_is_a_full_run(committed):
    assert committed["quick"] is False
    assert set(committed) >= {"published", "figures", "twins", "ladder", "timestep", "sweeps"}


@pytest.mark.slow
def test_quick_run_verifies_against_the_committed_summary(quick, committed):
    proc, summary = quick
    assert summary["quick"] is True
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-3000:]
    assert verify(summary, committed) == []


@pytest.mark.slow
def test_verify_exits_1_with_a_table_when_a_committed_number_is_edited(tmp_path, committed):
    edited = json.loads(json.dumps(committed))
    entry = next(e for e in edited["published"]["entries"] if e["key"] == "eq2.54.k2")
    entry["ours"] *= 1.0 + 1e-6  # a thousand times the number tolerance, far below a digit
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(edited))
    proc = _reproduce("--verify", "--steps", "published", "--against", str(path), "--quiet")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    row = next(line for line in lines if line.startswith("published.eq2.54.k2.ours"))
    assert f"{entry['ours']:.12g}" in row and "number: rel 1e-09 + abs 1e-11" in row
    assert "1 quantity out of tolerance" in proc.stdout
    assert lines[-1].endswith("FAILED")


def test_every_file_the_committed_report_names_exists():
    text = (RESULTS / "README.md").read_text()
    # Markdown links and images, [text](target) with an unescaped "[" (reasons escape theirs).
    links = re.findall(r"(?<!\\)\[[^\[\]]*\]\(([^)#\s]+)\)", text)
    assert links, "the report links no figure"
    missing = [p for p in links if not (RESULTS / p).is_file()]
    assert missing == []
    from sim.report.figures import FIGURES

    for fid in FIGURES:
        assert (RESULTS / "figures" / f"{fid}.png").is_file(), fid
    assert not math.isnan(json.loads(COMMITTED.read_text())["timings"]["total"])


class _Meter:
    """A :class:`sim.reproduce.Meter` that records what it is told."""

    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def start(self, label: str) -> None:
        self.calls.append(("start", label))

    def count(self, done: int, total: int) -> None:
        self.calls.append(("count", done, total))

    def done(self, note: str = "") -> None:
        self.calls.append(("done",))


def _lines(calls: list[tuple]) -> dict[str, list[tuple[int, int]]]:
    """label -> the counts it was told, from each start to its done (or the next start)."""
    out: dict[str, list[tuple[int, int]]] = {}
    label = None
    for call in calls:
        if call[0] == "start":
            label = call[1]
            out[label] = []
        elif call[0] == "count":
            out[label].append(call[1:])
    return out


def test_the_long_steps_report_their_counts_as_they_go(tmp_path, monkeypatch):
    """The ladder, the sweeps and the robustness step (6.5 min silent on a loaded machine)
    tell the meter what they have done of what, from 0 to the whole; the sweeps and the
    robustness sweep shrunk here to a few cases."""
    from functools import partial

    import sim.monte_carlo as mc
    import sim.robustness
    from sim.reproduce import reproduce
    from sim.study.ladder import LADDER, systems

    monkeypatch.setattr(sim.robustness, "DOUBLE_INTEGRATOR", ("double-integrator/smc",))
    monkeypatch.setattr(sim.robustness, "PENDULUM", ())
    monkeypatch.setattr(sim.robustness, "FACTORS", (1.0, 1.3))
    small = partial(mc.pendulum_costs, approaches=("hjb",), backends=("analytic",))
    monkeypatch.setattr(mc, "SWEEPS", {"pendulum-costs": small})
    meter = _Meter()
    steps = ["ladder", "sweeps", "robustness"]
    reproduce(tmp_path, quick=True, executor="serial", steps=steps, meter=meter)
    lines = _lines(meter.calls)
    assert list(lines) == ["ladder", "sweeps: pendulum-costs", "robustness"]
    n_rungs = len(systems()) * len(LADDER)
    assert lines["ladder"] == [(k, n_rungs) for k in range(n_rungs + 1)]
    # Two quick realisations of one analytic approach, serially: counted case by case.
    assert lines["sweeps: pendulum-costs"] == [(0, 2), (1, 2), (2, 2)]
    # One scenario x two factors x the two quick seeds, one case at a time (serial).
    assert lines["robustness"] == [(k, 4) for k in range(5)]
    assert [c for c in meter.calls if c[0] != "count"] == [
        ("start", "ladder"),
        ("done",),
        ("start", "sweeps: pendulum-costs"),
        ("done",),
        ("start", "robustness"),
        ("done",),
    ]


def test_help_and_readme_state_the_committed_runs_time(committed):
    """reproduce --help and the README give the time of the committed full run, the
    timings its summary.json holds (the wall time of each step): to 10 %, so that a rerun
    (its timings vary from run to run) does not fail it but a stale estimate (the help
    said ~15 min for 250 s) does."""
    from sim.cli import build_parser
    from sim.reproduce import RESULTS

    total = committed["timings"]["total"]
    sub = build_parser()._subparsers._group_actions[0].choices["reproduce"]
    text = " ".join(sub.format_help().split())
    said = re.search(r"time: everything (\d+) s, --quick \d+ s, on the shared 2-core", text)
    assert said and int(said.group(1)) == pytest.approx(total, rel=0.1), text[-600:]
    readme = " ".join((RESULTS.parent / "README.md").read_text().split())
    steps = re.search(r"the main job's steps take (\d+) s", readme)
    assert steps and int(steps.group(1)) == pytest.approx(total, rel=0.1)
    assert "~15 min" not in text


def test_the_timestep_study_counts_the_runs_it_makes():
    """study_size, the total the timestep step's progress counts to, is the runs one system
    makes: the reference and one row per integrator and timestep."""
    from sim.study.timestep import INTEGRATORS, study_size, study_system, systems

    ticks = []
    result = study_system("double-integrator", quick=True, tick=lambda: ticks.append(1))
    rows = sum(len(result["runs"][i]) for i in INTEGRATORS)
    assert len(ticks) == study_size("double-integrator", quick=True) == 1 + rows
    assert rows == len(INTEGRATORS) * len(systems()["double-integrator"].quick_timesteps)


def test_a_subset_of_the_steps_says_it_wrote_no_report(tmp_path, capsys):
    """The report (README.md) needs every step: a run of some says what it wrote."""
    from sim.cli import main

    assert main(["reproduce", "--quick", "--steps", "noise", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[0] == "noise" and lines[-2].split()[0] == "total"
    assert lines[-1] == f"wrote {tmp_path / 'summary.json'} (the README once every step is in it)"
    assert not (tmp_path / "README.md").exists()
