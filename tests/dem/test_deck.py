"""Decks take only numbers and checked paths; LAMMPS integrates the polygon's mass and inertia."""

from pathlib import Path

import numpy as np
import pytest

from gsmtools.dem.deck import fill, number, safe_path, write_data_file, write_rigid_file
from gsmtools.dem.lammps_env import open_lammps
from gsmtools.dem.state import AssemblyState
from gsmtools.shapes.polygon import Polygon


@pytest.mark.parametrize("bad", ["1; shell rm -rf /", "nan", None, True, float("nan"), float("inf")])
def test_only_finite_numbers_go_into_a_deck(bad):
    with pytest.raises((TypeError, ValueError)):
        number(bad)


def test_numbers_round_trip():
    assert float(number(0.1)) == 0.1 and number(np.int64(3)) == "3" and float(number(np.float64(1e-7))) == 1e-7


@pytest.mark.parametrize("bad", ["a b", "x;shell ls", "$(rm)", "a'b", 'a"b', "a\nb"])
def test_unsafe_paths_are_refused(bad):
    with pytest.raises(ValueError, match="LAMMPS deck"):
        safe_path(bad)


def test_fill_refuses_text_and_missing_values():
    with pytest.raises(TypeError):
        fill("pair_elastic.lmp", {"kn_particle": "1e8; shell ls", "kt_particle": 1.0, "friction": 0.0})
    with pytest.raises(KeyError, match="needs a value"):
        fill("pair_elastic.lmp", {"kn_particle": 1e8})


def _clump_state() -> tuple[AssemblyState, float, float]:
    """Two 3-disc bodies of an L-shaped polygon: mass and inertia of the polygon, not the discs."""
    poly = Polygon(np.array([[0, 0], [8, 0], [8, 3], [3, 3], [3, 8], [0, 8]], dtype=float))  # mm
    mass, com, inertia = poly.mass_properties(2600.0, 1.0)
    c = com  # metres
    discs = np.array([[1.5e-3, 1.5e-3], [6.5e-3, 1.5e-3], [1.5e-3, 6.5e-3]])
    xs, ys, body = [], [], []
    for b, shift in enumerate((0.0, 0.02)):
        xs += list(discs[:, 0] + shift)
        ys += list(discs[:, 1])
        body += [b + 1] * 3
    n = len(xs)
    atoms = {"atom_id": np.arange(1, n + 1), "atom_type": np.ones(n, int), "atom_body": np.array(body),
             "radius": np.full(n, 1.5e-3), "x": np.array(xs) + 0.01, "y": np.array(ys) + 0.01,
             "vx": np.zeros(n), "vy": np.zeros(n), "omega": np.zeros(n), "mass": np.full(n, mass / 3)}
    bodies = {"body_id": np.array([1, 2]), "mass": np.full(2, mass), "com_x": np.array([c[0], c[0] + 0.02]) + 0.01,
              "com_y": np.full(2, c[1]) + 0.01, "inertia": np.full(2, inertia), "vx": np.zeros(2),
              "vy": np.zeros(2), "omega": np.array([3.0, 0.0]), "angle": np.zeros(2)}
    return AssemblyState(atoms, bodies, (0.0, 0.05, 0.0, 0.03)), mass, inertia


def _reading(data: Path) -> str:
    """A 2D SI deck that reads a data file written by write_data_file."""
    return f"""
units si
dimension 2
atom_style sphere
atom_modify map array
boundary f f p
comm_modify vel yes cutoff 0.02
fix mol all property/atom mol ghost yes
read_data {data} fix mol NULL Molecules
"""


