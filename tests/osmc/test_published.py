"""The published-numbers table: regenerated, it equals the committed results/published.json."""

from __future__ import annotations

import json
import re
from collections import Counter
from pathlib import Path

import pytest

from osmc.catalogue import collect
from osmc.published import STATUSES, Entry, judge_printed, printed_tolerance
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


# ------------------------------------------------------------ the error classes
def test_is_typo_one_digit_or_adjacent_transposition():
    from osmc.published import is_typo, typo_kind

    assert is_typo("40.0988", 40.0998)  # eq. 3.89: one digit
    assert typo_kind("40.0988", 40.0997512422418) == "one digit"
    assert typo_kind("40.0898", 40.0998) == "one digit"
    assert typo_kind("40.9098", 40.0998) == "adjacent transposition"
    assert not is_typo("40.0998", 40.0997512422418)  # rounds: a match, not a typo
    assert not is_typo("40.1088", 40.0998)  # two digits
    assert not is_typo("41.0899", 40.0998)  # two non-adjacent digits
    assert not is_typo("-40.0998", 40.0998)  # a sign is a convention's business
    assert not is_typo("400.998", 40.0998)  # a shifted point: another digit count
    assert not is_typo("1.9302", 1.931568627450975)  # eq. 3.96: 1.9316, two digits


def test_is_rounding_slip_rules():
    from osmc.published import RoundedIntermediate, is_rounding_slip, rounding_rule

    # J4's x1^4 (3.91): -22.3320 for -22.33209 (rounds to -22.3321): one unit.
    assert rounding_rule("-22.3320", -22.33209) == "one unit"
    assert rounding_rule("1.24", 1.2345) == "one unit"  # double rounding via 1.235
    assert rounding_rule("1.2340", 1.23449) == "one decimal fewer"  # 1.234 padded
    # 3.88: P11 = 2 x the 4-decimal P_bar11 = 2 x 223.1263, while 2 x 223.126256 = 446.2525.
    via = RoundedIntermediate("P_bar11", 223.126256, 4, lambda v: 2.0 * v)
    assert via.value() == pytest.approx(446.2526, abs=1e-12)
    assert rounding_rule("446.2526", 446.252512, via=via) == "rounded intermediate"
    # 3.94: 1.5 x the 4-decimal J4 -0.0407 = -0.06105, not 1.5 x -0.0406736 = -0.0610104.
    j4 = RoundedIntermediate("J4 x1x2^3", -0.0610104 / 1.5, 4, lambda v: 1.5 * v)
    assert is_rounding_slip("-0.0611", -0.0610104, via=j4)
    assert not is_rounding_slip("-22.3321", -22.33209)  # rounds: a match
    assert not is_rounding_slip("-22.3340", -22.33209)  # three units
    assert not is_rounding_slip("40.0988", 40.0998)  # ten units: a typo, not a slip
    assert not is_rounding_slip("1.9302", 1.931568627450975)  # fourteen units
    with pytest.raises(ValueError, match="not the exact value"):
        is_rounding_slip("446.2526", 446.3, via=via)  # derive(exact) must be the exact value


def test_holds_under_a_convention():
    from osmc.published import holds_under

    assert holds_under("-10", 9.999999999999895, lambda v: -v)  # Table 2.1's k1 for -phi
    assert holds_under(["-10", "175.0455"], [10.0, -175.04554], lambda v: [-x for x in v])
    assert not holds_under("10", 9.999999999999895, lambda v: -v)  # already a match
    assert not holds_under("-10", 9.4, lambda v: -v)  # -9.4 does not round to -10


