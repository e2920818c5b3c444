"""What the `export pddl` and `reach` verbs share: loading specs and tasks with precise errors.

Every problem with the input is raised as the checker's own `InputError` or `SpecError`
(compiler-style diagnostics `file:line:col: error[E1xx]: message`, a did-you-mean where one
helps), so a bad spec or task reads the same here as in `macoplanner check`.
"""

from __future__ import annotations

from typing import Any

from macoplanner.compiler.semantics.plans import InputError, Issue


def usage(message: str, code: str = "E101", file: str = "<command line>") -> InputError:
    return InputError([Issue(code, message)], file)


def device(specs: list[str], name: str, *, where: tuple[str, str | None] | None = None,
           use_cache: bool = True) -> Any:
    """The device handle (`loading.DeviceHandle`); `where` = (file, text) of the document
    that named the device, for the error location."""
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.compiler.semantics.cache import UnknownDevice

    try:
        return load_device(specs, name, use_cache=use_cache)
    except UnknownDevice as e:
        file, text = where or ("<command line>", None)
        raise e.located(file, text, ("device",) if where else ()) from None


def resolve(handle: Any, initial_state: dict[str, Any], goal: Any, file: str | None,
            text: str | None) -> Any:
    from macoplanner.compiler.pddl.task import resolve as _resolve

    try:
        return _resolve(handle.linked, initial_state, goal)
    except InputError as e:
        raise e.located(file or "<task>", text) from None


def load(specs: list[str], task_path: str | None, device_name: str | None = None, *,
         use_cache: bool = True) -> tuple[Any, Any]:
    """(device handle, resolved task) for `task_path` (None: the spec's defaults, goal only
    `finished`) on `device_name` (None: the device the task names; else it must match)."""
    from macoplanner.compiler.pddl.task import load_task

    initial: dict[str, Any] = {}
    goal = None
    where: tuple[str, str | None] | None = None
    task_text = None
    if task_path:
        loaded, task_text = load_task(task_path)
        where = (task_path, task_text)
        if device_name is None:
            device_name = loaded.device
        elif loaded.device != device_name:
            raise InputError([Issue(
                "E102", f"the task is for device '{loaded.device}', but --device says "
                f"'{device_name}'", ("device",))], task_path, task_text)
        initial, goal = dict(loaded.initial_state), loaded.goal
    if device_name is None:
        raise usage("no device: give a task or a device name")
    handle = device(specs, device_name, where=where, use_cache=use_cache)
    return handle, resolve(handle, initial, goal, task_path, task_text)
