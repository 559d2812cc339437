"""Error types shared by every layer, in a module of their own so that each sub-command
raises the class ``hopleg`` catches, also under ``python -m hopleg_pin.cli``."""

from __future__ import annotations

__all__ = ["InputError", "CliError"]


class InputError(ValueError):
    """Bad input from a user (a parameter, a file, a range): the message names the field or
    file, the value and what is allowed. The CLI prints it as one line, exit status 2;
    any other exception is a bug and keeps its traceback."""


class CliError(InputError):
    """A user error found by the command line itself (an option, an output path)."""
