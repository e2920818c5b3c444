"""The manual audit: the extractor finds exactly the safety-relevant statements of a manual,
`lint --audit` reports each one no item cites (W070) at the manual's line, and a `waive`
justifies one statement with a specific reason, never several and never for nothing."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from macoplanner.cli import main
from macoplanner.compiler.audit.extract import extract
from macoplanner.compiler.fmt.printer import format_parsed
from macoplanner.compiler.lint.checks import static_checks
from macoplanner.compiler.lint.provenance import ManualText
from macoplanner.grammar.codes import CODES
from macoplanner.grammar.loader import load_spec
from macoplanner.grammar.parser import parse_source

ROOT = Path(__file__).resolve().parent.parent

MANUAL = """\
# Pump manual

## 1. Safety

**WARNING:** Never open the valve while the pump is running;
the seal would burst.

The pump is blue. Do not touch the motor housing. It weighs 12 kg.

### 1.1 Interlocks

| No. | Condition | Forbidden action |
|---|---|---|
| IL-1 | pump running | opening the valve |
| IL-2 | valve open | pressing START |

| From | Trigger | To |
|---|---|---|
| IDLE | press START | RUNNING |

| Parameter | Unit | Nominal |
|---|---|---|
| Flow | l/min | 40 |
| Colour | -- | blue |

```
Never mind this code block: 5 s.
```

1. Press START and hold it for 1 s.
2. Check the lamp.
"""


def statements(text: str = MANUAL):
    return extract(ManualText(text.splitlines()))


def test_the_extractor_finds_blocks_rows_and_sentences() -> None:
    got = [(s.kind, s.first, s.last) for s in statements()]
    assert got == [
        ("warning", 5, 6),        # one statement for the whole block, both lines
        ("rule", 8, 8),           # "Do not touch the motor housing."
        ("limit", 8, 8),          # "It weighs 12 kg."
        ("interlock", 14, 14),    # every row of an interlock table, keyword or not
        ("interlock", 15, 15),
        ("transition", 19, 19),   # a From/To table
        ("limit", 23, 23),        # a number under the Unit column
        ("limit", 30, 30),        # a duration in a list item; the code block is skipped
    ]
    rule = statements()[1]
    assert rule.text == "Do not touch the motor housing."
    assert MANUAL.splitlines()[7][rule.column - 1:rule.end_column - 1] == rule.text


def test_statement_ids_hash_the_text_and_survive_edits_elsewhere() -> None:
    before = statements()
    after = statements("Preface line.\n\n" + MANUAL)
    assert [s.id for s in before] == [s.id for s in after]
    assert [s.first + 2 for s in before] == [s.first for s in after]
    twice = statements("Wait 5 s.\n\nWait 5 s.\n")
    assert [s.id for s in twice] == [twice[0].id, twice[0].id + "-2"]


def test_every_shipped_manual_yields_statements_of_each_kind() -> None:
    kinds: set[str] = set()
    for path in sorted((ROOT / "manuals").glob("*.md")):
        found = statements(path.read_text(encoding="utf-8"))
        assert found and found == statements(path.read_text(encoding="utf-8"))
        kinds |= {s.kind for s in found}
    assert kinds == {"warning", "caution", "note", "interlock", "transition", "rule", "limit"}


# ------------------------------------------------------------------ lint --audit

SPEC = """\
device pump {
  manual m "manual.md"
  state running: bool = false @m:8 "It weighs 12 kg."
  safety valve_closed: when running forbid toggle(VALVE, OPEN) @m:5-6 "Never open the valve"
  safety start_closed: when valve_open forbid press(START) @m:15
  state valve_open: bool = false
  control VALVE: switch {CLOSED, OPEN} @m:14
  control START: button @m:19
%s
}
"""


def audit(tmp_path: Path, extra: str = "", audit: bool = True):
    (tmp_path / "manual.md").write_text(MANUAL, encoding="utf-8")
    (tmp_path / "pump.maco").write_text(SPEC % extra, encoding="utf-8")
    result = load_spec([tmp_path / "pump.maco"])
    assert result.ok, result.diagnostics
    report = static_checks(result, audit=audit)
    return report, [(d.code, Path(d.file).name, d.line) for d in report.diagnostics
                    if d.code != "W040"]


def test_uncited_statements_are_w070_at_the_manual_line(tmp_path: Path) -> None:
    report, diags = audit(tmp_path)
    # line 8: the state's citation of "It weighs 12 kg." does not count, and the safety
    # clause's quote does not reach the other sentence of that line; 23 and 30: no citation
    assert sorted(diags) == [("W070", "manual.md", 8), ("W070", "manual.md", 8),
                             ("W070", "manual.md", 23), ("W070", "manual.md", 30)]
    (row,) = report.audit
    assert (len(row.statements), row.count("cited"), row.count("uncited")) == (8, 4, 4)
    w = next(d for d in report.diagnostics if d.code == "W070")
    assert w.related == ("device pump at " + str(tmp_path / "pump.maco") + ":1:8",)
    assert "waive @m:8 " in (w.help or "")


def test_without_audit_nothing_is_reported_and_nothing_extracted(tmp_path: Path) -> None:
    report, diags = audit(tmp_path, audit=False)
    assert diags == [] and report.audit == []


WAIVERS = """\
  waive @m:8 "Do not touch the motor housing." because "the robot has no gripper that could reach the housing"
  waive @m:8 "It weighs 12 kg." because "the weight matters for lifting, and the robot never lifts the pump"
  waive @m:23 "| Flow | l/min | 40 |" because "the flow is not shown on the panel, so no plan can depend on it"
  waive @m:30 "hold it for 1 s" because "every press of the robot lasts 1 s, the kinematics layer fixes it"
