"""A run file's frames for OVITO and ParaView: bodies and discs as extended XYZ, contacts as VTU.

:func:`export_run` reads a packing or shearing run file (:mod:`gsmtools.dem.runfile`) and
writes into a folder, for every frame (SI units, 2D quantities per metre of thickness,
positions ``(x, y, 0)``):

``bodies.xyz``
    Extended XYZ trajectory, one block per frame, one line per body in id order. Columns
    (``Properties``): ``type`` (str, the body's class "coarse" or "sand"; OVITO's Particle
    Type), ``pos`` (3) m (centre of mass), ``id`` (body id), ``velo`` (3) m/s, ``omega`` (3)
    rad/s ``(0, 0, omega)``, ``angle`` rad (orientation, 0 for a lone disc), ``mass`` kg/m and
    ``radius`` m, the body's equivalent radius ``sqrt(A / pi)`` with ``A`` the exact area of
    the union of its discs (:func:`gsmtools.clumps.arcs.union_area`; a lone disc: its own
    radius). The mass would give the polygon's area only with the density, which the run file
    does not hold. Comment line: ``Lattice`` the box inside the walls with a nominal third
    axis (the largest disc diameter), ``Origin`` its lower corner ``(xlo, ylo, -Lz / 2)``,
    ``pbc="F F F"``, ``frame``, ``axial_strain``, ``time`` s and ``units``.
``discs.xyz``
    The same frames, one line per disc in atom-id order: ``type``, ``pos`` (3) m, ``id``
    (atom id), ``body`` (body id), ``radius`` m. Shown with their radii, the discs draw the
    clumps' shapes. Frames hold bodies only, so each disc is placed from the final state, in
    which it lies at ``d`` from its body's centre at orientation ``theta_f``: in a frame where
    the body is at ``c`` with orientation ``theta`` it lies at ``c + R(theta - theta_f) d``
    (exact for a rigid body, whose orientation the frames record; a lone disc is its body).
``contacts_NNNN.vtu``
    VTK XML unstructured grid of frame NNNN: a point per body at its centre, with point data
    ``id``, ``class`` (1 coarse, 2 sand: the sample file's code), ``radius`` m, ``velocity``
    (3) m/s, ``omega`` rad/s, ``mass`` kg/m; a line cell (VTK_LINE) per disc-disc contact, from
    ``body1`` to ``body2``, with cell data ``fn`` N/m (compression positive), ``ft`` (3) N/m
    (on atom 1), ``normal`` (3) (from atom 2 to atom 1), ``point`` (3) m (the contact point),
    ``overlap`` m, ``sliding`` (1 at the Coulomb limit), ``atom1``, ``atom2``; field data
    ``axial_strain`` and ``time`` s.
``contacts.pvd``
    ParaView collection of the VTU files, each at its frame's time (s).

Why these formats: OVITO reads extended XYZ natively, columns, cell and trajectory alike,
and ParaView reads VTU and PVD natively; a VTU holds the bodies and the contacts between
them, forces attached, in one file, where LAMMPS' ``dump local`` (OVITO's bond files) only
adds bonds to a particle file loaded first, and ParaView does not read it. Both are written
here as ASCII text, every number in its shortest exact decimal form (read back bit for
bit). Wall contacts are not exported.

In OVITO, untick the XYZ reader's "Detect reduced coordinates": it takes positions that all
lie within [0, 1] for fractions of the cell, and in metres a box under 1 m (the demo's) does.

The files appear together only when all are written (:func:`gsmtools.io.atomic.atomic_path`
for each); a run file that cannot be read raises
:class:`~gsmtools.analysis.frames.RunFileError` naming it, and leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import h5py
import numpy as np

from gsmtools.analysis.frames import Frame, RunFileError, read_run
from gsmtools.clumps.arcs import union_area
from gsmtools.dem.runfile import read_final_state
from gsmtools.dem.sample import ATOM_TYPE
from gsmtools.dem.stages import frame_bodies
from gsmtools.io.atomic import atomic_path

NEEDED = {"bodies": ("vx", "vy", "omega"), "contacts": ("atom1", "atom2", "overlap", "sliding")}
"""Columns the export reads beyond those :mod:`gsmtools.analysis.frames` checks."""

UNITS = "pos radius m, velo m/s, omega rad/s, angle rad, mass kg/m (per metre of thickness), time s"


@dataclass(frozen=True, eq=False)
class BodyShapes:
    """The discs of every body in its own frame, and each body's equivalent radius.

    Attributes
    ----------
    body_id : (B,) ndarray of int
        Body ids in order.
    radius : (B,) ndarray of float
        Equivalent radius ``sqrt(A / pi)`` of each body's disc union, m.
    atom_id, atom_radius : (A,) ndarray
        Disc ids and radii (m), in atom-id order.
    atom_row : (A,) ndarray of int
        Index into ``body_id`` of each disc's body.
    offset : (A, 2) ndarray of float
        Each disc's centre relative to its body's centre at orientation 0, m.
    """

    body_id: np.ndarray
    radius: np.ndarray
    atom_id: np.ndarray
    atom_radius: np.ndarray
    atom_row: np.ndarray
    offset: np.ndarray

    @classmethod
    def read(cls, path: str) -> BodyShapes:
        """From the final state of run file ``path`` (RunFileError if it has none)."""
        with h5py.File(path, "r") as f:
            missing = [k for k in ("final_state", "body_class") if k not in f]
        if missing:
            raise RunFileError(f"{path}: run file has no {' or '.join(missing)} (the export places each body's "
                               "discs from it; a finished stage writes it)")
        state, body_class = read_final_state(path)
        final = frame_bodies(state, body_class)
        atoms = {k: v[np.argsort(state.atoms["atom_id"])] for k, v in state.atoms.items()}
        row = np.searchsorted(final["id"], atoms["atom_body"])
        rel = np.column_stack([atoms["x"] - final["x"][row], atoms["y"] - final["y"][row]])
        offset = _rotated(rel, -final["angle"][row])
        order = np.argsort(row, kind="stable")
        xyr = np.column_stack([atoms["x"], atoms["y"], atoms["radius"]])[order]
        bodies = np.split(xyr, np.flatnonzero(np.diff(row[order])) + 1)  # the discs of each body, in id order
        radius = np.array([d[0, 2] if len(d) == 1 else np.sqrt(union_area(d) / np.pi) for d in bodies])
        return cls(body_id=final["id"], radius=radius, atom_id=atoms["atom_id"],
                   atom_radius=atoms["radius"], atom_row=row, offset=offset)

    def disc_positions(self, bodies: dict[str, np.ndarray]) -> np.ndarray:
        """(A, 2) disc centres, m, of a frame's ``bodies`` table (ids in this object's order)."""
        centre = np.column_stack([bodies["x"], bodies["y"]])[self.atom_row]
        return centre + _rotated(self.offset, bodies["angle"][self.atom_row])


@dataclass(frozen=True)
class ExportedRun:
    """What :func:`export_run` wrote: the two trajectories, the collection and the per-frame VTU files."""

    bodies: Path
    discs: Path
    collection: Path
    frames: list[Path]


def export_run(run_path: str | os.PathLike, out_dir: str | os.PathLike) -> ExportedRun:
    """Write the files of the module docstring for run file ``run_path`` into folder ``out_dir``.

    Frames are read and written one at a time; the files are moved into ``out_dir`` only when
    all are written.

    Raises
    ------
    RunFileError
        Naming the file: it cannot be opened, holds no frames, lacks its final state, or a
        frame lacks a table or column the export writes. Nothing is left in ``out_dir`` (nor
        ``out_dir`` itself, if this call made it).
    """
    run = read_run(run_path)
    shapes = BodyShapes.read(run.path)
    out = Path(out_dir)
    names = [f"contacts_{k:04d}.vtu" for k in range(run.n_frames)]
    made = not out.exists()
    try:
        with contextlib.ExitStack() as stack:
            tmp = {name: stack.enter_context(atomic_path(out / name))
                   for name in ("bodies.xyz", "discs.xyz", "contacts.pvd", *names)}
            depth = 2.0 * float(shapes.atom_radius.max())
            times = []
            with open(tmp["bodies.xyz"], "w") as fb, open(tmp["discs.xyz"], "w") as fd:
                for frame, name in zip(run.frames(), names):
                    _check(run.path, frame, shapes)
                    comment = _comment(frame, depth)
                    _write_xyz(fb, comment, _body_columns(frame, shapes))
                    _write_xyz(fd, comment, _disc_columns(frame, shapes))
                    tmp[name].write_text(_vtu(frame, shapes))
                    times.append(frame.time)
            tmp["contacts.pvd"].write_text(_pvd(list(zip(times, names))))
    except BaseException:
        if made and out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        raise
    return ExportedRun(out / "bodies.xyz", out / "discs.xyz", out / "contacts.pvd", [out / n for n in names])


def _check(path: str, frame: Frame, shapes: BodyShapes) -> None:
    """RunFileError if ``frame`` lacks a column the export writes, or holds other bodies than ``shapes``."""
    for table, keys in NEEDED.items():
        lacking = [k for k in keys if k not in getattr(frame, table)]
        if lacking:
            raise RunFileError(f"{path}: frame {frame.index} {table} lacks {lacking}")
    if not np.array_equal(frame.bodies["id"], shapes.body_id):
        raise RunFileError(f"{path}: frame {frame.index} holds other bodies than the final state")


def _rotated(xy: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 2) vectors ``xy`` each turned counter-clockwise by ``angle`` (N,) rad."""
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]])


