"""The manual audit: is every safety-relevant statement of a device's manuals kept by the spec?

A statement (`compiler.audit.extract`) is *cited* when the provenance of some item other than a
state variable covers part of it: a rule, safety clause, FSM or FSM transition, action (its
requires and effects), auto transition, mode, procedure (precondition, result, step),
parameter, control or relation. A state variable's citation says where a name comes from,
not that anything keeps the statement, so it never counts. A provenance covers its quote
where the quote is in the cited lines, else the whole cited lines.

A statement no item needs to keep is *waived* by `waive @m:L "quote" because "reason"`: the
quote must be true (E042, like every citation), the waiver must cover exactly one statement
and give a specific reason (E071), and it must not waive what is cited anyway (W072). With
`lint --audit` every statement neither cited nor waived is W070, at the manual's line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.audit.extract import Statement, extract, span_of, suggested_quote
from macoplanner.compiler.fmt.printer import quote as spec_string
from macoplanner.compiler.lint.context import Lint, location_text
from macoplanner.compiler.lint.inventory import fixed_width
from macoplanner.compiler.lint.provenance import Manuals, ManualText, normalize, provenances
from macoplanner.compiler.lint.source import Where
from macoplanner.ir_schema import model as M

# Words that say nothing about why a statement needs no rule: a reason made only of these
# ("not applicable", "no rule is needed here") is generic.
_GENERIC = frozenset({
    "a", "an", "the", "this", "that", "it", "is", "are", "be", "here", "there", "no", "not",
    "none", "n/a", "na", "nothing", "rule", "rules", "item", "needed", "need", "needs",
    "required", "necessary", "applicable", "relevant", "irrelevant", "safety", "statement",
    "waived", "waive", "covered", "elsewhere", "informational", "info", "only", "out", "of",
    "scope", "see", "above", "below", "same", "as", "modelled", "modeled", "todo", "tbd", "fixme",
    "ok", "okay", "for", "by", "in", "to", "spec"})
MIN_REASON_WORDS = 4


@dataclass
class AuditRow:
    """One manual of one device: its statements and how many are cited, waived, uncited."""

    device: str
    manual: str
    file: str
    statements: list[Statement]
    status: dict[str, str] = field(default_factory=dict)  # statement id -> cited/waived/uncited

    def count(self, status: str) -> int:
        return sum(s == status for s in self.status.values())

    @property
    def percent(self) -> float:
        n = len(self.statements)
        return 100.0 * (n - self.count("uncited")) / n if n else 100.0

    def to_json(self, listing: bool = False) -> dict[str, Any]:
        row: dict[str, Any] = {
            "device": self.device, "manual": self.manual, "file": self.file,
            "statements": len(self.statements), "cited": self.count("cited"),
            "waived": self.count("waived"), "uncited": self.count("uncited"),
            "percent": round(self.percent, 1)}
        if listing:
            row["list"] = [{"id": s.id, "kind": s.kind, "lines": [s.first, s.last],
                            "status": self.status[s.id], "text": s.text}
                           for s in self.statements]
        return row


def check_audit(lint: Lint, manuals: Manuals, report_uncited: bool) -> list[AuditRow]:
    """Audit each readable manual of the device; waivers are checked whether or not
    `report_uncited` asks for W070. Without it, a device with no waivers costs nothing."""
    device = lint.device
    if not report_uncited and not device.waivers:
        return []
    rows = []
    for m in device.manuals:
        manual = manuals.get(m.file)
        if isinstance(manual, str):
            continue  # E002, reported by the provenance check
        row = _audit(lint, m, manual)
        rows.append(row)
        if report_uncited:
            _report_uncited(lint, m, row)
    return rows


def _overlapping(statements: list[Statement], span: tuple[int, int]) -> list[Statement]:
    a, b = span
    return [s for s in statements if s.start < b and a < s.end]


def _audit(lint: Lint, m: M.Manual, manual: ManualText) -> AuditRow:
    statements = extract(manual)
    row = AuditRow(lint.device.name, m.alias, m.file, statements,
                   {s.id: "uncited" for s in statements})
    for item, p in provenances(lint.device):
        if p.manual == m.alias and not isinstance(item, M.StateVar):
            for s in _overlapping(statements, span_of(manual, p.lines, p.quote)):
                row.status[s.id] = "cited"
    waived_by: dict[str, M.Waiver] = {}
    for w in lint.device.waivers:
        p = w.provenance
        if p is None or p.manual != m.alias:
            continue
        weak = weak_reason(w.reason, p.quote or "")
        if weak:
            lint.report("E071", lint.at(w, "reason"), f"the justification is too weak: {weak}",
                        "say why no rule, clause, FSM row, procedure or parameter has to keep "
                        "this statement (what makes it harmless for a robot at this panel)")
        hits = _overlapping(statements, span_of(manual, p.lines, p.quote))
        if len(hits) != 1:
            lint.report("E071", lint.at(p, "lines"), _scope_message(hits, p),
                        "a waiver quotes one statement: a WARNING/CAUTION/DANGER/NOTE block, a "
                        "table row, or one sentence; write one waive per statement")
            continue
        (s,) = hits
        if row.status[s.id] == "cited":
            lint.report("W072", lint.at(w, "kw.waive"), f"the statement at {m.alias}:"
                        f"{_lines(s)} is cited by the spec; the waiver is not needed",
                        "remove the waive, or the citation if it does not keep the statement")
        elif s.id in waived_by:
            first = waived_by[s.id].span
            lint.report("W072", lint.at(w, "kw.waive"), f"the statement at {m.alias}:"
                        f"{_lines(s)} is already waived at {location_text(first)}",
                        "remove one of the two waivers")
        else:
            waived_by[s.id] = w
            row.status[s.id] = "waived"
    return row


def weak_reason(reason: str, quote: str) -> str | None:
    """Why a justification's reason is not one (None when it is)."""
    text = normalize(reason).lower().strip(" .;:!")
    words = text.replace(",", " ").split()
    if not words:
        return "the reason is empty"
    if text == normalize(quote).lower().strip(" .;:!"):
        return "the reason repeats the quote"
    if all(w in _GENERIC for w in words):
        return f"\"{reason}\" is a generic reason"
    if len(words) < MIN_REASON_WORDS:
        return f"a reason needs at least {MIN_REASON_WORDS} words"
    return None


