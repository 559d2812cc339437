"""``hopleg urdf``: the URDF generated from a parameter file."""

from __future__ import annotations

import sys

from .common import CliError, add_common, out_file, params_from_args, write_atomic

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    sp = sub.add_parser("urdf", help="write the URDF generated from a config")
    add_common(sp, case=False, json=False)
    sp.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    sp.set_defaults(func=run)


def run(args) -> int:
    from ..leg.body import urdf_from_body
    path = None if args.output in (None, "-") else out_file(args.output, "-o", "hopleg.urdf")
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
