"""Files written whole or not at all: one helper for every result, store and figure that
hopleg writes, so that an interrupted run never leaves a half-written file behind."""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_atomic"]


def write_atomic(path: str | Path, data: str | bytes, *, encoding: str | None = None) -> Path:
    """Write ``data`` (text or bytes) to ``path`` through a ``.part`` file renamed over it;
    the ``.part`` file is removed if the write fails. Returns the path."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    try:
        if isinstance(data, bytes):
            tmp.write_bytes(data)
        else:
            tmp.write_text(data, encoding=encoding)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
