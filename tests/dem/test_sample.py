"""Loose gravel-sand samples: counts by solid area, masses, rigid bodies, no overlap, HDF5, errors."""

import math
import time

import h5py
import numpy as np
import pytest
from scipy.spatial import cKDTree

from gsmtools.clumps.arcs import union_area
from gsmtools.dem.plot import write_preview_png
from gsmtools.dem.sample import (
    ATOM_FIELDS,
    BODY_FIELDS,
    BodyTemplates,
    SampleSpec,
    body_counts,
    generate_sample,
    read_sample,
    write_sample,
)

from png_checks import nearest_colour_shares

ELLIPSE_J = math.pi / 4 * (0.5 + 0.125) / 4  # ellipse of area pi/4 with axes ratio 2: A (a^2 + b^2) / 4

SAND = BodyTemplates(xyr=[np.array([[0.0, 0.0, 0.5]])], polar_moment=[math.pi / 32], number=[7])
COARSE = BodyTemplates(
    xyr=[
        np.array([[-0.35, 0.0, 0.3], [0.0, 0.0, 0.36], [0.35, 0.0, 0.3]]),  # elongated, symmetric
        np.array([[-0.3, -0.1, 0.3], [0.05, 0.05, 0.35], [0.3, 0.15, 0.25], [0.3, 0.4, 0.12]]),  # asymmetric
        np.array([[0.0, 0.0, 0.5]]),
    ],
    polar_moment=[ELLIPSE_J, 0.11, math.pi / 32],
    number=[101, 102, 103],
)


def demo_spec(**kw) -> SampleSpec:
    base = dict(width_m=0.10, height_m=0.20, sand_content=0.2, seed=11)
    return SampleSpec(**{**base, **kw})


@pytest.fixture(scope="module")
def mixture():
    return generate_sample(demo_spec(), COARSE, SAND)


def test_discs_of_different_bodies_never_overlap_and_stay_in_box(mixture):
    s = mixture
    xy = np.column_stack([s.atom_x, s.atom_y])
    pairs = cKDTree(xy).query_pairs(2 * s.atom_radius.max(), output_type="ndarray")
    pairs = pairs[s.atom_body[pairs[:, 0]] != s.atom_body[pairs[:, 1]]]
    gap = np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1) - s.atom_radius[pairs].sum(axis=1)
    assert gap.min() >= -1e-15
    xlo, xhi, ylo, yhi = s.box
    r = s.atom_radius
    assert (s.atom_x - r >= xlo).all() and (s.atom_x + r <= xhi).all()
    assert (s.atom_y - r >= ylo).all() and (s.atom_y + r <= yhi).all()


def test_box_is_target_scaled_by_sqrt_loose_factor(mixture):
    s = math.sqrt(demo_spec().loose_factor)
    assert mixture.box == pytest.approx((0.0, 0.10 * s, 0.0, 0.20 * s))
    assert (mixture.width_m, mixture.height_m) == (0.10, 0.20)
    assert mixture.solid_fraction == pytest.approx(0.80 / s**2, abs=0.01)


@pytest.mark.parametrize("sc", [0.1, 0.2, 0.3])
def test_sand_content_and_total_area_match_targets(sc):
    spec = SampleSpec(0.17, 0.34, sand_content=sc, seed=2)
    s = generate_sample(spec, COARSE, SAND)
    assert abs(s.sand_content_by_area - sc) < 0.01
    a_coarse = math.pi / 4 * spec.coarse_size_m**2
    assert abs(s.body_area.sum() - 0.80 * 0.17 * 0.34) < a_coarse
    assert (s.n_coarse, s.n_sand) == body_counts(spec)
    assert set(s.atom_type[s.atom_body <= s.n_coarse]) == {1} and set(s.atom_type[s.atom_body > s.n_coarse]) == {2}


def test_sand_free_and_sand_only_samples():
    gravel = generate_sample(demo_spec(sand_content=0.0), COARSE, None)
    assert gravel.n_sand == 0 and gravel.n_coarse > 0 and gravel.sand_content_by_area == 0.0
    assert set(gravel.atom_type) == {1}
    sand = generate_sample(demo_spec(width_m=0.04, height_m=0.05, sand_content=1.0), None, SAND)
    assert sand.n_coarse == 0 and sand.n_sand == round(0.8 * 0.04 * 0.05 / (math.pi / 4 * 1.5e-3**2))
    assert sand.sand_content_by_area == 1.0 and set(sand.atom_type) == {2}


