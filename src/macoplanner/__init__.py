"""macoplanner: compile equipment manuals into verified robot plans."""

__version__ = "0.1.0"
