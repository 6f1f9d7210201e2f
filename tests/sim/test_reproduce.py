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
