"""Every benchmark script under bench/ imports and answers --help, and every name it imports
exists: a moved function breaks a bench here at once instead of in the next measuring session."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

BENCH = Path(__file__).parents[2] / "bench"
MODULES = ("bench_io.py", "packed_start.py", "variant_runs.py")  # imported by the scripts, no command line of their own
SCRIPTS = sorted(p.name for p in BENCH.glob("*.py") if p.name not in MODULES)

# Scripts import their MPI-bound names lazily, inside main(); this finds every absolute
# `from X import a, b` anywhere in the file and checks that X has a and b (or submodules X.a, X.b).
CHECK_IMPORTS = textwrap.dedent("""
    import ast, importlib, sys
    tree = ast.parse(open(sys.argv[1]).read())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            module = importlib.import_module(node.module)
            for alias in node.names:
                if not hasattr(module, alias.name):  # a submodule: from gsmtools.dem import lammps_env
                    importlib.import_module(f"{node.module}.{alias.name}")
""")


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=120, cwd=BENCH)


def test_there_are_benchmarks():
    assert "quasi_static.py" in SCRIPTS and "clump_mechanics.py" in SCRIPTS


@pytest.mark.parametrize("script", SCRIPTS)
def test_bench_script_shows_its_usage_and_every_name_it_imports_exists(script):
    names = run("-c", CHECK_IMPORTS, script)
    assert names.returncode == 0, names.stderr[-2000:]
    usage = run(script, "--help")
    assert usage.returncode == 0, usage.stderr[-2000:]
    assert "usage:" in usage.stdout
