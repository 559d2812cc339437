"""The layering the package promises: imports flow one way.

    generic core  analysis, hybrid/engine.py, ground.py, config.py, robot/, errors.py,
                  files.py, jsonable.py: any robot of a TOML [model] table
    the leg       leg/: the paper's leg, one instance of the core (biped/: the running biped, another)
    its studies   studies/: the leg's orbits, sweeps, maps, tuning
    front ends    cli/, viz/, plots/, api.py
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "hopleg_pin"


def _imports(path: Path) -> set[str]:
    """Absolute names of the hopleg_pin modules ``path`` imports."""
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    # a package's __init__ resolves its relative imports against the package itself
    pkg = ".".join(parts[:-1])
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


# ------------------------------------------------------------------ the leg is one instance
#: the generic layers, as paths below hopleg_pin/ (a folder: every module in it)
GENERIC = ("analysis", "hybrid/engine.py", "hybrid/__init__.py", "ground.py", "config.py",
           "robot", "errors.py", "files.py", "jsonable.py")
#: what sits above the generic layers: the leg, the biped, their studies and the front ends
ABOVE_GENERIC = ("leg", "biped", "studies", "cli", "viz", "plots", "api")
#: what sits above the leg
ABOVE_LEG = ("studies", "cli", "viz", "plots", "api")


def _modules(*where: str) -> list[Path]:
    out = []
    for w in where:
        p = PKG / w
        out += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    return out


def _in(name: str, layers) -> bool:
    return any(name == f"hopleg_pin.{m}" or name.startswith(f"hopleg_pin.{m}.")
               for m in layers)


def test_the_generic_layers_exist_as_named():
    missing = [w for w in GENERIC if not (PKG / w).exists()]
    assert missing == []
    assert {p.name for p in (PKG / "hybrid").glob("*.py")} == {"__init__.py", "engine.py"}


def test_the_generic_layers_import_neither_the_leg_nor_what_sits_on_it():
    offenders = []
    for path in _modules(*GENERIC):
        bad = sorted(n for n in _imports(path) if _in(n, ABOVE_GENERIC))
        if bad:
            offenders.append(f"{path.relative_to(PKG)}: {bad}")
    assert offenders == []


def test_importing_the_generic_layers_loads_no_module_of_the_leg():
    """Through a package's __init__ too: every generic module imported in a fresh
    interpreter, then the hopleg_pin modules loaded."""
    mods = []
    for path in _modules(*GENERIC):
        parts = path.relative_to(PKG.parent).with_suffix("").parts
        mods.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    code = ("import sys\n" + "".join(f"import {m}\n" for m in mods) +
            "print('\\n'.join(m for m in sys.modules if m.startswith('hopleg_pin')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=PKG.parent, timeout=120)
    assert r.returncode == 0, r.stderr
    loaded = r.stdout.split()
    assert "hopleg_pin.robot.walker" in loaded          # the check saw the modules load
    assert [m for m in loaded if _in(m, ABOVE_GENERIC)] == []


def test_the_leg_imports_nothing_of_its_studies_or_the_front_ends():
    offenders = []
    for path in _modules("leg", "biped"):
        bad = sorted(n for n in _imports(path) if _in(n, ABOVE_LEG))
        if bad:
            offenders.append(f"{path.relative_to(PKG)}: {bad}")
    assert offenders == []


def test_every_import_of_the_package_names_a_module_that_exists():
    """Also the imports inside functions, which a run may not reach: none names a module
    that moved away (the leg's body, control and hybrid system moved into hopleg_pin/leg)."""
    import importlib.util

    def exists(m: str) -> bool:
        try:
            return importlib.util.find_spec(m) is not None
        except ModuleNotFoundError:   # a name in a module, not a module
            return False

    missing = []
    for path in PKG.rglob("*.py"):
        for n in _imports(path):
            # n is a module or a name in one: one of the two must exist
            if not (exists(n) or exists(n.rpartition(".")[0])):
                missing.append(f"{path.relative_to(PKG)}: {n}")
    assert missing == []
