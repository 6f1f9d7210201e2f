"""sim.verify's tolerances on the cases that set them: what differed between an AVX2 and an
AVX-512 machine passes; a change a thousand times larger than rounding does not; verdicts
are exact. The committed summary is the oracle (compared with itself, then edited)."""

from __future__ import annotations

import copy
import json
import math
import re

import numpy as np
import pytest

from sim.reproduce import RESULTS
from sim.verify import TOLERANCES, format_findings, verify

pytestmark = pytest.mark.numerics


@pytest.fixture(scope="module")
def committed():
    return json.loads((RESULTS / "summary.json").read_text())


@pytest.fixture
def edited(committed):
    return copy.deepcopy(committed)


def _entry(summary, key):
    return next(e for e in summary["published"]["entries"] if e["key"] == key)


def _cell(summary, system="tora/corrected"):
    return summary["sweeps"]["robustness-map"]["systems"][system]


def test_the_committed_summary_verifies_against_itself(committed):
    assert verify(committed, committed) == []


def test_what_differed_across_cpus_is_within_tolerance(edited, committed):
    # The three values that differed between an AVX2 and an AVX-512 machine: a round-off-
    # level number (2.25e-13 vs 2.18e-14), a noise cost in its last bit, a TORA map cell
    # (0.0610814 vs 0.0610864).
    _entry(edited, "fig2.6.osmc_minus_optimal_x1_before_2s")["ours"] = 2.18e-14
    costs = edited["sweeps"]["tables-2.2-2.3"]["results"]["analytic"]["smc"]["I1"]["table"]
    costs["values"][0] = float.fromhex(float.hex(costs["values"][0]))  # same bits
    costs["values"][1] *= 1.0 + 2.2e-16
    cell = _cell(edited)
    cell["error"][0][0] *= 0.0610864 / 0.0610814
    assert verify(edited, committed) == []


@pytest.mark.parametrize(
    ("key", "factor", "caught"),
    [
        ("eq2.54.k2", 1.0 + 1e-10, False),  # below rel 1e-9: rounding
        ("eq2.54.k2", 1.0 + 1e-6, True),  # 1000x rounding, below the printed digits
        ("table2.1.c2", 1.0 + 1e-6, True),
    ],
)
def test_a_deterministic_number_is_compared_to_rounding(edited, committed, key, factor, caught):
    _entry(edited, key)["ours"] *= factor
    findings = verify(edited, committed)
    assert [f.path for f in findings] == ([f"published.{key}.ours"] if caught else [])


def test_round_off_level_values_agree_below_1e_11_and_not_above(edited, committed):
    key = "fig2.6.osmc_minus_optimal_x1_before_2s"
    _entry(edited, key)["ours"] = 9e-12
    assert verify(edited, committed) == []
    _entry(edited, key)["ours"] = 3e-11
    assert [f.path for f in verify(edited, committed)] == [f"published.{key}.ours"]


def test_a_verdict_is_compared_exactly(edited, committed):
    e = _entry(edited, "eq2.54.k1")
    e["status"] = "mismatch" if e["status"] != "mismatch" else "match"
    findings = verify(edited, committed)
    assert [f.path for f in findings] == ["published.eq2.54.k1.status"]
    assert findings[0].rule == "verdict: exact"


def test_a_map_cell_within_its_chattering_spread_passes_and_beyond_fails(edited, committed):
    cell = _cell(edited)
    cell["error"][0][0] *= 1.005  # half the tolerance (10 x the 1-3 ulp spread)
    assert verify(edited, committed) == []
    cell["error"][0][0] *= 1.02
    assert [f.rule for f in verify(edited, committed)] == ["map-cell: rel 0.01"]


def test_a_map_verdict_flip_is_caught_unless_the_error_is_at_the_boundary(edited, committed):
    cell = _cell(edited)
    assert cell["converged"][0][0] is True and cell["error"][0][0] < 0.5
    cell["converged"][0][0] = False
    assert [f.path.rsplit(".", 1)[-1] for f in verify(edited, committed)] == ["converged"]
    # An error within the tolerance of 1 may fall either side of the criterion.
    for system in (edited, committed):
        _cell(system)["error"][0][0] = 1.0
    assert verify(edited, committed) == []


def test_a_quick_statistic_is_judged_by_the_full_runs_spread(committed):
    quick = {"quick": True, "sweeps": copy.deepcopy(committed["sweeps"])}
    row = quick["sweeps"]["pendulum-costs"]["results"]["analytic"]["hjb"]["I_3_73"]
    full = committed["sweeps"]["pendulum-costs"]["results"]["analytic"]["hjb"]["I_3_73"]
    row["mean"] = full["mean"] + 3.9 * full["std"]
    assert verify(quick, committed) == []
    row["mean"] = full["mean"] + 4.1 * full["std"]
    assert [f.rule for f in verify(quick, committed)] == ["statistic: 4 std of the full run"]


def test_a_missing_entry_is_a_finding(edited, committed):
    key = edited["published"]["entries"].pop()["key"]
    findings = verify(edited, committed)
    assert [(f.path, f.committed) for f in findings] == [("published (missing)", [key])]


def test_the_table_names_quantity_values_and_rule(edited, committed):
    _entry(edited, "eq2.54.k2")["ours"] = 11.5
    text = format_findings(verify(edited, committed))
    header, rule, row, count = text.splitlines()
    assert header.split() == ["quantity", "ours", "committed", "tolerance"]
    assert set(rule.replace(" ", "")) == {"-"}
    assert row.split()[:3] == [
        "published.eq2.54.k2.ours",
        "11.5",
        f"{_entry(committed, 'eq2.54.k2')['ours']:.12g}",
    ]
    assert count == "1 quantity out of tolerance"
    assert format_findings([]) == "every quantity within its tolerance"


def test_a_committed_quick_run_is_refused(committed):
    with pytest.raises(ValueError, match="committed must be a full run"):
        verify(committed, {**committed, "quick": True})


def test_tolerances_are_stated_for_every_kind():
    assert TOLERANCES["verdict"].describe() == "exact"
    assert TOLERANCES["number"].holds(1.0, 1.0 + 5e-10)
    assert not TOLERANCES["number"].holds(1.0, 1.0 + 2e-9)
    assert TOLERANCES["number"].holds(float("nan"), float("nan"))
    assert not TOLERANCES["number"].holds(float("inf"), 1e308)


def test_a_message_compares_its_words_exactly_and_its_numbers_by_tolerance(edited, committed):
    backend = edited["twins"]["quadrotor/nonnegative-thrust"]["comparison"]["backends"]["mujoco"]
    message = backend["message"]
    first = re.search(r"x=\[([^,\]]+),", message).group(1)  # the state's first value
    assert "t=6.467 s" in message
    nudged = repr(float(np.nextafter(float(first), math.inf)))  # the next double up
    backend["message"] = message.replace(f"x=[{first},", f"x=[{nudged},")
    assert backend["message"] != message
    assert verify(edited, committed) == []  # the last digit of a repr: rounding
    backend["message"] = message.replace("t=6.467 s", "t=6.468 s")  # a sample later
    assert [f.path.rsplit(".", 1)[-1] for f in verify(edited, committed)] == ["message"]
    backend["message"] = message.replace("left", "right")
    assert [f.path.rsplit(".", 1)[-1] for f in verify(edited, committed)] == ["message"]