def test_masses_and_inertias_follow_template_formulas(mixture):
    s, rho = mixture, 2600.0
    sand = s.body_class == "sand"
    r = s.d_eq[sand] / 2
    assert np.allclose(s.mass[sand], rho * math.pi * r**2, rtol=1e-14)
    assert np.allclose(s.inertia[sand], s.mass[sand] * r**2 / 2, rtol=1e-14)
    coarse = ~sand
    assert np.allclose(s.mass[coarse], rho * math.pi / 4 * 7.5e-3**2, rtol=1e-14)
    assert np.allclose(s.inertia[coarse], rho * COARSE.polar_moment[s.template[coarse]] * 7.5e-3**4, rtol=1e-14)
    assert np.array_equal(s.number[coarse], COARSE.number[s.template[coarse]])
    assert set(s.template[coarse]) == {0, 1, 2}  # all templates drawn


def test_discs_are_rigid_transforms_of_the_templates(mixture):
    s = mixture
    start = np.concatenate([[0], np.cumsum(s.n_discs)])
    assert np.array_equal(s.atom_body, np.repeat(s.body_id, s.n_discs))
    assert np.array_equal(s.body_id, np.arange(1, s.n_bodies + 1)) and s.atom_id[-1] == s.n_atoms
    for b in range(s.n_bodies):
        tpl = (COARSE if s.body_class[b] == "coarse" else SAND).xyr[s.template[b]] * s.d_eq[b]
        c, si = math.cos(s.angle[b]), math.sin(s.angle[b])
        sl = slice(start[b], start[b + 1])
        assert np.allclose(s.atom_x[sl], s.x[b] + c * tpl[:, 0] - si * tpl[:, 1], rtol=0, atol=1e-15)
        assert np.allclose(s.atom_y[sl], s.y[b] + si * tpl[:, 0] + c * tpl[:, 1], rtol=0, atol=1e-15)
        assert np.allclose(s.atom_radius[sl], tpl[:, 2], rtol=1e-15, atol=0)


def test_same_seed_same_sample_other_seed_other_sample(mixture):
    again = generate_sample(demo_spec(), COARSE, SAND)
    other = generate_sample(demo_spec(seed=12), COARSE, SAND)
    for name in (*BODY_FIELDS, *ATOM_FIELDS):
        assert np.array_equal(getattr(mixture, name), getattr(again, name)), name
    assert not np.array_equal(mixture.x, other.x)


def test_templates_given_as_any_object_with_the_three_fields():
    class Lead:  # what the lead's adapter provides: plain lists and arrays
        xyr = [np.array([[0.0, 0.0, 0.5]])]
        polar_moment = np.array([math.pi / 32])
        number = np.array([3])

    s = generate_sample(demo_spec(width_m=0.05, height_m=0.05, sand_content=0.0), Lead(), None)
    assert s.n_coarse > 0 and set(s.number) == {3}


def test_box_smaller_than_a_coarse_body_names_the_box_size():
    with pytest.raises(ValueError, match="width_m"):
        generate_sample(demo_spec(width_m=0.005, height_m=0.005, sand_content=0.0), COARSE, None)
    narrow = demo_spec(width_m=0.005, height_m=0.5, sand_content=0.0)  # bodies of 7.5 mm, box 6.3 mm wide
    with pytest.raises(ValueError, match="width_m"):
        generate_sample(narrow, BodyTemplates([np.array([[0.0, 0.0, 0.5]])], [math.pi / 32], [1]), None)


def test_too_dense_generation_box_names_loose_factor():
    with pytest.raises(ValueError, match="loose_factor"):
        generate_sample(demo_spec(width_m=0.06, height_m=0.06, sand_content=0.0, loose_factor=1.05), COARSE, None)


