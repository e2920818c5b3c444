"""`lint --summary`: the inventory of each device (|T|, |S|, |P|, |G|, rules, FSMs, controls)
and how much of it is backed by a verified manual quote."""

from __future__ import annotations

from typing import Any

from macoplanner.compiler.lint.provenance import Coverage
from macoplanner.ir_schema import model as M

COLUMNS = (("T", "T"), ("S", "S"), ("P", "P"), ("G", "G"), ("rules", "rules"),
           ("fsms", "fsms"), ("modes", "modes"), ("fsm_transitions", "transitions"),
           ("controls", "controls"), ("states", "states"), ("tests", "tests"))


def inventory(device: M.Device, coverage: Coverage) -> dict[str, Any]:
    row: dict[str, Any] = {"device": device.name, "files": list(device.files)}
    row.update(device.summary())
    row["fsms"] = len(device.fsms)
    row["provenance"] = {"verified": coverage.verified, "items": coverage.items,
                         "percent": round(coverage.percent, 1)}
    return row


def render_table(rows: list[dict[str, Any]]) -> str:
    """A fixed-width table, one device per line."""
    header = ["device", *(title for _, title in COLUMNS), "provenance"]
    body = []
    for r in rows:
        p = r["provenance"]
        body.append([r["device"], *(str(r[key]) for key, _ in COLUMNS),
                     f"{p['verified']}/{p['items']} ({p['percent']:.1f}%)"])
    return fixed_width(header, body)


def fixed_width(header: list[str], body: list[list[str]]) -> str:
    """Columns padded to their widest cell: the first left-aligned, the others right."""
    widths = [max(len(x) for x in col) for col in zip(header, *body, strict=True)]

    def line(cells: list[str]) -> str:
        first = cells[0].ljust(widths[0])
        rest = [c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return "  ".join([first, *rest]).rstrip()

    return "\n".join([line(header), *(line(b) for b in body)])
