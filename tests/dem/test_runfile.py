"""Run files (gsmtools.dem.runfile): what a stage records is what a reader gets back, bit for bit.

A hand-built :class:`Recorder` (two frames, the second without any contact, body classes as
strings) and :class:`AssemblyState` are written and read back; every array must come back equal
with its kind (str, int, bool, float), every history dataset must carry the unit the module
docstring gives it, and a writer that fails half way must leave nothing at the target path.
"""

import json
import re

import h5py
import numpy as np
import pytest

from gsmtools.analysis.frames import read_run
from gsmtools.dem import runfile
from gsmtools.dem.runfile import read_final_state, read_frames, write_run
from gsmtools.dem.stages import FRAME_TABLES, HISTORY_FIELDS, Recorder
from gsmtools.dem.state import AssemblyState

CLASS = np.array(["coarse", "sand", "sand"])  # body b has class CLASS[b - 1]
WALLS = (0.0, 0.1, 0.0, 0.2)


def _state(time: float = 1.5) -> AssemblyState:
    """Body 1: a rigid clump of atoms 1-2; bodies 2 and 3: lone discs (atoms 3 and 4)."""
    atoms = {"atom_id": np.arange(1, 5), "atom_type": np.array([1, 1, 2, 2]), "atom_body": np.array([1, 1, 2, 3]),
             "radius": np.array([3e-3, 2.5e-3, 7e-4, 8e-4]), "x": np.array([0.02, 0.024, 0.05, 0.07]),
             "y": np.array([0.03, 0.031, 0.06, 0.09]), "vx": np.array([1e-3, 1e-3, -2e-3, 0.0]),
             "vy": np.array([0.0, 0.0, 5e-4, -1e-4]), "omega": np.array([0.1, 0.1, -0.3, 2.0]),
             "mass": np.array([0.01, 0.01, 4e-3, 5.2e-3])}
    bodies = {"body_id": np.array([1]), "mass": np.array([0.02]), "com_x": np.array([0.0219]),
              "com_y": np.array([0.0305]), "inertia": np.array([1.3e-7]), "vx": np.array([1e-3]),
              "vy": np.array([0.0]), "omega": np.array([0.1]), "angle": np.array([0.4])}
    return AssemblyState(atoms, bodies, WALLS, time)


def _frame(strain: float, time: float, n_contacts: int) -> dict:
    rng = np.random.default_rng(n_contacts)
    c = n_contacts
    bodies = {"id": np.arange(1, 4), "class": CLASS.copy(), "x": rng.random(3), "y": rng.random(3),
              "angle": np.array([0.4, 0.0, 0.0]), "vx": rng.normal(size=3), "vy": rng.normal(size=3),
              "omega": rng.normal(size=3), "mass": np.array([0.02, 4e-3, 5.2e-3])}
    contacts = {"atom1": np.arange(c) + 1, "atom2": np.arange(c) + 3, "body1": np.ones(c, dtype=np.int64),
                "body2": np.arange(c) + 2, "point": rng.random((c, 2)), "normal": np.tile([0.6, 0.8], (c, 1)),
                "fn": rng.random(c) * 1e3, "ft": rng.normal(size=(c, 2)), "overlap": rng.random(c) * 1e-5,
                "sliding": np.arange(c) % 2 == 0}
    walls = {"wall": np.array([0, 3]), "atom": np.array([1, 4]), "body": np.array([1, 3]),
             "point": rng.random((2, 2)), "force": rng.normal(size=(2, 2))}
    return {"strain": strain, "time": time, "walls": np.array(WALLS) * (1 - strain),
            "bodies": bodies, "contacts": contacts, "wall_contacts": walls}


def _recorder() -> Recorder:
    rows = 3
    shapes = {"walls": (4,), "wall_force": (4,), "wall_stress": (4,), "wall_contacts": (4,)}
    rng = np.random.default_rng(7)
    history = {k: [rng.random(shapes.get(k, ())) * 10 ** (i % 5) for _ in range(rows)]
               for i, k in enumerate(HISTORY_FIELDS)}
    history["step"] = [np.float64(100 * k) for k in range(rows)]
    return Recorder(CLASS, history, [_frame(0.0, 1.0, 3), _frame(0.01, 1.2, 0)], count=2)


def _write(path, recorder=None, summary=None):
    write_run(path, "shear", json.dumps({"friction": 0.5}), recorder or _recorder(), _state(), CLASS,
              summary if summary is not None else {"steps": 300, "phi_p": 31.25}, {"dem": {"scale": "demo"}})


