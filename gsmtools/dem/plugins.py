"""The project's compiled LAMMPS plugin: built once per LAMMPS wheel and compiler, then cached.

The sources in ``gsmtools/dem/cxx/`` define three styles (``plugin.cpp`` registers them):

* ``fix gsm/damping/body``: the local damping of every body, rigid clumps as bodies
  (:mod:`gsmtools.dem.damping` gives the law);
* ``compute gsm/wall/forces``: the four walls' forces and contact counts in one pass over the
  discs (``templates/wall_forces_plugin.lmp``);
* ``fix gsm/lateral/servo``: the lateral walls' servo of shearing
  (``templates/lateral_servo_law_plugin.lmp``).

The wheel ships LAMMPS' public headers and ``liblammps.so`` but no compiled plugin, so
:func:`gsm_plugin` compiles it with the machine's C++ compiler against exactly the
LAMMPS and MPI of this environment, into a cache folder keyed by a hash of the source, the
LAMMPS library and the compiler, and returns the path of the shared object. The build takes
a few seconds, once; concurrent builds (two DEM jobs) write to temporary files and rename,
so a half-written library is never loaded.

Without a compiler (or when the build fails) it returns ``None`` with the reason, and the
driver falls back to the same laws without it: the damping in Python
(:class:`gsmtools.dem.damping.BodyDamping`, a ``fix external`` callback), which costs far more
per step (``bench/results/damping_cost.md``), the wall forces by ``compute reduce`` and the
servo by ``fix controller`` (``bench/results/dem_throughput.md`` has the difference).

The cache folder is ``$GSMTOOLS_CACHE`` or ``$XDG_CACHE_HOME/gsmtools`` (``~/.cache/gsmtools``);
its path goes into the deck, so it may hold only letters, digits and ``/._-``.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from gsmtools.dem.deck import safe_path

log = logging.getLogger("gsmtools")

SOURCE_DIR = Path(__file__).with_name("cxx")
BUILD_TIMEOUT_S = 300


def cache_dir() -> Path:
    """Where built plugins are kept (see the module docstring)."""
    if os.environ.get("GSMTOOLS_CACHE"):
        return Path(os.environ["GSMTOOLS_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "gsmtools"


def _lammps_dir() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("lammps")
    if spec is None or spec.origin is None:
        raise FileNotFoundError("the lammps Python package is not installed")
    return Path(spec.origin).parent


def _compiler() -> str | None:
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _mpi_include() -> Path | None:
    for prefix in dict.fromkeys([Path(sys.prefix), Path(sys.base_prefix)]):
        if (prefix / "include" / "mpi.h").exists():
            return prefix / "include"
    return None


def build_command(compiler: str, out: Path) -> list[str]:
    """The compiler call that builds the plugin into ``out`` (headers and library of this environment)."""
    lammps = _lammps_dir()
    include = [f"-I{lammps / 'include' / 'lammps'}"]
    mpi = _mpi_include()
    if mpi is not None:
        include.append(f"-I{mpi}")
    sources = [str(p) for p in sorted(SOURCE_DIR.glob("*.cpp"))]
    return [compiler, "-O2", "-fPIC", "-shared", "-std=c++17", "-DLAMMPS_SMALLBIG", *include, *sources,
            "-o", str(out), f"-L{lammps}", "-llammps", f"-Wl,-rpath,{lammps}"]


def _key(compiler: str) -> str:
    digest = hashlib.sha256()
    for path in sorted(SOURCE_DIR.glob("*.[ch]*")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    library = _lammps_dir() / "liblammps.so"
    stat = library.stat()
    digest.update(f"{library.resolve()}:{stat.st_size}:{stat.st_mtime_ns}:{compiler}".encode())
    return digest.hexdigest()[:16]


#: What runs instead when the plugin cannot be loaded (for the log).
FALLBACK = "body damping in Python (slower), wall forces by compute reduce, servo by fix controller"


def gsm_plugin() -> tuple[Path | None, str]:
    """Path of the built plugin (building it if needed), or ``None``.

    Returns the path (or ``None``) and a line saying what happened, for the log.
    ``GSMTOOLS_NO_PLUGIN=1`` skips the plugin (the fallbacks of the module docstring run instead).
    """
    if os.environ.get("GSMTOOLS_NO_PLUGIN"):
        return None, f"GSMTOOLS_NO_PLUGIN is set: {FALLBACK}"
    compiler = _compiler()
    if compiler is None:
        return None, f"no C++ compiler found (set CXX): {FALLBACK}"
    try:
        target = cache_dir() / f"gsmplugin-{_key(compiler)}.so"
        safe_path(target)
        if target.exists():
            return target, f"gsmtools LAMMPS plugin {target}"
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            out = Path(tmp) / target.name
            done = subprocess.run(build_command(compiler, out), capture_output=True, text=True,
                                  timeout=BUILD_TIMEOUT_S)
            if done.returncode != 0:
                return None, (f"building the gsmtools LAMMPS plugin failed ({compiler}): "
                              f"{done.stderr.strip()[-500:]}; {FALLBACK}")
            os.replace(out, target)
        return target, f"built the gsmtools LAMMPS plugin {target}"
    except (OSError, ValueError, subprocess.SubprocessError) as exc:
        return None, f"cannot build the gsmtools LAMMPS plugin ({exc}); {FALLBACK}"