def test_error_class_order_and_explain():
    from osmc.published import (
        ERROR_CLASSES,
        RoundedIntermediate,
        error_class,
        explain,
        most_serious_error,
    )

    neg = [lambda v: -v]
    assert error_class("-10", 10.0, conventions=neg) == "convention"
    assert error_class("-22.3320", -22.33209) == "rounding"  # one digit too, but a slip first
    assert error_class("40.0988", 40.0998) == "typo"
    assert error_class("18.6", 1000.0) == "thesis-error"
    assert error_class("0.1242", 0.8241102886429565) == "thesis-error"  # eq. 4.90
    with pytest.raises(ValueError, match="a match"):
        error_class("40.0998", 40.0998)
    assert most_serious_error(["convention", "typo", "rounding"]) == "typo"
    assert most_serious_error(["rounding", "thesis-error"]) == "thesis-error"
    assert ERROR_CLASSES[0] == "thesis-error"
    with pytest.raises(ValueError):
        most_serious_error(["match"])
    via = RoundedIntermediate("P_bar11", 223.126256, 4, lambda v: 2.0 * v)
    cls, why = explain("446.2526", 446.252512, via=via)
    assert cls == "rounding" and why.startswith("rounding (rounded intermediate)")
    assert "P_bar11 rounded to 4 decimals (223.1263)" in why
    assert explain("40.0988", 40.0998)[1].startswith("typo (one digit)")
    cls, why = explain("-10", 10.0, conventions={"phi -> -phi": neg[0]})
    assert cls == "convention" and "under phi -> -phi" in why
    assert explain("18.6", 1000.0) == ("thesis-error", "thesis-error")


def test_substantive_kind_phrases():
    from osmc.published import SUBSTANTIVE_KINDS, substantive_kind

    assert substantive_kind("...; thesis-error (unstable loop): max Re = 0.117") == (
        "unstable loop"
    )
    assert substantive_kind("is below 492.95, the minimum of the noise-free I1 over") == (
        "cost below the noise-free floor"
    )
    assert substantive_kind("differs beyond the printed digits") is None
    assert {"wrong equation solved", "bound not a certificate"} <= set(SUBSTANTIVE_KINDS)


def test_every_error_row_says_its_class(regenerated):
    from osmc.published import ERROR_CLASSES, READING, substantive_kind

    for e in regenerated:
        if READING in e["key"]:
            # A sensitivity row carries the status its base row's code computes under
            # another reading; its reason has reading_entry's fixed form instead.
            continue
        if e["status"] == "thesis-error":
            # A substantive error names its kind (osmc.published.SUBSTANTIVE_KINDS).
            assert substantive_kind(e["reason"]) is not None, e["key"]
        elif e["status"] in ERROR_CLASSES:
            # The clause that justifies it starts with the class: 'rounding (one unit): ...'.
            clause = re.compile(rf"\b{e['status']}( \([^)]*\))?: ")
            assert clause.search(e["reason"]), e["key"]


def test_the_error_classes_of_the_printed_slips(regenerated):
    got = {e["key"]: e for e in regenerated}
    for key, status, clause in (
        ("table2.1.k1", "convention", "convention: the printed k are for -phi"),
        ("table2.1.k2", "convention", "convention: the printed k are for -phi"),
        ("eq3.88.P", "rounding", "2 x the 4-decimal 223.1263"),
        ("eq3.89.x1x2", "typo", "typo: ours to the printed 4 decimals is 40.0998"),
        ("eq3.91.x1^4", "rounding", "rounding (one unit)"),
        ("eq3.94.x1x2^2", "rounding", "the 4-decimal J4 of 3.91 (1.5 x -0.0407 = -0.06105"),
        ("eq3.94.x2^3", "rounding", "the 4-decimal J4 of 3.91 (2 x -0.0008 = -0.0016"),
    ):
        assert got[key]["status"] == status and clause in got[key]["reason"], got[key]


def test_the_table_and_the_report_count_the_error_classes():
    from osmc.published import ERROR_CLASSES
    from sim.published import render_markdown
    from sim.report.readme import _STATUS_TEXT, SEVERITY, verdict

    assert set(SEVERITY) == set(STATUSES) == set(_STATUS_TEXT)
    # After mismatch, the error classes from the most serious: thesis-error first.
    assert SEVERITY[: 1 + len(ERROR_CLASSES)] == ("mismatch", *ERROR_CLASSES)
    rows = [
        Entry(key="a", printed=1.0, ours=1.0, status="match", reason="r", source="s"),
        Entry(key="b", printed=1.0, ours=2.0, status="typo", reason="typo: r", source="s"),
        Entry(key="c", printed=1.0, ours=2.0, status="rounding", reason="rounding: r", source="s"),
    ]
    md = render_markdown(rows)
    assert "Errors of the dissertation by class: thesis-error 0, typo 1, rounding 1, " in md
    assert "convention 0 (2 in all)." in md
    for s in STATUSES:
        assert f"- `{s}`: " in md
    assert verdict([r.as_dict() for r in rows]) == "typo"


