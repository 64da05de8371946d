"""What parsing the Snakefile and starting the MPI driver load: no OpenCV, matplotlib or torch.

Snakemake imports the modules of ``workflow/rules/common.smk`` whenever it parses the
Snakefile (every invocation, and every job on a cluster), and ``mpirun`` starts the DEM
driver on every rank; the heavy libraries belong to the rules that draw or recognise.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("cv2", "matplotlib", "torch")


def _loaded_by(imports: list[str]) -> list[str]:
    code = "\n".join(imports) + f"\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    return out.stdout.split()


def test_parsing_the_snakefile_loads_no_heavy_library():
    text = (ROOT / "workflow/rules/common.smk").read_text()
    imports = re.findall(r"(?m)^from gsmtools[\w.]* import (?:\([^)]*\)|.+$)", text)  # one line, or (...) over several
    assert len(imports) >= 5  # the test follows the file: it must find its gsmtools imports
    assert _loaded_by(imports) == []


def test_the_mpi_driver_loads_no_heavy_library():
    assert _loaded_by(["import gsmtools.dem.driver"]) == []


def test_importing_the_rules_glue_loads_no_heavy_library():
    """gsmtools.pipeline (one function per rule) imports each drawing or image module in the function
    that uses it, so a rule, or the CLI, loads matplotlib or OpenCV only when it draws or reads images."""
    assert _loaded_by(["import gsmtools.pipeline"]) == []


def test_the_mpi_driver_help_loads_no_heavy_library():
    code = ("import runpy, sys\nsys.argv = ['driver', '--help']\ntry:\n    runpy.run_module('gsmtools.dem.driver', "
            "run_name='__main__')\nexcept SystemExit:\n    pass\nprint(' '.join(m for m in ('cv2', 'matplotlib', "
            "'torch') if m in sys.modules), file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert "usage" in out.stdout and out.stderr.split() == []
