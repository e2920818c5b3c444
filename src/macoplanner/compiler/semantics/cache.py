"""Spec folders → compiled devices, cached on disk by content.

A cold compile parses the specs (lark), builds the IR (pydantic), converts units (pint) and
translates every LTLf rule to a DFA: far more than the 0.5 s budget of a `check` cold start.
The compiled model is plain data (see `compiled.py`), so it is pickled under a key made of
the spec files' contents, the working folder (manual paths in reports are relative to it),
the Python version and the checker's own code (file sizes and mtimes); the entry also lists
every file the spec included, re-hashed on load. Any mismatch is a miss, never a stale hit.
The cache folder is `$MACOPLANNER_CACHE_DIR`, else `$XDG_CACHE_HOME/macoplanner`, else
`~/.cache/macoplanner`; failures to read or write it only cost speed.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.grammar.diagnostics import SpecError, UnusableInput

if TYPE_CHECKING:
    from macoplanner.compiler.semantics.plans import InputError

FORMAT = 7
_PKG = Path(__file__).resolve().parents[2]  # src/macoplanner


class UnknownDevice(UnusableInput):
    """No device of that name in the specs (`name` empty: none was named and none could be
    inferred); `located` turns it into an issue of the document that named the device."""

    def __init__(self, name: str, available: list[str],
                 specs: Sequence[str | Path] = ()) -> None:
        self.name = name
        self.available = available
        listing = ", ".join(available) or "none"
        where = f" in {', '.join(str(p) for p in specs)}" if specs else ""
        super().__init__(f"no device '{name}'{where} (devices: {listing})" if name
                         else f"which device? the specs have {listing}")

    def located(self, file: str, text: str | None,
                path: tuple[str | int, ...] = ("device",)) -> InputError:
        from macoplanner.compiler.semantics.plans import InputError, Issue, _guess

        return InputError([Issue("E102", str(self), path, _guess(self.name, self.available))],
                          file, text)


def cache_dir() -> Path:
    env = os.environ.get("MACOPLANNER_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "macoplanner"


def _code_fingerprint() -> str:
    """The code a compiled model depends on: the lowering, the LTLf engine, parser and IR."""
    h = hashlib.blake2b(digest_size=16)
    for folder, pattern in (("compiler/semantics", "*.py"), ("compiler/ltlf", "*.py"),
                            ("grammar", "*.py"), ("grammar", "*.lark"), ("ir_schema", "*.py"),
                            ("compiler", "symbols.py"), ("compiler/lint", "types.py")):
        for p in sorted((_PKG / folder).glob(pattern)):
            st = p.stat()
            h.update(f"{folder}/{p.name}:{st.st_size}:{st.st_mtime_ns};".encode())
    return h.hexdigest()


def _listing(paths: list[Path]) -> list[Path]:
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            out.extend(sorted(p.rglob("*.maco")))
        else:
            out.append(p)
    return out


def _digest(data: bytes) -> str:
    return hashlib.blake2b(data, digest_size=16).hexdigest()


def _key(files: list[Path]) -> tuple[str, dict[str, str]] | None:
    hashes: dict[str, str] = {}
    for f in files:
        try:
            hashes[str(f.resolve())] = _digest(f.read_bytes())
        except OSError:
            return None
    raw = repr((FORMAT, sys.version, os.getcwd(), _code_fingerprint(), sorted(hashes.items())))
    return _digest(raw.encode()), hashes


def _read_entry(path: Path) -> dict[str, Any] | None:
    try:
        with path.open("rb") as fh:
            entry = pickle.load(fh)
    except Exception:  # a corrupt or foreign file is a miss
        return None
    if not isinstance(entry, dict) or entry.get("format") != FORMAT:
        return None
    for f, digest in entry.get("deps", {}).items():
        try:
            if _digest(Path(f).read_bytes()) != digest:
                return None
        except OSError:
            return None
    return entry


def _write_entry(path: Path, entry: dict[str, Any]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(entry, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except OSError:
        pass


def load_devices(specs: str | Path | list[str | Path], *, only: str | None = None,
                 use_cache: bool = True) -> dict[str, CompiledDevice]:
    """Compiled devices of the spec files/folders `specs` (all, or just `only`)."""
    given = specs if isinstance(specs, list) else [specs]
    paths = [Path(p) for p in given]
    files = _listing(paths)
    keyed = _key(files) if use_cache and all(p.exists() for p in paths) else None
    entry_path = cache_dir() / f"check-{keyed[0]}.pickle" if keyed else None
    entry = _read_entry(entry_path) if entry_path is not None and entry_path.exists() else None
    if entry is not None:
        names = entry["names"]
        if only is not None and only not in names:
            raise UnknownDevice(only, names, given)
        wanted = [only] if only is not None else names
        if all(n in entry["devices"] for n in wanted):
            return {n: entry["devices"][n] for n in wanted}
    compiled, names, deps = _compile(paths, only, given)
    if entry_path is not None and keyed is not None:
        devices = dict(entry["devices"]) if entry is not None else {}
        devices.update(compiled)
        _write_entry(entry_path, {"format": FORMAT, "names": names, "devices": devices,
                                  "deps": deps})
    return compiled


def _compile(paths: list[Path], only: str | None, given: Sequence[str | Path]
             ) -> tuple[dict[str, CompiledDevice], list[str], dict[str, str]]:
    from macoplanner.compiler.semantics.compiled import CompileError, compile_device
    from macoplanner.grammar.loader import load_spec

    result = load_spec([str(p) for p in paths])
    if not result.ok:
        raise result.error()
    names = [d.name for d in result.spec.devices]
    if only is not None and only not in names:
        raise UnknownDevice(only, names, given)
    out: dict[str, CompiledDevice] = {}
    for d in result.spec.devices:
        if only is not None and d.name != only:
            continue
        try:
            out[d.name] = compile_device(d)
        except CompileError as e:
            raise SpecError(e.diagnostics, result.sources()) from None
    deps = {}
    for f in result.files:
        try:
            deps[str(Path(f).resolve())] = _digest(Path(f).read_bytes())
        except OSError:
            deps[str(Path(f).resolve())] = ""  # unreadable now: every later load misses
    return out, names, deps