def test_the_table_cites_sources_with_their_page():
    """published.md cites the dissertation by page (the text is not shipped; the line is
    kept in brackets): l. 2136 is Table 2.2's page, 38."""
    from sim.published import render_markdown

    row = Entry(
        key="t",
        printed=1.0,
        ours=1.0,
        status="match",
        reason="as l. 2136 says",
        source="Table 2.2, l. 2136",
    )
    md = render_markdown([row])
    assert "| Table 2.2, p. 38 (l. 2136) |" in md and "as p. 38 (l. 2136) says" in md


# ------------------------------------------------------------ sensitivity rows
def test_reading_entry_carries_the_recomputation_and_parses_back():
    from osmc.published import parse_reading, reading_entry

    base = Entry("fig9.1.x_max", 2.5, 3.2, "mismatch", "max x: read as (2, 3]", "Fig. 9.1", "m")
    alt = Entry("fig9.1.x_max", 2.5, 2.9, "figure-only", "max x: read as (2, 3]", "Fig. 9.1", "m")
    e = reading_entry(
        base,
        "sat10",
        alt,
        reading="sat(10 s); as printed elsewhere",
        base_name="sign_1ms",
        base_reading="sign, held 1 ms",
        supported="sign_1ms",
        evidence="5.6 prints sign (l. 5921)",
        detail="|difference| 0.3",
    )
    assert e.key == "fig9.1.x_max.reading.sat10"
    assert (e.printed, e.ours, e.status) == (2.5, 2.9, "figure-only")
    assert (e.source, e.unit) == ("Fig. 9.1", "m")
    assert "ours 2.9 (figure-only) vs 3.2 (mismatch) under the base reading" in e.reason
    assert parse_reading(e.key, e.reason) == {
        "base": "fig9.1.x_max",
        "reading": "sat10",
        "what": "sat(10 s); as printed elsewhere",
        "base_reading": "sign_1ms",
        "base_what": "sign, held 1 ms",
        "supported": "sign_1ms",
        "evidence": "5.6 prints sign (l. 5921)",
    }
    assert parse_reading(base.key, base.reason) is None
    with pytest.raises(ValueError, match="fixed form"):
        parse_reading(e.key, "a reason in another form")
    with pytest.raises(ValueError, match="not a recomputation"):
        reading_entry(
            base, "x", Entry("other", 1, 1, "match", "r"), reading="", base_name="b",
            base_reading="", supported="x", evidence="",
        )  # fmt: skip
    with pytest.raises(ValueError, match="lower-case token"):
        reading_entry(
            base, "Sat 10", alt, reading="", base_name="b", base_reading="", supported="b",
            evidence="",
        )  # fmt: skip


def test_every_reading_row_has_its_base_and_the_fixed_form(regenerated):
    from osmc.published import parse_reading

    by_key = {e["key"]: e for e in regenerated}
    readings = [e for e in regenerated if ".reading." in e["key"]]
    names = Counter()
    for e in readings:
        parts = parse_reading(e["key"], e["reason"])
        base = by_key[parts["base"]]  # the base row exists
        assert e["printed"] == base["printed"] and e["source"] == base["source"]
        assert parts["supported"] in (parts["reading"], parts["base_reading"], "both")
        assert re.search(r"l\. \d", parts["evidence"]), e["key"]  # the line it cites
        names[(parts["reading"], parts["base_reading"])] += 1
    assert set(names) == {
        ("continuous", "hold_1ms"),
        ("sign0_is_1", "sign0_is_0"),
        ("sat10", "sign_1ms"),
    }
    for key in ("sec2.5.3.control_period", "sec3.6.control_period"):
        assert by_key[key]["status"] == "match", by_key[key]["reason"]


def test_a_short_number_or_a_wrong_leading_digit_is_no_typo():
    from osmc.published import is_typo

    assert is_typo("40.0988", 40.0998)  # the printed slip of eq. 3.89
    assert not is_typo("5", 6.0)  # a one-digit number is another number
    assert not is_typo("12", 13.0)
    assert not is_typo("480.1", 580.1)  # the leading digit: not a slip of the pen
    assert is_typo("0.1562", 0.1582)  # zeros before the first significant digit are skipped
