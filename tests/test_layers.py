"""The package's floors (gsmtools/__init__.py): every import of a gsmtools module, lazy ones
included, goes to the same floor or one below it."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "gsmtools"
FLOORS = (("shapes", "config", "run_digest"), ("io",), ("library", "scenes"), ("clumps", "recognition"), ("analysis",),
          ("dem",), ("report",), ("pipeline", "cli", "doctor"))
FLOOR = {name: level for level, names in enumerate(FLOORS) for name in names}


def _part(path: Path) -> str:
    """The floor name of a module file: its subpackage, or the module's own name at the top level."""
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imported_parts(path: Path) -> set[str]:
    parts = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names = [node.module or ""]
        else:
            continue
        for name in names:
            words = name.split(".")
            if words[0] == "gsmtools" and len(words) > 1:
                parts.add(words[1])
    return parts


def test_every_module_is_on_a_floor():
    modules = {_part(p) for p in PACKAGE.rglob("*.py")} - {"__init__"}
    assert modules <= set(FLOOR), f"modules on no floor: {sorted(modules - set(FLOOR))}"


def test_no_import_runs_back_up():
    upward = []
    for path in sorted(PACKAGE.rglob("*.py")):
        here = _part(path)
        if here == "__init__":
            continue
        upward += [f"{path.relative_to(PACKAGE)} imports gsmtools.{there}" for there in _imported_parts(path)
                   if there in FLOOR and FLOOR[there] > FLOOR[here]]
    assert upward == []


def test_the_checker_sees_an_upward_import(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from gsmtools.report.page import write_report\n")
    assert _imported_parts(module) == {"report"}


def test_tests_import_helpers_not_other_test_modules():
    """Shared test code lives in conftest.py files and helper modules (cli_run, dem_runs, png_checks,
    tiny_study, ...): a test module imported by another would have its tests collected twice."""
    tests = Path(__file__).resolve().parent
    found = []
    for path in sorted(tests.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            found += [f"{path.relative_to(tests)} imports {n}" for n in names if n.split(".")[-1].startswith("test_")]
    assert found == []
