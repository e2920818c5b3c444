"""Provenance ℓ(i) = (manual file, span, quote): every compiled item cites its manual, truly.

An item without provenance is W040 (nested items — steps, transitions, requirements, effects —
inherit their parent's). A citation must name a declared manual (E043) that can be read (E002),
lines that exist (E041), and a quote that is in those lines after whitespace normalization
(E042); when it is not, the help says where the quote really is, or the closest line.
"""

from __future__ import annotations

import bisect
import difflib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from macoplanner.compiler.lint.context import Lint, kind_of
from macoplanner.ir_schema import model as M

TOP_LEVEL = ("states", "controls", "actions", "autos", "modes", "fsms", "procedures", "safety",
             "parameters", "relations", "rules")


def normalize(text: str) -> str:
    return " ".join(text.split())


@dataclass
class ManualText:
    """One manual's lines, and its whitespace-normalized text mapped back to lines."""

    lines: list[str]
    _flat: str | None = None
    _starts: list[int] = field(default_factory=list)

    def cited(self, first: int, last: int) -> str:
        return normalize(" ".join(self.lines[first - 1:last]))

    def index(self) -> tuple[str, list[int]]:
        """The whole manual as one normalized text, and where each line starts in it (a blank
        line starts where the next text does): quotes and audit statements are located in it."""
        if self._flat is None:
            parts, pos = [], 0
            for line in self.lines:
                self._starts.append(pos)
                n = normalize(line)
                parts.append(n)
                pos += len(n) + (1 if n else 0)
            self._flat = " ".join(p for p in parts if p)
        return self._flat, self._starts

    def locate(self, quote: str) -> tuple[int, int] | None:
        """The first and last line of the quote's first occurrence anywhere in the manual."""
        flat, starts = self.index()
        i = flat.find(quote)
        if i < 0:
            return None
        first = bisect.bisect_right(starts, i)
        last = bisect.bisect_right(starts, i + max(len(quote) - 1, 0))
        return first, last

    def closest(self, quote: str) -> tuple[int, str] | None:
        best: tuple[float, int, str] | None = None
        for i, line in enumerate(self.lines, 1):
            n = normalize(line)
            if not n:
                continue
            sm = difflib.SequenceMatcher(None, quote, n, autojunk=False)
            if best is not None and sm.real_quick_ratio() <= best[0]:
                continue
            r = sm.ratio()
            if best is None or r > best[0]:
                best = (r, i, n)
        return (best[1], best[2]) if best else None


class Manuals:
    """Manual files read once per lint run (several devices may cite one manual)."""

    def __init__(self) -> None:
        self._cache: dict[str, ManualText | str] = {}

    def get(self, path: str) -> ManualText | str:
        """The manual, or the reason it cannot be read."""
        if path not in self._cache:
            try:
                text = Path(path).read_text(encoding="utf-8")
                self._cache[path] = ManualText(text.splitlines())
            except (OSError, UnicodeDecodeError) as e:
                reason = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
                self._cache[path] = reason
        return self._cache[path]


@dataclass
class Coverage:
    """Top-level items whose provenance carries a quote found in the manual, of all."""

    verified: int = 0
    items: int = 0

    @property
    def percent(self) -> float:
        return 100.0 * self.verified / self.items if self.items else 100.0


def provenances(device: M.Device) -> Iterator[tuple[M.Item, M.Provenance]]:
    """Every citation in the device, with the item it belongs to."""
    for cat in TOP_LEVEL:
        for item in getattr(device, cat):
            yield from _own(item)
            if isinstance(item, M.Procedure):
                for p in (item.pre_provenance, item.post_provenance):
                    if p is not None:
                        yield item, p
                for s in item.steps:
                    yield from _own(s)
            elif isinstance(item, M.Fsm):
                for t in item.transitions:
                    yield from _own(t)
            elif isinstance(item, M.Control) and item.angles is not None:
                yield from _own(item.angles)
            elif isinstance(item, M.ActionRule | M.AutoTransition):
                for sub in (*getattr(item, "requires", ()), *item.effects):
                    yield from _own(sub)


def _own(item: M.Item) -> Iterator[tuple[M.Item, M.Provenance]]:
    if item.provenance is not None:
        yield item, item.provenance


def check_provenance(lint: Lint, manuals: Manuals) -> Coverage:
    aliases = {m.alias: m for m in lint.device.manuals}
    for m in lint.device.manuals:
        got = manuals.get(m.file)
        if isinstance(got, str):
            lint.report("E002", m.span, f"cannot read the manual {m.file}: {got}",
                        f"the path \"{m.path}\" is resolved against the spec file's folder")
    verified: set[int] = set()
    for item, p in provenances(lint.device):
        if _citation(lint, manuals, aliases, p) and item.provenance is p:
            verified.add(id(item))
    for waiver in lint.device.waivers:  # a justification quotes its statement just as truly
        if waiver.provenance is not None:
            _citation(lint, manuals, aliases, waiver.provenance)
    cov = Coverage()
    hint = next(iter(aliases), "manual")
    for cat in TOP_LEVEL:
        for item in getattr(lint.device, cat):
            cov.items += 1
            cov.verified += id(item) in verified
            if item.provenance is None:
                name = getattr(item, "name", None)
                label = f"{kind_of(item)} {name}" if name else f"this {kind_of(item)}"
                lint.report("W040", lint.anchor(item), f"{label} has no provenance",
                            f"cite the manual lines it comes from: @{hint}:LINE \"quote\"")
    return cov


def _citation(lint: Lint, manuals: Manuals, aliases: dict[str, M.Manual],
              p: M.Provenance) -> bool:
    """Check one citation; True when it carries a quote that is found where it says."""
    alias_at = lint.at(p, "manual")
    if p.manual not in aliases:
        lint.report("E043", alias_at, f"unknown manual alias '{p.manual}'",
                    lint.suggest(p.manual, aliases) or (
                        f"declare it: manual {p.manual} \"path/to/manual.md\""))
        return False
    manual = manuals.get(aliases[p.manual].file)
    if isinstance(manual, str):
        return False  # reported once, at the manual declaration
    first, last = p.lines
    n = len(manual.lines)
    lines_at = lint.at(p, "lines")
    if first > last:
        lint.report("E041", lines_at, f"the line span {first}-{last} is inverted",
                    "write the first line first")
        return False
    if first < 1 or last > n:
        lint.report("E041", lines_at, f"line{'s' if first != last else ''} "
                    f"{first if first == last else f'{first}-{last}'} "
                    f"{'are' if first != last else 'is'} outside {aliases[p.manual].file}",
                    f"the manual has {n} line{'s' if n != 1 else ''}")
        return False
    if p.quote is None:
        return False
    quote = normalize(p.quote)
    if quote in manual.cited(first, last):
        return True
    lint.report("E042", lint.at(p, "quote"), f"the quote is not in {aliases[p.manual].file} "
                f"line{'s' if first != last else ''} "
                f"{first if first == last else f'{first}-{last}'}", _quote_help(manual, quote,
                                                                                p.manual))
    return False


def _quote_help(manual: ManualText, quote: str, alias: str) -> str | None:
    found = manual.locate(quote) if quote else None
    if found is not None:
        a, b = found
        return f"the quote is at line{'s' if a != b else ''} " + (
            f"{a}: cite @{alias}:{a}" if a == b else f"{a}-{b}: cite @{alias}:{a}-{b}")
    close = manual.closest(quote)
    if close is None:
        return None
    line, text = close
    shown = text if len(text) <= 80 else text[:77] + "..."
    return f"the closest line is {line}: \"{shown}\""