def _xyz(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N, 3) vectors ``(x, y, 0)``."""
    return np.column_stack([x, y, np.zeros(len(x))])


def _comment(frame: Frame, depth: float) -> str:
    """Extended XYZ comment line (less ``Properties``): cell inside the walls, depth ``depth`` m."""
    xlo, xhi, ylo, yhi = frame.walls.tolist()
    lattice = f"{xhi - xlo} 0 0 0 {yhi - ylo} 0 0 0 {depth}"
    return (f'Lattice="{lattice}" Origin="{xlo} {ylo} {-depth / 2}" pbc="F F F" frame={frame.index} '
            f'axial_strain={frame.axial_strain} time={frame.time} units="{UNITS}"')


def _body_columns(frame: Frame, shapes: BodyShapes) -> list[tuple[str, str, np.ndarray]]:
    b = frame.bodies
    zeros = np.zeros(len(b["id"]))
    return [("type", "S", b["class"]), ("pos", "R", _xyz(b["x"], b["y"])), ("id", "I", b["id"]),
            ("velo", "R", _xyz(b["vx"], b["vy"])), ("omega", "R", np.column_stack([zeros, zeros, b["omega"]])),
            ("angle", "R", b["angle"]), ("mass", "R", b["mass"]), ("radius", "R", shapes.radius)]


def _disc_columns(frame: Frame, shapes: BodyShapes) -> list[tuple[str, str, np.ndarray]]:
    xy = shapes.disc_positions(frame.bodies)
    return [("type", "S", frame.bodies["class"][shapes.atom_row]), ("pos", "R", _xyz(xy[:, 0], xy[:, 1])),
            ("id", "I", shapes.atom_id), ("body", "I", shapes.body_id[shapes.atom_row]),
            ("radius", "R", shapes.atom_radius)]


def _write_xyz(f: IO[str], comment: str, columns: list[tuple[str, str, np.ndarray]]) -> None:
    """One extended XYZ block: ``columns`` of (name, type letter, (N,) or (N, k) values)."""
    props = ":".join(f"{name}:{kind}:{1 if v.ndim == 1 else v.shape[1]}" for name, kind, v in columns)
    flat = [c.tolist() for _, _, v in columns for c in (v.T if v.ndim == 2 else [v])]
    f.write(f"{len(flat[0])}\n{comment} Properties={props}\n")
    f.writelines(" ".join(map(str, row)) + "\n" for row in zip(*flat))


def _data_array(name: str, values: np.ndarray) -> str:
    """A VTK XML ASCII DataArray of (N,) or (N, k) values (float64, int64 or uint8); VTK reads field data
    only as long as ``NumberOfTuples`` says."""
    values = np.asarray(values)
    vtk = {"f": "Float64", "i": "Int64", "u": "UInt8"}[values.dtype.kind]
    comps = f' NumberOfComponents="{values.shape[1]}"' if values.ndim == 2 else ""
    text = " ".join(map(str, values.ravel().tolist()))
    return (f'<DataArray type="{vtk}" Name="{name}" NumberOfTuples="{len(values)}"{comps} format="ascii">\n'
            f'{text}\n</DataArray>\n')


def _vtu(frame: Frame, shapes: BodyShapes) -> str:
    """The VTU text of one frame: bodies as points, contacts as lines (module docstring)."""
    b, c = frame.bodies, frame.contacts
    ends = np.searchsorted(b["id"], np.column_stack([c["body1"], c["body2"]])).astype(np.int64)
    n, m = len(b["id"]), len(ends)
    point = {"id": b["id"].astype(np.int64), "class": np.array([ATOM_TYPE[k] for k in b["class"]], dtype=np.int64),
             "radius": shapes.radius, "velocity": _xyz(b["vx"], b["vy"]), "omega": b["omega"], "mass": b["mass"]}
    cell = {"fn": c["fn"], "ft": _xyz(*c["ft"].T), "normal": _xyz(*c["normal"].T), "point": _xyz(*c["point"].T),
            "overlap": c["overlap"], "sliding": c["sliding"].astype(np.uint8),
            "atom1": c["atom1"].astype(np.int64), "atom2": c["atom2"].astype(np.int64)}
    field = {"axial_strain": np.array([frame.axial_strain]), "time": np.array([frame.time])}
    block = {name: "".join(_data_array(k, v) for k, v in data.items())
             for name, data in (("FieldData", field), ("PointData", point), ("CellData", cell))}
    cells = (_data_array("connectivity", ends.ravel()) + _data_array("offsets", 2 * np.arange(1, m + 1, dtype=np.int64))
             + _data_array("types", np.full(m, 3, dtype=np.uint8)))  # 3: VTK_LINE
    return ('<?xml version="1.0"?>\n'
            '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
            f'<UnstructuredGrid>\n<FieldData>\n{block["FieldData"]}</FieldData>\n'
            f'<Piece NumberOfPoints="{n}" NumberOfCells="{m}">\n'
            f'<PointData>\n{block["PointData"]}</PointData>\n<CellData>\n{block["CellData"]}</CellData>\n'
            f'<Points>\n{_data_array("position", _xyz(b["x"], b["y"]))}</Points>\n'
            f'<Cells>\n{cells}</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n')


def _pvd(entries: list[tuple[float, str]]) -> str:
    """A ParaView collection of ``(time s, file name)`` entries."""
    rows = "".join(f'<DataSet timestep="{t}" group="" part="0" file="{name}"/>\n' for t, name in entries)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"<Collection>\n{rows}</Collection>\n</VTKFile>\n")
