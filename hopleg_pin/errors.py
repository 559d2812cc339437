"""The CLI's user-error type, in its own module so that every sub-command raises the class
``hopleg`` catches, also when the CLI runs as ``python -m hopleg_pin.cli`` (then cli.py is
``__main__`` and a class defined there would exist twice)."""

from __future__ import annotations

__all__ = ["CliError"]


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""
