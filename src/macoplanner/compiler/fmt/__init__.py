"""`macoplanner fmt`: canonical layout of spec files, comments and item order kept."""

from macoplanner.compiler.fmt.printer import format_device, format_parsed, format_spec

__all__ = ["format_device", "format_parsed", "format_spec"]
