"""The report's sensitivity subsections (sim.report.readme), from published entries."""

from __future__ import annotations

from osmc.published import Entry, reading_entry
from sim.report.readme import item_entries, sensitivity_section


def _rows() -> list[dict]:
    f1 = Entry(
        "fig5.8.F1_max", 15.0, 26.03, "mismatch", "max F1: read as (10, 20]", "Fig. 5.8", "N"
    )
    f3 = Entry("fig5.8.F3_max", 7.5, 36.77, "mismatch", "max F3: read as (5, 10]", "Fig. 5.8", "N")
    sat = dict(
        reading="sat(mu s), mu = 10 (boundary layer 0.1; the yaw law keeps sgn)",
        base_name="sign_1ms",
        base_reading="the printed sign, held 1 ms",
        supported="sign_1ms",
        evidence="5.6 (l. 5921) prints sign",
    )
    s48 = Entry("fig4.8.s_max", 0.011, 0.01005, "figure-only", "max s", "Fig. 4.8")
    rows = [
        f1,
        f3,
        reading_entry(f1, "sat10", Entry(f1.key, 15.0, 17.21, "figure-only", "r"), **sat),
        reading_entry(f3, "sat10", Entry(f3.key, 7.5, 16.98, "mismatch", "r"), **sat),
        s48,
        reading_entry(
            s48,
            "sign0_is_1",
            Entry(s48.key, 0.011, 0.00805, "mismatch", "r"),
            reading="sign(0) = 1",
            base_name="sign0_is_0",
            base_reading="sign(0) = 0",
            supported="both",
            evidence="1.3 (l. 469) and 2.5 (l. 1177-1180)",
        ),
        Entry("sec5.9.control_period", None, [0.005, 1.0], "match", "largest difference", "§5.9"),
        Entry("eq5.6.M", 5.0, 5.0, "match", "gain"),
    ]
    return [e.as_dict() for e in rows]


def test_sensitivity_section_lists_each_reading_with_verdicts_and_the_supported_one():
    lines = sensitivity_section(_rows(), 5)
    text = "\n".join(lines)
    assert lines[0] == "### Sensitivity to choices the text leaves open (Chapter 5)"
    assert "**sat10 vs sign_1ms.**" in text
    assert "The text supports **sign_1ms**: 5.6 (l. 5921) prints sign." in text
    assert "Verdicts changed: 1 of 2." in text
    assert (
        "| base row | verdict, sign_1ms | verdict, sat10 | ours, sign_1ms | ours, sat10 |" in text
    )
    # a changed verdict in bold, an unchanged one plain, ours with the unit
    assert "| `fig5.8.F1_max` | mismatch | **figure-only** | 26.03 N | 17.21 N |" in lines
    assert "| `fig5.8.F3_max` | mismatch | mismatch | 36.77 N | 16.98 N |" in lines
    assert "sign0_is_1" not in text  # Chapter 4's row is in Chapter 4's section
    assert any(line.startswith("Summary `sec5.9.control_period` (match") for line in lines)


def test_sensitivity_section_of_chapter_4_and_of_a_chapter_without_rows():
    lines = sensitivity_section(_rows(), 4)
    assert "| `fig4.8.s_max` | figure-only | **mismatch** | 0.01005 | 0.00805 |" in lines
    assert any("The text supports **both**: 1.3 (l. 469) and 2.5" in line for line in lines)
    assert sensitivity_section(_rows(), 3) == []


def test_item_sections_keep_the_project_reading_only():
    rows = _rows()
    keys = [e["key"] for e in item_entries("fig5.8", rows)]
    assert keys == ["fig5.8.F1_max", "fig5.8.F3_max"]  # the reading rows are not the item's


def test_render_puts_each_chapter_section_after_its_tables():
    import json

    from sim.report.readme import render
    from sim.reproduce import RESULTS

    summary = json.loads((RESULTS / "summary.json").read_text())
    summary["published"]["entries"] = [
        e for e in summary["published"]["entries"] if ".reading." not in e["key"]
    ] + [e for e in _rows() if ".reading." in e["key"]]
    text = render(summary)
    ch5, ch4 = text.index("## Chapter 5"), text.index("## Chapter 4")
    s5 = text.index("### Sensitivity to choices the text leaves open (Chapter 5)")
    s4 = text.index("### Sensitivity to choices the text leaves open (Chapter 4)")
    assert ch4 < s4 < ch5 < s5 < text.index("## The MuJoCo twins")
    # the reading rows are not in Fig. 5.8's table (its verdict is the project's reading's)
    fig58 = text[text.index("### Figure 5.8") : s5]
    assert "fig5.8.F1_max.reading.sat10" not in fig58.split("### Sensitivity")[0]
