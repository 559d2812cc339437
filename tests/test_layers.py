"""The layering the package promises: imports flow one way."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "hopleg_pin"


def _imports(path: Path) -> set[str]:
    """Absolute names of the hopleg_pin modules ``path`` imports."""
    mod = ".".join(path.relative_to(PKG.parent).with_suffix("").parts)
    pkg = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out = set()
    tree = ast.parse(path.read_text())
    typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                   and getattr(node.test, "id", "") == "TYPE_CHECKING"
                   for n in ast.walk(node)}
    for node in ast.walk(tree):
        if id(node) in typing_only:   # annotations only: no import at run time
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.add(name)
            out.update(f"{name}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {n for n in out if n.startswith("hopleg_pin")}


def test_nothing_outside_the_cli_package_imports_it():
    offenders = []
    for path in PKG.rglob("*.py"):
        if path.is_relative_to(PKG / "cli"):
            continue
        bad = [n for n in _imports(path) if n == "hopleg_pin.cli" or
               n.startswith("hopleg_pin.cli.")]
        if bad:
            offenders.append(f"{path.relative_to(PKG)}: {bad}")
    assert offenders == []


def test_analysis_imports_without_pinocchio():
    code = "import sys; sys.modules['pinocchio'] = None; import hopleg_pin.analysis"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr


def test_analysis_knows_nothing_of_the_leg():
    for path in (PKG / "analysis").rglob("*.py"):
        bad = [n for n in _imports(path) if not n.startswith("hopleg_pin.analysis")]
        assert bad == [], f"{path.name} imports {bad}"
