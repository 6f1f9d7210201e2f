"""The published-numbers table: regenerated, it equals the committed results/published.json."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from osmc.published import STATUSES, Entry, collect, judge_printed, printed_tolerance
from sim.verify import format_findings, verify

pytestmark = pytest.mark.numerics

COMMITTED = Path(__file__).resolve().parents[2] / "results" / "published.json"


def _summary(entries: list[dict]) -> dict:
    counts = dict(Counter(e["status"] for e in entries))
    return {"quick": False, "published": {"entries": entries, "counts": counts}}


@pytest.fixture(scope="module")
def regenerated():
    return [e.as_dict() for e in collect()]


def test_regenerated_table_equals_committed(regenerated):
    # sim.verify's rules: every status exactly, every number to rounding (rel 1e-9 + abs
    # 1e-11, derived there: the file keeps 10 significant digits, and BLAS/LAPACK builds
    # differ in the last few bits of a Riccati solve).
    committed = json.loads(COMMITTED.read_text())["entries"]
    assert [e["key"] for e in regenerated] == [e["key"] for e in committed]
    findings = verify(_summary(regenerated), _summary(committed))
    assert findings == [], format_findings(findings)
    for new, old in zip(regenerated, committed, strict=True):
        assert new["printed"] == old["printed"], new["key"]  # typed, not computed


def test_every_entry_has_status_reason_and_source(regenerated):
    for e in regenerated:
        assert e["status"] in STATUSES
        assert e["reason"] and e["source"], e["key"]


def test_printed_tolerance_is_half_a_unit_of_the_last_digit():
    assert printed_tolerance("175.0455") == pytest.approx(5e-5)
    assert printed_tolerance("10") == pytest.approx(0.5)
    assert judge_printed("10.9545", 10.95445115)
    assert not judge_printed("10.9545", 10.9546)
    assert judge_printed(["0", "1"], [0.2, 1.4])


def test_entry_refuses_unknown_status():
    with pytest.raises(ValueError, match="status of 'k' must be one of"):
        Entry(key="k", printed=1.0, ours=1.0, status="ok", reason="r")


def test_collect_refuses_unknown_module():
    with pytest.raises(ValueError, match="unknown published module"):
        collect(["no_such_chapter"])


def test_judge_interval_fails_outside_the_reading():
    from osmc.published import judge_interval

    assert judge_interval(0.5, 0.0, 1.0) == "figure-only"
    assert judge_interval(1.5, 0.0, 1.0) == "mismatch"
    assert judge_interval(-1.0, 0.0, 1.0, fail_status="thesis-error") == "thesis-error"
    with pytest.raises(ValueError, match="fail_status"):
        judge_interval(0.5, 0.0, 1.0, fail_status="figure-only")
