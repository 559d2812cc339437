"""What every sub-command shares: the common options, the parameter set they describe,
output paths checked before the work starts, files written whole or not at all, JSON."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


from ..jsonable import jsonable
from ..errors import CliError
from ..files import write_atomic
from ..config import parse_value, replace_paths
from ..leg.params import Params, load_params

__all__ = ["add_common", "params_from_args", "set_overrides", "write_atomic", "jsonable",
           "say", "out_dir", "out_file", "interrupted", "HopBar",
           "CliError"]


def add_common(sp: argparse.ArgumentParser, case: bool = True, json: bool = True) -> None:
    sp.add_argument("--config", metavar="F",
                    help="parameter TOML file (default: the paper's); orbit, simulate, sweep, "
                         "map, tune, view and plot trajectory/stride/robot_map also take a "
                         "robot description (a TOML file with a [model] table, "
                         "docs/robots.md)")
    if case:
        sp.add_argument("--case", metavar="NAME", help="named case of the config (A, B, C)")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                    help="override one parameter by dotted path, e.g. control.Kv=0.3 "
                         "(angles as *_deg in degrees); repeatable")
    if json:
        sp.add_argument("--json", action="store_true", help="print JSON instead of a table")


def add_guess(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--guess", metavar="FILE",
                    help="start Newton from this touchdown state: an orbit.json, a "
                         "points.csv[:ROW] of a sweep or map (default: its last row), or a "
                         "file of 12 numbers; the start policy follows if it fails")


def guess_from_args(args):
    """The ``--guess`` state (read and checked before any work), or None."""
    spec = getattr(args, "guess", None)
    if not spec:
        return None
    from ..studies.guess import load_guess
    return load_guess(spec)


def set_overrides(items) -> dict:
    """The ``--set PATH=VALUE`` options as a mapping ``{path: value}`` (values as TOML reads
    them); the same path given twice is an error naming both values."""
    out: dict = {}
    text_of: dict = {}
    for item in items or []:
        if "=" not in item:
            raise CliError(f"--set {item!r}: expected path=value, e.g. control.Kv=0.3")
        path, text = (s.strip() for s in item.split("=", 1))
        if path in out:
            raise CliError(f"--set {path}: given twice ({text_of[path]} and {text}); allowed: "
                           f"each parameter once")
        out[path], text_of[path] = parse_value(text), text
    return out


def params_from_args(args) -> Params:
    """The parameter set of ``--config``, ``--case`` and ``--set``."""
    from ..robot.description import has_model
    config = getattr(args, "config", None)
    if has_model(config):
        # the commands that take a robot dispatch before they get here
        raise CliError(f"--config: {config!r} describes a robot ([model] table); this command "
                       f"takes the leg's parameter files only; allowed with a robot: orbit, "
                       f"simulate, sweep, map, tune, view, plot trajectory/stride/robot_map "
                       f"(docs/robots.md)")
    p = load_params(config)
    case = getattr(args, "case", None)
    if case:
        p = p.case(case)
    return replace_paths(p, set_overrides(getattr(args, "set", None)))


def out_file(value, option: str, example: str = "out.txt") -> Path:
    """An output file path, checked before the work starts: not a directory, in an existing
    writable directory (so that a bad path fails in one line, and no ``.part`` is left)."""
    path = Path(value)
    if path.is_dir():
        raise CliError(f"{option}: {str(path)!r} is a directory; allowed: a file path such as "
                       f"{str(path / example)!r}")
    parent = path.parent
    if not parent.is_dir():
        raise CliError(f"{option}: the directory {str(parent)!r} of {str(path)!r} does not "
                       f"exist; allowed: a file in an existing directory")
    _probe(parent, f".{path.name}.hopleg-write-test", option, "a file in a writable directory")
    return path


def _probe(directory: Path, name: str, option: str, allowed: str) -> None:
    """Write and remove an empty file in ``directory``: a directory that cannot take the
    output fails here, in one line naming the option, before any work."""
    probe = directory / name
    try:
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise CliError(f"{option}: cannot write into {str(directory)!r} ({e.strerror}); "
                       f"allowed: {allowed}") from None


def out_dir(value: str | None, option: str = "--out") -> Path | None:
    """An output directory, checked (and created) before the work starts, so that a bad
    path fails in one line instead of after minutes of computing."""
    if not value:
        return None
    d = Path(value)
    if d.exists() and not d.is_dir():
        raise CliError(f"{option}: {str(d)!r} exists and is not a directory; allowed: a "
                       f"directory or a new path")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CliError(f"{option}: cannot write into {str(d)!r} ({e.strerror}); allowed: a "
                       f"writable directory") from None
    _probe(d, ".hopleg-write-test", option, "a writable directory")
    return d


def say(msg: str) -> None:
    """Progress and notes go to stderr (stdout carries the result)."""
    print(msg, file=sys.stderr, flush=True)


class HopBar:
    """A tqdm bar on stderr for ``progress(done, total)`` callbacks of simulate().

    The bar stays on screen when closed (``leave=True``): its last line is the count of
    hops done, and tqdm's rate limit would otherwise skip drawing the final 100 %."""

    def __init__(self, total: int, desc: str):
        from tqdm import tqdm
        self.bar = tqdm(total=total, desc=desc, unit="hop", file=sys.stderr, leave=True,
                        dynamic_ncols=True)

    def __call__(self, done: int, total: int) -> None:
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def interrupted(command: str, out: Path | None, kept: str) -> int:
    where = f"; rerun the same command to resume from {out}" if out else \
        f" (nothing kept: pass --out DIR to keep {kept} and resume)"
    print(f"hopleg {command}: interrupted{where}", file=sys.stderr)
    return 130
