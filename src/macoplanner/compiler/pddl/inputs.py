"""What the `export pddl` and `reach` verbs share: loading specs and tasks with precise errors.

Every problem with the input becomes an `Unusable` carrying compiler-style diagnostics
(`file:line:col: error[E1xx]: message`, a did-you-mean where one helps) — exit 2, never a
traceback. The checker's own loaders and diagnostics are used, so a bad spec or task reads the
same here as in `macoplanner check`.
"""

from __future__ import annotations

import sys
from typing import Any


class Unusable(Exception):
    """Input that cannot be used (exit 2); `error` is an InputError or a SpecLoadError."""

    def __init__(self, error: Exception) -> None:
        super().__init__(str(error))
        self.error = error


def usage(message: str, code: str = "E101", file: str = "<command line>") -> Unusable:
    from macoplanner.compiler.semantics.plans import InputError, Issue

    return Unusable(InputError([Issue(code, message)], file))


def device(specs: list[str], name: str, *, where: tuple[str, str | None] | None = None,
           use_cache: bool = True) -> Any:
    """The device handle (`loading.DeviceHandle`); `where` = (file, text) of the document
    that named the device, for the error location."""
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.compiler.semantics.cache import SpecLoadError, UnknownDevice
    from macoplanner.compiler.semantics.plans import InputError, Issue, _guess

    try:
        return load_device(specs, name, use_cache=use_cache)
    except SpecLoadError as e:
        raise Unusable(e) from None
    except UnknownDevice as e:
        listing = ", ".join(e.available) or "none"
        issue = Issue("E102", f"no device '{e.name}' in {', '.join(specs)} (devices: {listing})",
                      ("device",) if where else (), _guess(e.name, e.available))
        file, text = where or ("<command line>", None)
        raise Unusable(InputError([issue], file, text)) from None


def task(path: str) -> tuple[Any, str]:
    from macoplanner.compiler.pddl.task import load_task
    from macoplanner.compiler.semantics.plans import InputError

    try:
        return load_task(path)
    except InputError as e:
        raise Unusable(e) from None


def resolve(handle: Any, initial_state: dict[str, Any], goal: Any, file: str | None,
            text: str | None) -> Any:
    from macoplanner.compiler.pddl.task import resolve as _resolve
    from macoplanner.compiler.semantics.plans import InputError

    try:
        return _resolve(handle.linked, initial_state, goal)
    except InputError as e:
        raise Unusable(e.located(file or "<task>", text)) from None


def load(specs: list[str], task_path: str | None, device_name: str | None = None, *,
         use_cache: bool = True) -> tuple[Any, Any]:
    """(device handle, resolved task) for `task_path` (None: the spec's defaults, goal only
    `finished`) on `device_name` (None: the device the task names; else it must match)."""
    initial: dict[str, Any] = {}
    goal = None
    where: tuple[str, str | None] | None = None
    task_text = None
    if task_path:
        loaded, task_text = task(task_path)
        where = (task_path, task_text)
        if device_name is None:
            device_name = loaded.device
        elif loaded.device != device_name:
            from macoplanner.compiler.semantics.plans import InputError, Issue

            raise Unusable(InputError([Issue(
                "E102", f"the task is for device '{loaded.device}', but --device says "
                f"'{device_name}'", ("device",))], task_path, task_text))
        initial, goal = dict(loaded.initial_state), loaded.goal
    if device_name is None:
        raise usage("no device: give a task or a device name")
    handle = device(specs, device_name, where=where, use_cache=use_cache)
    return handle, resolve(handle, initial, goal, task_path, task_text)


def print_unusable(e: Unusable, fmt: str) -> None:
    from macoplanner.compiler.semantics.cache import SpecLoadError
    from macoplanner.grammar.diagnostics import render_human, render_json

    err = e.error
    if isinstance(err, SpecLoadError):
        diags, sources = err.diagnostics, err.sources
    else:
        diags = err.diagnostics()  # type: ignore[attr-defined]
        text = getattr(err, "text", None)
        file = getattr(err, "file", None)
        sources = {file: text} if file and text else {}
    sys.stderr.write(render_human(diags, sources) + "\n")
    if fmt == "json":
        sys.stdout.write(render_json(diags) + "\n")


def internal_error(e: BaseException) -> int:
    import traceback

    print(f"internal error: {type(e).__name__}: {e}", file=sys.stderr)
    print("this is a bug in macoplanner; no answer is given; details follow", file=sys.stderr)
    traceback.print_exc(file=sys.stderr)
    return 3
