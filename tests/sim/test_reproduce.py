"""``reproduce --quick`` against the committed full run (``results/summary.json``), and the
committed report against its files.

What quick mode computes identically (the published numbers; every twin comparison, at
the scenarios' full durations) must equal the committed numbers to rounding. What it
shrinks is checked against what it estimates: its noise realisations are the first seeds
of the full sweeps, so each quick realisation equals the full run's; its robustness-map
cells are cells of the full map; its shorter study horizons must give the same measured
orders of convergence (within 0.3, the spread of the halving-by-halving orders of the full
study); its shorter ladder must give the same statuses and exact-twin agreement.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import pytest

from sim.reproduce import RESULTS

COMMITTED = RESULTS / "summary.json"
ROUNDING = dict(rel=1e-9, abs=1e-12)  # the same computation; libm/SIMD rounding at most


@pytest.fixture(scope="module")
def committed():
    return json.loads(COMMITTED.read_text())


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    # A subprocess, as a user runs it: the CLI chooses the OpenGL backend before mujoco is
    # first imported (pytest has imported it already, without MUJOCO_GL).
    out = tmp_path_factory.mktemp("results")
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "reproduce", "--quick", "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads((out / "summary.json").read_text())


def _close(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return a == pytest.approx(b, **ROUNDING)


def test_committed_summary_is_a_full_run(committed):
    assert committed["quick"] is False
    assert set(committed) >= {"published", "figures", "twins", "ladder", "timestep", "sweeps"}


def test_quick_published_numbers_equal_the_committed_ones(quick, committed):
    ours = {e["key"]: e for e in quick["published"]["entries"]}
    theirs = {e["key"]: e for e in committed["published"]["entries"]}
    assert ours.keys() == theirs.keys()
    for key, e in ours.items():
        assert e["status"] == theirs[key]["status"], key
        assert e["ours"] == theirs[key]["ours"], key


def test_quick_twin_comparisons_equal_the_committed_ones(quick, committed):
    assert quick["twins"].keys() == committed["twins"].keys()
    for name, t in quick["twins"].items():
        full = committed["twins"][name]["comparison"]
        for sig, d in t["comparison"]["signals"].items():
            f = full["signals"][sig]
            assert _close(d["max_abs"], f["max_abs"]), (name, sig)
            assert _close(d["final"], f["final"]), (name, sig)
            assert _close(d["time_to_divergence"], f["time_to_divergence"]), (name, sig)


def test_quick_noise_realisations_are_the_full_runs_first(quick, committed):
    q = quick["sweeps"]["tables-2.2-2.3"]["results"]
    f = committed["sweeps"]["tables-2.2-2.3"]["results"]
    for backend, rows in q.items():
        for ctrl, row in rows.items():
            for metric in ("I1", "I2"):
                values = row[metric]["table"]["values"]
                assert values == f[backend][ctrl][metric]["table"]["values"][: len(values)]
    # The pendulum costs keep statistics only: a mean of the first n realisations lies
    # within 4 standard deviations of the full mean (a 2-sample mean has sd sigma / sqrt 2:
    # 4 sigma is 5.7 of its own sd, a chance below 1e-7 under normality).
    q = quick["sweeps"]["pendulum-costs"]["results"]
    f = committed["sweeps"]["pendulum-costs"]["results"]
    for backend, rows in q.items():
        for approach, row in rows.items():
            for metric in ("I_3_73", "x1_settling"):
                full = f[backend][approach][metric]
                assert abs(row[metric]["mean"] - full["mean"]) <= 4.0 * full["std"]


def test_quick_robustness_cells_are_cells_of_the_full_maps(quick, committed):
    q = quick["sweeps"]["robustness-map"]["systems"]
    f = committed["sweeps"]["robustness-map"]["systems"]
    for name, m in q.items():
        full = f[name]
        for i, x0 in enumerate(m["initial_states"]):
            fi = full["initial_states"].index(x0)
            for j, factor in enumerate(m["factors"]):
                fj = full["factors"].index(factor)
                assert m["converged"][i][j] == full["converged"][fi][fj], (name, x0, factor)
                assert _close(m["error"][i][j], full["error"][fi][fj]), (name, x0, factor)
    cases = {(c["scenario"], c["factor"], c["seed"]): c for c in committed["robustness"]["cases"]}
    for c in quick["robustness"]["cases"]:
        full = cases[(c["scenario"], c["factor"], c["seed"])]
        assert c["status"] == full["status"]
        for k, v in c["costs"].items():
            assert _close(v, full["costs"][k]), (c["scenario"], c["factor"], c["seed"], k)


def test_quick_study_orders_and_ladder_agree_with_the_full_run(quick, committed):
    # The pendulum's orders (RK4 about 4, Euler 1; the double integrator's RK4 is exact to
    # rounding and has none) from the quick horizon equal the full study's.
    for integ in ("Euler", "implicitfast", "RK4"):
        q = quick["timestep"]["systems"]["inverted-pendulum"]["orders"][integ]["replay"]["max"]
        f = committed["timestep"]["systems"]["inverted-pendulum"]["orders"][integ]["replay"]["max"]
        assert abs(q["order"] - f["order"]) <= 0.3, (integ, q["order"], f["order"])
    for system, s in quick["ladder"]["systems"].items():
        full = committed["ladder"]["systems"][system]
        assert [r["rung"] for r in s["rungs"]] == [r["rung"] for r in full["rungs"]]
        for r, fr in zip(s["rungs"], full["rungs"], strict=True):
            assert r.get("status") == fr.get("status"), (system, r["rung"])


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
