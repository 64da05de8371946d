"""LAMMPS input for a stage: data file, rigid-body file, and decks filled from ``templates/``.

Templates are plain LAMMPS input with ``$name`` placeholders (:class:`string.Template`).
Only two kinds of value are ever filled in: finite numbers (formatted here, never taken as
text) and file paths that this module made and checked (letters, digits, ``/._-`` only).
LAMMPS can run shell commands, so nothing else may reach a deck.
"""

from __future__ import annotations

import math
import re
import string
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from gsmtools.dem.state import AssemblyState

_SAFE_PATH = re.compile(r"^[A-Za-z0-9_./-]+$")
_Z_HALF = 0.5  # half thickness of the periodic z slab, m (only sets the box; 2D physics)


def template_dir() -> Path:
    """The deck templates, package data of ``gsmtools`` (``templates/`` at the top of the source
    tree links to them)."""
    return Path(__file__).resolve().parents[1] / "templates"


def number(value: float | int) -> str:
    """A LAMMPS-safe text of a finite number (ints stay ints; floats in round-trip form)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"only numbers go into a LAMMPS deck, got {value!r}")
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value!r} cannot go into a LAMMPS deck")
    return repr(float(value))


def safe_path(path: str | Path) -> str:
    """``path`` as text, refused unless it has only letters, digits and ``/._-``."""
    text = str(path)
    if not _SAFE_PATH.match(text):
        raise ValueError(f"path {text!r} has characters that may not go into a LAMMPS deck; "
                         "use letters, digits, / . _ -")
    return text


def read_templates() -> dict[str, str]:
    """Every deck template's text, by file name: a stage reads them once, so that templates
    changed on disk while it runs (an update of the package) cannot mix into its decks."""
    return {p.name: p.read_text() for p in sorted(template_dir().glob("*.lmp"))}


def fill(name: str, values: Mapping[str, float | int | Path], templates: Mapping[str, str] | None = None) -> str:
    """Fill template ``name`` with numbers and :class:`~pathlib.Path` objects only.

    ``templates``: texts of :func:`read_templates` to take it from (default: read it now).
    """
    text = templates[name] if templates is not None else (template_dir() / name).read_text()
    safe = {k: safe_path(v) if isinstance(v, Path) else number(v) for k, v in values.items()}
    try:
        return string.Template(text).substitute(safe)
    except KeyError as exc:
        raise KeyError(f"template {name} needs a value for {exc}") from None


def write_data_file(path: Path, state: AssemblyState) -> None:
    """LAMMPS data file (atom style sphere + a Molecules section) of ``state``.

    Atoms carry diameter and a density; the density of a 2D disc is chosen so that the
    sphere-style mass LAMMPS computes (4/3 pi r^3 rho) equals ``state.atoms['mass']``.
    """
    a = state.atoms
    xlo, xhi, ylo, yhi = state.walls
    margin = 2.0 * float(a["radius"].max()) if state.n_atoms else 0.0
    lo_x, hi_x = min(xlo, float(a["x"].min())) - margin, max(xhi, float(a["x"].max())) + margin
    lo_y, hi_y = min(ylo, float(a["y"].min())) - margin, max(yhi, float(a["y"].max())) + margin
    # the box holds the walls' whole travel: shearing shortens y, lateral walls may spread
    span_x = hi_x - lo_x
    lo_x, hi_x = lo_x - 0.5 * span_x, hi_x + 0.5 * span_x
    density = a["mass"] / (4.0 / 3.0 * np.pi * a["radius"] ** 3)
    lines = [
        "gsmtools assembly (SI units, 2D, per metre of thickness)",
        "",
        f"{state.n_atoms} atoms",
        "2 atom types",
        "",
        f"{number(lo_x)} {number(hi_x)} xlo xhi",
        f"{number(lo_y)} {number(hi_y)} ylo yhi",
        f"{number(-_Z_HALF)} {number(_Z_HALF)} zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    ids, types, bodies = (a[k].astype(np.int64).tolist() for k in ("atom_id", "atom_type", "atom_body"))
    diam, dens = (2.0 * a["radius"]).tolist(), density.tolist()
    x, y, vx, vy, w = (a[k].astype(np.float64).tolist() for k in ("x", "y", "vx", "vy", "omega"))
    lines += [f"{ids[i]} {types[i]} {diam[i]!r} {dens[i]!r} {x[i]!r} {y[i]!r} 0.0" for i in range(state.n_atoms)]
    lines += ["", "Velocities", ""]
    lines += [f"{ids[i]} {vx[i]!r} {vy[i]!r} 0.0 0.0 0.0 {w[i]!r}" for i in range(state.n_atoms)]
    lines += ["", "Molecules", ""]
    lines += [f"{ids[i]} {bodies[i]}" for i in range(state.n_atoms)]
    path.write_text("\n".join(lines) + "\n")


def write_rigid_file(path: Path, state: AssemblyState) -> None:
    """``fix rigid/small ... infile`` lines: mass, centre of mass and inertia of each body.

    A planar lamina with polar moment J has Izz = J; Ixx = Iyy = J/2, Ixy = 0 is a valid
    tensor for it (perpendicular-axis theorem) and only Izz enters a 2D rotation.
    Angular momentum lz = J omega carries the body's spin across a restart.
    """
    b = state.bodies
    lines = ["# id mass x y z ixx iyy izz ixy ixz iyz vx vy vz lx ly lz ixcm iycm izcm", str(len(b["body_id"]))]
    for i in range(len(b["body_id"])):
        j = float(b["inertia"][i])
        lines.append(
            f"{int(b['body_id'][i])} {float(b['mass'][i])!r} {float(b['com_x'][i])!r} {float(b['com_y'][i])!r} 0.0 "
            f"{0.5 * j!r} {0.5 * j!r} {j!r} 0.0 0.0 0.0 {float(b['vx'][i])!r} {float(b['vy'][i])!r} 0.0 "
            f"0.0 0.0 {j * float(b['omega'][i])!r} 0 0 0"
        )
    path.write_text("\n".join(lines) + "\n")