def test_missing_templates_and_bad_specs_raise():
    with pytest.raises(ValueError, match="sand templates"):
        generate_sample(demo_spec(sand_content=0.2), COARSE, None)
    with pytest.raises(ValueError, match="coarse templates"):
        generate_sample(demo_spec(sand_content=0.5), None, SAND)
    for bad in (dict(loose_factor=1.0), dict(sand_content=1.2), dict(packed_solid_fraction=1.0),
                dict(width_m=-1.0), dict(seed=-3)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            demo_spec(**bad)
    with pytest.raises(ValueError, match="polar_moment"):
        BodyTemplates([np.array([[0.0, 0.0, 0.5]])], [0.05], [1])  # below a disc's pi/32
    with pytest.raises(ValueError, match="xyr"):
        BodyTemplates([np.array([[0.0, 0.0, -0.5]])], [0.1], [1])


def test_hdf5_round_trip_is_exact(mixture, tmp_path):
    path = tmp_path / "sample.h5"
    write_sample(path, mixture, {"dem": {"seed": 11}})
    back = read_sample(path)
    assert back.box == mixture.box and (back.width_m, back.height_m) == (mixture.width_m, mixture.height_m)
    for name in (*BODY_FIELDS, *ATOM_FIELDS):
        a, b = getattr(mixture, name), getattr(back, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    with h5py.File(path) as f:
        assert f["bodies/mass"].attrs["unit"] == "kg/m" and f["atoms/atom_x"].attrs["unit"] == "m"
        assert f["bodies/x"].shape == (mixture.n_bodies,)


def test_failed_write_leaves_no_file(mixture, tmp_path):
    broken = mixture.__class__(**{**mixture.__dict__, "mass": np.array([object()] * mixture.n_bodies)})
    with pytest.raises(TypeError):
        write_sample(tmp_path / "sample.h5", broken)
    assert list(tmp_path.iterdir()) == []


def test_preview_draws_every_body_in_its_class_colour(mixture, tmp_path):
    """The sand's share of the coloured pixels is its share of the bodies' disc-union area (within 15 %:
    anti-aliased coarse-on-white edges are nearer the light sand colour, +10 % measured)."""
    path = tmp_path / "preview.png"
    write_preview_png(path, mixture)
    discs = np.column_stack([mixture.atom_x, mixture.atom_y, mixture.atom_radius])
    union = np.array([union_area(discs[mixture.atom_body == b]) for b in mixture.body_id])
    sand_area = union[mixture.body_class == "sand"].sum() / union.sum()
    shares = nearest_colour_shares(path, {"coarse": "#8c6d46", "sand": "#e8b04a", "paper": "white", "ink": "black"})
    coarse_px, sand_px = shares["coarse"], shares["sand"]
    assert coarse_px > 0.05 and sand_px > 0.005
    assert sand_px / (coarse_px + sand_px) == pytest.approx(sand_area, rel=0.15)


def test_five_thousand_body_mixture_generates():
    spec = SampleSpec(0.13, 0.26, sand_content=0.3, seed=5)
    t0 = time.perf_counter()
    s = generate_sample(spec, COARSE, SAND)
    print(f"\n{s.n_coarse} coarse + {s.n_sand} sand bodies, {s.n_atoms} discs in {time.perf_counter() - t0:.2f} s")
    assert s.n_bodies > 4500 and abs(s.sand_content_by_area - 0.3) < 0.01


def test_multi_disc_sand_grains_are_rigid_bodies_of_class_sand():
    """LAMMPS types follow the disc count, the analysis class follows the library: a sand grain of
    two discs is a rigid body (type 1) with the polygon's mass, and its frame row says "sand"."""
    from gsmtools.dem.stages import frame_bodies
    from gsmtools.dem.state import state_from_sample

    sand = BodyTemplates(xyr=[np.array([[-0.2, 0.0, 0.35], [0.2, 0.0, 0.35]]), np.array([[0.0, 0.0, 0.5]])],
                         polar_moment=[ELLIPSE_J, math.pi / 32], number=[8, 9])
    s = generate_sample(demo_spec(width_m=0.05, height_m=0.05, sand_content=0.5), COARSE, sand)
    state = state_from_sample(s)
    two = np.flatnonzero((s.body_class == "sand") & (s.n_discs == 2))
    lone = np.flatnonzero(s.n_discs == 1)
    assert two.size > 0 and lone.size > 0
    body_type = np.zeros(s.n_bodies + 1, dtype=np.int64)
    body_type[state.atoms["atom_body"]] = state.atoms["atom_type"]
    assert set(body_type[s.body_id[two]]) == {1} and set(body_type[s.body_id[lone]]) == {2}
    rigid = dict(zip(state.bodies["body_id"].tolist(), state.bodies["mass"].tolist()))
    for b in two:
        assert rigid[int(s.body_id[b])] == pytest.approx(2600.0 * math.pi / 4 * s.d_eq[b] ** 2)
    table = frame_bodies(state, s.body_class)
    np.testing.assert_array_equal(table["id"], s.body_id)
    np.testing.assert_array_equal(table["class"], s.body_class)