def _lines(s: Statement) -> str:
    return str(s.first) if s.first == s.last else f"{s.first}-{s.last}"


def _scope_message(hits: list[Statement], p: M.Provenance) -> str:
    if not hits:
        return (f"@{p.manual}:{p.lines[0]}" + (f"-{p.lines[1]}" if p.lines[1] != p.lines[0]
                                                 else "")
                + " holds no statement the manual audit extracts; nothing to waive")
    where = ", ".join(_lines(s) for s in hits[:4]) + (", ..." if len(hits) > 4 else "")
    return (f"the waiver covers {len(hits)} statements (lines {where}); a justification "
            "covers one statement only")


def _report_uncited(lint: Lint, m: M.Manual, row: AuditRow) -> None:
    device = lint.device
    at = location_text(device.spans.get("name") or device.span)
    for s in row.statements:
        if row.status[s.id] != "uncited":
            continue
        cite = f"@{m.alias}:{_lines(s)} {spec_string(suggested_quote(s.text))}"
        lint.report("W070", Where(m.file, s.first, s.column, s.last, s.end_column),
                    f"{s.kind} statement {s.id} is not cited by device {device.name}",
                    f"cite {cite} from the item that keeps it, or justify: waive {cite} "
                    "because \"...\"", related=(f"device {device.name} at {at}",))



def render_audit(rows: list[AuditRow]) -> str:
    """`lint --audit`'s table: one line per device and manual, then the total."""
    header = ["device", "manual", "statements", "cited", "waived", "uncited", "coverage"]
    body = [[r.device, r.manual, str(len(r.statements)), str(r.count("cited")),
             str(r.count("waived")), str(r.count("uncited")), f"{r.percent:.1f}%"]
            for r in rows]
    total = sum(len(r.statements) for r in rows)
    done = total - sum(r.count("uncited") for r in rows)
    percent = 100.0 * done / total if total else 100.0
    return (fixed_width(header, body) + f"\nmanual audit: {done}/{total} statements cited or "
            f"justified ({percent:.1f}%)")