def test_lammps_integrates_the_polygon_mass_and_inertia(tmp_path):
    state, mass, inertia = _clump_state()
    write_data_file(tmp_path / "a.data", state)
    write_rigid_file(tmp_path / "b.rigid", state)
    deck = _reading(tmp_path / "a.data") + f"""
neigh_modify exclude molecule/intra all
pair_style gran/hooke/history 1e8 8e7 0 0 0 0
pair_coeff * *
fix bodies all rigid/small molecule infile {tmp_path / "b.rigid"}
fix 2d all enforce2d
compute rl all rigid/local bodies mass inertiaz omegaz
timestep 1e-6
thermo_style custom step  # two rigid bodies: no temperature compute with zero degrees of freedom
run 10
"""
    with open_lammps() as lmp:
        lmp.commands_string(deck)
        table = lmp.numpy.extract_compute("rl", 2, 2).copy()  # the view dies with the instance
    # the L-shape's mass and polar inertia, not 3 x (4/3 pi r^3 rho) and 2/5 m r^2 of spheres
    np.testing.assert_allclose(table[:, 0], mass, rtol=1e-12)
    np.testing.assert_allclose(table[:, 1], inertia, rtol=1e-9)
    np.testing.assert_allclose(table[:, 2], [3.0, 0.0], atol=1e-12)  # spin carried in via lz = J omega
    assert mass == pytest.approx(2600 * 39e-6, rel=1e-12)  # 39 mm^2 per metre of thickness


def test_data_file_masses_are_the_state_masses(tmp_path):
    state, _, _ = _clump_state()
    write_data_file(tmp_path / "a.data", state)
    deck = _reading(tmp_path / "a.data")
    with open_lammps() as lmp:
        lmp.commands_string(deck)
        rmass = lmp.numpy.extract_atom("rmass")[: state.n_atoms].copy()
    np.testing.assert_allclose(rmass, state.atoms["mass"], rtol=1e-12)


def test_templates_and_schema_ship_as_package_data(repo_root):
    """A non-editable install has no source tree: the decks and the schema must be package data."""
    import tomllib

    from gsmtools.dem.deck import template_dir

    data = tomllib.loads((repo_root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["gsmtools"]
    assert "templates/*.lmp" in data and "config_schema.yaml" in data
    assert template_dir().parent.name == "gsmtools" and {"system.lmp", "contacts.lmp", "walls.lmp"} <= {
        p.name for p in template_dir().glob("*.lmp")}


def test_each_disc_carries_its_body_mass_for_the_lateral_servo():
    """The servo's dashpot term needs the mass a wall dashpot acts on: a rigid body's, for each of its
    discs (LAMMPS uses the body mass at a wall contact), scaled as LAMMPS integrates it; the dashpot of
    damping ratio zeta on the wall stiffness k is 2 zeta sqrt(k m), none without viscous damping."""
    from gsmtools.dem.simulation import Physics, body_mass_of_atoms
    from gsmtools.dem.state import with_body_mass_scale

    state, mass, _ = _clump_state()
    np.testing.assert_allclose(body_mass_of_atoms(state), np.full(6, mass))
    np.testing.assert_allclose(body_mass_of_atoms(with_body_mass_scale(state, np.array([1.0, 3.0]))),
                               [mass] * 3 + [3 * mass] * 3)
    common = dict(kn_particle=1e8, kn_wall=1e9, kn_ks_ratio=1.25, friction=0.5, wall_friction=0.0, local_damping=0.7,
                  timestep=1e-7, skin=1e-4, servo_steps=10)
    viscous = Physics(contact_damping_ratio=0.3, **common)
    np.testing.assert_allclose(viscous.wall_dashpot(np.array([mass])), 2 * 0.3 * np.sqrt(1e9 * mass))
    assert viscous.restitution == pytest.approx(np.exp(-np.pi * 0.3 / np.sqrt(1 - 0.09)))
    elastic = Physics(contact_damping_ratio=0.0, **common)
    assert elastic.restitution == 1.0 and elastic.wall_dashpot(np.array([mass]))[0] == 0.0


def test_ranks_cut_a_tall_sample_into_slabs():
    """Sub-domain boundary W/px + H/py is shortest for slabs across a 1 x 2 sample on 2 or 4 ranks, and for
    a 2 x 8 grid of the paper's 0.6 m x 1.2 m box on 16 (0.45 m against 0.675 m for 16 slabs)."""
    from gsmtools.dem.simulation import processor_grid

    assert processor_grid(1, 0.17, 0.34) == (1, 1)
    assert processor_grid(2, 0.17, 0.34) == (1, 2)
    assert processor_grid(4, 0.17, 0.34) == (1, 4)
    assert processor_grid(16, 0.6, 1.2) == (2, 8)
    assert processor_grid(2, 0.34, 0.17) == (2, 1)
