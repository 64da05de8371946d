"""The export for OVITO / ParaView, read back with ASE (extended XYZ) and meshio (VTU)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import ase.io
import h5py
import meshio
import numpy as np
import pytest

from gsmtools.analysis.frames import RunFileError, read_run
from gsmtools.dem.export import export_run
from gsmtools.dem.runfile import write_run
from gsmtools.dem.stages import HISTORY_FIELDS, Recorder, frame_bodies
from gsmtools.dem.state import AssemblyState

# ASE warns, when it reads a file, if mpi4py was imported before it (the DEM tests do): a serial read either way.
pytestmark = pytest.mark.filterwarnings("ignore:MPI was initialized in ase.parallel:FutureWarning")

DATA = Path(__file__).resolve().parents[1] / "data" / "analysis"
R = 1e-3  # disc radius scale, m
# Body b's discs as (dx, dy, r) about its centre at orientation 0: two coarse clumps, two lone sand discs.
TEMPLATES = [np.array([[-0.5 * R, 0.0, R], [0.5 * R, 0.0, R]]),
             np.array([[0.0, 0.8 * R, 0.7 * R], [-0.7 * R, -0.4 * R, 0.6 * R], [0.7 * R, -0.4 * R, 0.8 * R]]),
             np.array([[0.0, 0.0, 0.4 * R]]), np.array([[0.0, 0.0, 0.3 * R]])]
BODY_CLASS = np.array(["coarse", "coarse", "sand", "sand"])


def _state(rng: np.random.Generator, time: float) -> AssemblyState:
    """The four bodies at random places, orientations and velocities; the discs placed rigidly on them."""
    n = len(TEMPLATES)
    centre, angle = rng.uniform(0.005, 0.015, (n, 2)), rng.uniform(-np.pi, np.pi, n)
    v, omega = rng.normal(0, 0.01, (n, 2)), rng.normal(0, 1.0, n)
    atoms = {k: [] for k in ("atom_body", "atom_type", "radius", "x", "y", "vx", "vy", "omega", "mass")}
    for b, t in enumerate(TEMPLATES):
        c, s = np.cos(angle[b]), np.sin(angle[b])
        rigid = len(t) > 1
        for dx, dy, r in t:
            values = (b + 1, 1 if rigid else 2, r, centre[b, 0] + c * dx - s * dy, centre[b, 1] + s * dx + c * dy,
                      v[b, 0], v[b, 1], omega[b], 1e-3 / len(t))
            for key, value in zip(atoms, values):
                atoms[key].append(value)
    atoms = {k: np.array(a) for k, a in atoms.items()}
    atoms["atom_id"] = np.arange(1, len(atoms["x"]) + 1)
    rigid = np.array([len(t) > 1 for t in TEMPLATES])
    bodies = {"body_id": np.flatnonzero(rigid) + 1, "mass": np.full(rigid.sum(), 1e-3),
              "com_x": centre[rigid, 0], "com_y": centre[rigid, 1], "inertia": np.full(rigid.sum(), 1e-9),
              "vx": v[rigid, 0], "vy": v[rigid, 1], "omega": omega[rigid], "angle": angle[rigid]}
    return AssemblyState(atoms, bodies, (0.001, 0.019 + 1e-4 * time, 0.002, 0.018), time)


def _contacts(rng: np.random.Generator, state: AssemblyState, n: int) -> dict[str, np.ndarray]:
    atom1 = rng.integers(1, state.n_atoms + 1, n)
    atom2 = np.array([rng.choice(np.flatnonzero(state.atoms["atom_body"] != state.atoms["atom_body"][a - 1])) + 1
                      for a in atom1], dtype=np.int64)
    normal = rng.normal(size=(n, 2))
    return {"atom1": atom1, "atom2": atom2, "body1": state.atoms["atom_body"][atom1 - 1],
            "body2": state.atoms["atom_body"][atom2 - 1], "point": rng.uniform(0, 0.02, (n, 2)),
            "normal": normal / np.linalg.norm(normal, axis=1)[:, None], "fn": rng.uniform(0, 50, n),
            "ft": rng.normal(0, 10, (n, 2)), "overlap": rng.uniform(0, 1e-6, n), "sliding": rng.random(n) < 0.3}


def _write_run(path: Path, contacts: tuple[int, ...]) -> list[AssemblyState]:
    """A shearing run file by :func:`write_run`, a frame per count of ``contacts``; the frames' states
    (the last one is the final state)."""
    rng = np.random.default_rng(20261216)
    states = [_state(rng, 0.1 * (k + 1)) for k in range(len(contacts))]
    frames = [{"strain": 0.01 * k, "time": s.time, "walls": np.asarray(s.walls), "bodies": frame_bodies(s, BODY_CLASS),
               "contacts": _contacts(rng, s, n),
               "wall_contacts": {"wall": np.zeros(1, int), "atom": np.ones(1, int), "body": np.ones(1, int),
                                 "point": np.zeros((1, 2)), "force": np.ones((1, 2))}}
              for k, (s, n) in enumerate(zip(states, contacts))]
    history = {k: [np.zeros(4) if k in ("walls", "wall_force", "wall_stress", "wall_contacts") else 0.0]
               for k in HISTORY_FIELDS}
    write_run(path, "shear", json.dumps({"stage": "shear"}), Recorder(BODY_CLASS, history, frames), states[-1],
              BODY_CLASS, {}, {})
    return states


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[Path, list[AssemblyState]]:
    """A three-frame run file and the state of each frame."""
    path = tmp_path_factory.mktemp("export") / "shear.h5"
    return path, _write_run(path, (4, 8, 12))


@pytest.fixture(scope="module")
def exported(run, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "T"
    export_run(run[0], out)
    return out


def test_bodies_read_back_as_the_run_file_holds_them(run, exported):
    frames = list(read_run(run[0]).frames())
    read = ase.io.read(exported / "bodies.xyz", index=":", format="extxyz")
    assert len(read) == len(frames) == 3
    for atoms, frame in zip(read, frames):
        b = frame.bodies
        np.testing.assert_array_equal(atoms.positions, np.column_stack([b["x"], b["y"], np.zeros(4)]))
        np.testing.assert_array_equal(atoms.arrays["velo"][:, :2], np.column_stack([b["vx"], b["vy"]]))
        np.testing.assert_array_equal(atoms.arrays["omega"][:, 2], b["omega"])
        np.testing.assert_array_equal(atoms.arrays["id"], b["id"])
        np.testing.assert_array_equal(atoms.arrays["type"], b["class"])
        np.testing.assert_array_equal(atoms.arrays["mass"], b["mass"])
        assert (atoms.info["axial_strain"], atoms.info["time"]) == (frame.axial_strain, frame.time)
        xlo, xhi, ylo, yhi = frame.walls
        np.testing.assert_allclose(atoms.cell.lengths()[:2], [xhi - xlo, yhi - ylo], rtol=1e-15)
        np.testing.assert_array_equal(atoms.info["Origin"][:2], [xlo, ylo])
        assert not atoms.pbc.any()


def test_radius_is_that_of_the_disc_union(exported):
    radius = ase.io.read(exported / "bodies.xyz", index=0, format="extxyz").arrays["radius"]
    d = 0.5 * R  # half the distance between the two discs of body 1, both of radius R
    lens = 2 * R * R * np.arccos(d / R) - d * np.sqrt(4 * R * R - 4 * d * d)
    assert radius[0] == pytest.approx(np.sqrt((2 * np.pi * R * R - lens) / np.pi), rel=1e-12)
    assert np.array_equal(radius[2:], [0.4 * R, 0.3 * R])


def test_discs_lie_where_the_bodies_put_them(run, exported):
    read = ase.io.read(exported / "discs.xyz", index=":", format="extxyz")
    for atoms, state in zip(read, run[1]):
        np.testing.assert_allclose(atoms.positions[:, :2], np.column_stack([state.atoms["x"], state.atoms["y"]]),
                                   rtol=0, atol=1e-16)  # the rotation rounds at 1e-14 of a centimetre
        np.testing.assert_array_equal(atoms.arrays["body"], state.atoms["atom_body"])
        np.testing.assert_array_equal(atoms.arrays["radius"], state.atoms["radius"])
        np.testing.assert_array_equal(atoms.arrays["type"], BODY_CLASS[state.atoms["atom_body"] - 1])


def test_contacts_read_back_with_their_forces(run, exported):
    frames = list(read_run(run[0]).frames())
    pvd = ET.parse(exported / "contacts.pvd").getroot().find("Collection")
    entries = [(float(d.get("timestep")), d.get("file")) for d in pvd]
    assert [t for t, _ in entries] == [f.time for f in frames]
    for (_, name), frame in zip(entries, frames):
        mesh = meshio.read(exported / name)
        b, c = frame.bodies, frame.contacts
        np.testing.assert_array_equal(mesh.points, np.column_stack([b["x"], b["y"], np.zeros(4)]))
        np.testing.assert_array_equal(mesh.point_data["id"], b["id"])
        np.testing.assert_array_equal(mesh.point_data["class"], np.where(b["class"] == "coarse", 1, 2))
        ends = mesh.point_data["id"][mesh.cells_dict["line"]]
        np.testing.assert_array_equal(ends, np.column_stack([c["body1"], c["body2"]]))
        data = {k: v[0] for k, v in mesh.cell_data.items()}
        np.testing.assert_array_equal(data["fn"], c["fn"])
        np.testing.assert_array_equal(data["ft"][:, :2], c["ft"])
        np.testing.assert_array_equal(data["normal"][:, :2], c["normal"])
        np.testing.assert_array_equal(data["point"][:, :2], c["point"])
        np.testing.assert_array_equal(data["sliding"].astype(bool), c["sliding"])
        assert mesh.field_data["axial_strain"][0] == frame.axial_strain


def test_a_frame_without_contacts_has_points_and_no_cells(tmp_path):
    _write_run(tmp_path / "pack.h5", (0, 3))  # a loose sample's first frame (meshio reads no grid without cells)
    export_run(tmp_path / "pack.h5", tmp_path / "out")
    piece = ET.parse(tmp_path / "out" / "contacts_0000.vtu").getroot().find("UnstructuredGrid/Piece")
    assert (piece.get("NumberOfPoints"), piece.get("NumberOfCells")) == ("4", "0")
    assert len(meshio.read(tmp_path / "out" / "contacts_0001.vtu").cells_dict["line"]) == 3


def test_a_corrupt_run_file_is_named_and_leaves_nothing(tmp_path):
    bad = tmp_path / "shear.h5"
    bad.write_bytes(b"not an HDF5 file")
    with pytest.raises(RunFileError, match="shear.h5"):
        export_run(bad, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_frame_lacking_a_column_leaves_no_file(run, tmp_path):
    path = tmp_path / "shear.h5"
    shutil.copy(run[0], path)
    with h5py.File(path, "a") as f:
        del f["frames/0002/contacts/sliding"]
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(RunFileError, match=r"shear.h5: frame 2 contacts lacks \['sliding'\]"):
        export_run(path, out)
    assert list(out.iterdir()) == []


def test_a_run_file_without_final_state_is_refused(tmp_path):
    with pytest.raises(RunFileError, match="T10C_shear.h5: run file has no final_state"):
        export_run(DATA / "T10C_shear.h5", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_gsm_export(run, tmp_path):
    gsm = [sys.executable, "-m", "gsmtools.cli", "export"]
    out = subprocess.run([*gsm, str(run[0]), "--out", str(tmp_path / "x")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "bodies.xyz" in out.stdout and "3 frames" in out.stdout
    assert sorted(p.name for p in (tmp_path / "x").iterdir()) == [
        "bodies.xyz", "contacts.pvd", "contacts_0000.vtu", "contacts_0001.vtu", "contacts_0002.vtu", "discs.xyz"]
    missing = subprocess.run([*gsm, str(tmp_path / "none.h5"), "--out", str(tmp_path / "y")], capture_output=True,
                             text=True, timeout=120)
    assert missing.returncode == 2 and "none.h5" in missing.stderr