"""


def test_specific_waivers_bring_the_audit_to_100_percent(tmp_path: Path) -> None:
    report, diags = audit(tmp_path, WAIVERS)
    assert diags == []
    (row,) = report.audit
    assert (row.count("cited"), row.count("waived"), row.percent) == (4, 4, 100.0)


@pytest.mark.parametrize(("waiver", "code"), [
    ('waive @m:23 "Flow" because "n/a"', "E071"),
    ('waive @m:23 "Flow" because "not applicable, no rule needed here"', "E071"),
    ('waive @m:23 "| Flow | l/min | 40 |" because "| Flow | l/min | 40 |"', "E071"),
    ('waive @m:14-15 "opening the valve | | IL-2" because "both interlocks are kept by the '
     'hardware relay"', "E071"),
    ('waive @m:1 "Pump manual" because "a heading states nothing a robot could break"', "E071"),
    ('waive @m:14 "IL-1" because "the valve is kept closed by a hardware relay"', "W072"),
    ('waive @m:23 "Flow" because "the flow is not shown on the panel"\n'
     '  waive @m:23 "40" because "the flow is not shown on the panel at all"', "W072"),
    ('waive @m:23 "Flux" because "the flow is not shown on the panel"', "E042"),
])
def test_weak_blanket_needless_and_untrue_waivers_are_reported(tmp_path: Path, waiver: str,
                                                               code: str) -> None:
    _, diags = audit(tmp_path, "  " + waiver, audit=False)
    assert [d[0] for d in diags] == [code]
    assert diags[0][1] == "pump.maco"


def test_a_waiver_prints_back_as_written() -> None:
    text = 'device d {\n  waive @m:3-4 "a \\"b\\"" because "the robot never does this"\n}\n'
    pf = parse_source(text, "d.maco")
    assert pf.diagnostics == []
    assert format_parsed(pf) == text
    (w,) = pf.blocks[0].items
    assert (w.provenance.lines, w.provenance.quote, w.reason) == ((3, 4), 'a "b"',
                                                                  "the robot never does this")


def test_the_audit_codes_are_explained() -> None:
    for code in ("W070", "E071", "W072"):
        assert CODES[code].explanation


def test_lint_audit_prints_the_table_and_lists_statements_in_json(tmp_path: Path,
                                                                  capsys) -> None:
    audit(tmp_path)
    spec = str(tmp_path / "pump.maco")
    assert main(["lint", "--audit", "--no-semantic", spec]) == 0
    out = capsys.readouterr().out
    assert "0 errors, 5 warnings" in out  # four W070 and the W040 of valve_open
    assert "manual audit: 4/8 statements cited or justified (50.0%)" in out
    assert main(["lint", "--audit", "--no-semantic", "--fail-level", "warning", spec]) == 1
    capsys.readouterr()
    main(["lint", "--audit", "--no-semantic", "--format", "json", spec])
    doc = json.loads(capsys.readouterr().out)
    (row,) = doc["audit"]
    assert (row["statements"], row["cited"], row["uncited"], row["percent"]) == (8, 4, 4, 50.0)
    assert [s["status"] for s in row["list"]].count("uncited") == 4
    main(["lint", "--audit", "--no-semantic", "--format", "sarif", spec])
    sarif = json.loads(capsys.readouterr().out)
    assert sarif["runs"][0]["properties"]["audit"][0]["uncited"] == 4
    main(["lint", "--no-semantic", "--format", "json", spec])
    assert isinstance(json.loads(capsys.readouterr().out), list)


def test_the_shipped_specs_cite_or_justify_every_manual_statement(
        capsys: pytest.CaptureFixture[str]) -> None:
    """`lint --audit specs/`: every statement of the four manuals cited or waived, no warning."""
    assert main(["lint", "--audit", "--fail-level", "warning", str(ROOT / "specs")]) == 0
    out = capsys.readouterr().out
    assert "0 errors, 0 warnings" in out
    done = re.search(r"manual audit: (\d+)/(\d+) statements cited or justified \(100\.0%\)", out)
    assert done and done[1] == done[2] and int(done[1]) > 600, out[-300:]
