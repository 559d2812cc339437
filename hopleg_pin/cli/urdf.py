"""``hopleg urdf``: the URDF generated from a parameter file."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import CliError, add_common, params_from_args, write_atomic

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    sp = sub.add_parser("urdf", help="write the URDF generated from a config")
    add_common(sp, case=False, json=False)
    sp.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    sp.set_defaults(func=run)


def _check_output(value: str) -> Path:
    path = Path(value)
    if path.is_dir():
        raise CliError(f"-o: {value!r} is a directory; allowed: a file path such as "
                       f"{str(path / 'hopleg.urdf')!r}")
    if not path.parent.is_dir():
        raise CliError(f"-o: the directory {str(path.parent)!r} of {value!r} does not exist; "
                       f"allowed: a file in an existing directory")
    return path


def run(args) -> int:
    from ..body import urdf_from_body
    path = None if args.output in (None, "-") else _check_output(args.output)
    p = params_from_args(args)
    text = urdf_from_body(p.body)
    if path is None:
        sys.stdout.write(text)
    else:
        try:
            write_atomic(path, text)
        except OSError as e:
            raise CliError(f"-o: cannot write {args.output!r} ({e.strerror})") from None
        print(f"wrote {args.output}", file=sys.stderr)
    return 0
