"""`gsm doctor` is green on a complete install and names the fix when a part is missing."""

import subprocess
import sys

from gsmtools.doctor import Check, _module_version, report


def test_doctor_green_here():
    out = subprocess.run([sys.executable, "-m", "gsmtools.cli", "doctor"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    for name in ("python", "lammps", "mpi", "torch", "opencv", "h5py", "snakemake"):
        assert f"[  ok] {name}" in out.stdout


def test_missing_module_fails_with_fix():
    check = _module_version("no_such_module_xyz")
    assert not check.ok and "pip install" in check.fix
    text, rc = report([Check("python", True, "3.11"), check])
    assert rc == 1 and "fix:" in text and "1 check(s) failed: no_such_module_xyz" in text