def test_frames_come_back_equal_with_their_kinds_and_zero_contacts(tmp_path):
    path = tmp_path / "shear.h5"
    recorder = _recorder()
    _write(path, recorder)
    with h5py.File(path, "r") as f:
        frames = read_frames(f)
    assert len(frames) == 2 and len(frames[1]["contacts"]["fn"]) == 0
    for wrote, read in zip(recorder.frames, frames, strict=True):
        assert read["strain"] == wrote["strain"] and read["time"] == wrote["time"]
        np.testing.assert_array_equal(read["walls"], wrote["walls"])
        for table in FRAME_TABLES:
            assert set(read[table]) == set(wrote[table])
            for key, values in wrote[table].items():
                got = read[table][key]
                assert got.shape == np.shape(values) and got.dtype.kind == np.asarray(values).dtype.kind, (table, key)
                np.testing.assert_array_equal(got, values)
    assert frames[0]["bodies"]["class"].tolist() == ["coarse", "sand", "sand"]


def test_history_units_are_those_of_the_docstring(tmp_path):
    """The docstring's ``history/`` entries read ``name`` (T[, 4]) unit; no unit means dimensionless."""
    doc = runfile.__doc__.split("``history/``")[1].split("``frames/")[0]
    units = {k: u or "1" for k, u in re.findall(r"``(\w+)`` \(T,(?: \d)?\)(?: ([^\s;,.]+))?", doc)}
    assert set(units) == set(HISTORY_FIELDS) and units["wall_stress"] == "Pa" and units["max_speed"] == "m/s"
    path = tmp_path / "shear.h5"
    recorder = _recorder()
    _write(path, recorder)
    with h5py.File(path, "r") as f:
        for key in HISTORY_FIELDS:
            assert f[f"history/{key}"].attrs["unit"] == units[key], key
            np.testing.assert_array_equal(f[f"history/{key}"][...], np.array(recorder.history[key]))
        assert f["history/walls"].shape == (3, 4)


def test_final_state_and_root_attributes_round_trip(tmp_path):
    path = tmp_path / "shear.h5"
    _write(path)
    state, body_class = read_final_state(path)
    wrote = _state()
    assert state.walls == WALLS and state.time == 1.5
    for got, want in ((state.atoms, wrote.atoms), (state.bodies, wrote.bodies)):
        assert set(got) == set(want)
        for key in want:
            assert got[key].dtype == want[key].dtype
            np.testing.assert_array_equal(got[key], want[key])
    assert body_class.tolist() == CLASS.tolist()
    with h5py.File(path, "r") as f:
        assert f.attrs["stage"] == "shear"
        assert json.loads(f.attrs["params"]) == {"friction": 0.5}
        assert json.loads(f.attrs["summary"]) == {"steps": 300, "phi_p": 31.25}
        assert json.loads(f.attrs["config"]) == {"dem": {"scale": "demo"}}


def test_a_stage_without_frames_reads_as_no_frames(tmp_path):
    path = tmp_path / "pack.h5"
    recorder = _recorder()
    recorder.frames = []
    _write(path, recorder)
    with h5py.File(path, "r") as f:
        assert read_frames(f) == [] and len(f["history/time"]) == 3


def test_frames_past_9999_stay_in_order(tmp_path):
    """write_frames names frame k f"{k:04d}": frames 9999 and 10000 are "9999" and "10000", which
    sort the other way round as text; both readers of run files must keep strain order."""
    path = tmp_path / "shear.h5"
    _write(path)
    with h5py.File(path, "r+") as f:
        f.move("frames/0000", "frames/9999")
        f.move("frames/0001", "frames/10000")
        assert [fr["strain"] for fr in read_frames(f)] == [0.0, 0.01]
    run = read_run(path)
    assert [fr.axial_strain for fr in run.frames()] == [0.0, 0.01] and run.frame(-1).axial_strain == 0.01


def test_a_failed_write_leaves_no_file_and_keeps_an_old_one(tmp_path, monkeypatch):
    """History and frames are in the temporary file when the state write fails; nothing may show."""
    path = tmp_path / "shear.h5"

    def broken(group, state):
        assert "frames/0001/contacts" in group.file  # the failure comes after most of the file
        raise OSError("disk full")

    with monkeypatch.context() as m:
        m.setattr(runfile, "write_state", broken)
        with pytest.raises(OSError, match="disk full"):
            _write(path)
    with pytest.raises(TypeError):
        _write(path, summary={"bodies": {1, 2}})  # a set is not JSON
    assert list(tmp_path.iterdir()) == []
    _write(path, summary={"steps": 1})
    with pytest.raises(TypeError):
        _write(path, summary={"bodies": {1, 2}})
    with h5py.File(path, "r") as f:
        assert json.loads(f.attrs["summary"]) == {"steps": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["shear.h5"]
