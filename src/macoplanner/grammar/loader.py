"""Spec files and folders → one `Spec` (all devices), following includes.

A folder holds several devices; a device may span several files (`device X { ... }` blocks with
the same name are merged, and `include "file.maco"` pulls in more blocks of the same device).
Manual paths resolve against the folder of the spec file that declares them.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from macoplanner.grammar.build import DeviceBlock
from macoplanner.grammar.diagnostics import Diagnostic, SpecError
from macoplanner.grammar.parser import ParsedFile, parse_source
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M

_CATEGORIES: dict[type, str] = {
    M.StateVar: "states", M.Control: "controls", M.ActionRule: "actions",
    M.AutoTransition: "autos", M.Mode: "modes", M.Fsm: "fsms", M.Procedure: "procedures",
    M.SafetyClause: "safety", M.Parameter: "parameters", M.Relation: "relations",
    M.Rule: "rules", M.SpecTest: "tests", M.Waiver: "waivers",
}


@dataclass
class LoadResult:
    spec: M.Spec
    diagnostics: list[Diagnostic]
    files: dict[str, ParsedFile] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not any(d.severity == "error" for d in self.diagnostics)

    def sources(self) -> dict[str, str]:
        return {f: pf.text for f, pf in self.files.items()}

    def error(self) -> SpecError:
        """Why a load that is not `ok` cannot be used: its errors, with their sources."""
        return SpecError([d for d in self.diagnostics if d.severity == "error"], self.sources())


def display_path(p: Path | str) -> str:
    """Paths as users see them: relative to the working folder when inside it."""
    p = Path(p)
    try:
        rel = os.path.relpath(p)
    except ValueError:
        return str(p)
    return rel if not rel.startswith("..") else str(p)


def spec_files(paths: Iterable[str | Path]) -> tuple[list[str], list[Diagnostic]]:
    """Expand folders into their `*.maco` files (sorted, recursive)."""
    out: list[str] = []
    diags: list[Diagnostic] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            out.extend(display_path(f) for f in sorted(p.rglob("*.maco")))
        elif p.is_file():
            out.append(display_path(p))
        else:
            diags.append(Diagnostic(str(raw), 1, 1, 1, 1, "error", "E002",
                                    f"no such file or folder: {raw}"))
    return list(dict.fromkeys(out)), diags


def read_text(path: str) -> tuple[str | None, Diagnostic | None]:
    try:
        return Path(path).read_text(encoding="utf-8"), None
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        return None, Diagnostic(path, 1, 1, 1, 1, "error", "E002",
                                f"cannot read {path}: {reason}")


def load_spec(paths: Sequence[str | Path]) -> LoadResult:
    """Parse every spec file reachable from `paths` and build the IR of each device."""
    files, diags = spec_files(paths)
    parsed: dict[str, ParsedFile] = {}
    included_by: dict[str, tuple[str, Any]] = {}  # file -> (device, include span)
    queue = list(files)
    while queue:
        f = queue.pop(0)
        if f in parsed:
            continue
        text, err = read_text(f)
        if err:
            if f in included_by:
                _, span = included_by[f]
                err = Diagnostic(span.file, span.line, span.column, span.end_line,
                                 span.end_column, "error", "E003", f"cannot include {f}: "
                                 f"{err.message.split(': ', 1)[-1]}")
            diags.append(err)
            continue
        pf = parse_source(text, f)
        parsed[f] = pf
        diags.extend(pf.diagnostics)
        for block in pf.blocks:
            for item in block.items:
                if isinstance(item, tuple) and item[0] == "include":
                    target = display_path(Path(f).parent / item[1])
                    if target == f:
                        s = item[2]
                        diags.append(Diagnostic(f, s.line, s.column, s.end_line, s.end_column,
                                                "error", "E003", "a file cannot include itself"))
                        continue
                    included_by.setdefault(target, (block.name, item[2]))
                    queue.append(target)

    blocks: dict[str, list[tuple[str, DeviceBlock]]] = {}
    for f, pf in parsed.items():
        for block in pf.blocks:
            if f in included_by and included_by[f][0] != block.name:
                dev, s = included_by[f]
                diags.append(Diagnostic(
                    f, block.span.line, block.span.column, block.span.line,
                    block.span.column + 6, "error", "E003",
                    f"included from device '{dev}' but declares device '{block.name}'",
                    f"an included file holds blocks of the including device '{dev}'"))
            blocks.setdefault(block.name, []).append((f, block))

    devices = [_merge(name, parts) for name, parts in blocks.items()]
    return LoadResult(M.Spec(devices=tuple(devices)), diags, parsed)


def _merge(name: str, parts: list[tuple[str, DeviceBlock]]) -> M.Device:
    cats: dict[str, list[Any]] = {v: [] for v in _CATEGORIES.values()}
    manuals: list[M.Manual] = []
    title: str | None = None
    for f, block in parts:
        for item in block.items:
            if isinstance(item, M.Manual):
                resolved = display_path(Path(f).parent / item.path)
                manuals.append(item.model_copy(update={"file": resolved}))
            elif isinstance(item, tuple):
                if item[0] == "title" and title is None:
                    title = item[1]
            else:
                cats[_CATEGORIES[type(item)]].append(item)
    cats["safety"] += [k for a in cats["actions"] for k in only_when_clauses(a)]
    by_alias = {m.alias: m.file for m in manuals}
    for key, items in cats.items():
        cats[key] = [_resolve_provenance(i, by_alias) for i in items]
    first = parts[0][1]
    return M.Device(
        name=name, title=title, files=tuple(dict.fromkeys(f for f, _ in parts)),
        manuals=tuple(manuals), span=first.span, spans={"name": first.name_span},
        **{k: tuple(v) for k, v in cats.items()},
    )


def only_when_clauses(action: M.ActionRule) -> list[M.SafetyClause]:
    """`only when C` on an action is the safety clause `when !C forbid PATTERN`: one meaning
    for every consumer (checker, reference, PDDL, lint), printed back inside the action."""
    p = action.pattern
    t = p.target
    parts = [p.primitive, t.name if isinstance(t, X.TargetName) else
             t.control_kind if isinstance(t, X.TargetKind) else "any"]
    if isinstance(p.value, X.Ref):
        parts.append(p.value.name)
    name = "_".join(parts) + "_only_when"
    return [M.SafetyClause(name=name if i == 0 else f"{name}_{i + 1}",
                           trigger=X.Not(arg=r.condition, span=r.condition.span),
                           forbid=(p,), from_action=True, span=r.span, provenance=r.provenance)
            for i, r in enumerate(action.only_when)]


def _resolve_provenance(obj: Any, manuals: dict[str, str]) -> Any:
    """Fill `Provenance.file` from the device's manual declarations, recursively."""
    if isinstance(obj, M.Provenance):
        return obj.model_copy(update={"file": manuals.get(obj.manual, "")})
    if isinstance(obj, M.Item | M.Guard) or type(obj).__module__ == M.__name__:
        updates = {}
        for fname in type(obj).model_fields:
            val = getattr(obj, fname)
            new = _resolve_provenance(val, manuals)
            if new is not val:
                updates[fname] = new
        return obj.model_copy(update=updates) if updates else obj
    if isinstance(obj, tuple):
        new_t = tuple(_resolve_provenance(v, manuals) for v in obj)
        return new_t if any(a is not b for a, b in zip(new_t, obj, strict=True)) else obj
    return obj


def iter_items(device: M.Device) -> Iterable[M.Item]:
    """Every item of the device that can carry provenance, nested steps included."""
    for cat in _CATEGORIES.values():
        for item in getattr(device, cat):
            yield item
            if isinstance(item, M.Procedure):
                yield from item.steps
            elif isinstance(item, M.Fsm):
                yield from item.transitions
            elif isinstance(item, M.ActionRule):
                yield from item.requires
