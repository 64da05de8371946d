"""The random shape model: validation, determinism, and library-like statistics."""

import dataclasses

import numpy as np
import pytest

from gsmtools.scenes.shape_model import DEFAULT_SHAPE_MODELS, ShapeModel, mean_ei, tune_to_mean_ei
from gsmtools.shapes.indexes import measure
from gsmtools.shapes.polygon import signed_area

BASE = dict(size_mm_mean=10.0, size_mm_sd=2.0, elongation_mean=0.8, elongation_sd=0.1, angularity=0.5, roughness=0.01)


@pytest.mark.parametrize(
    "field, value",
    [("size_mm_mean", 0.0), ("size_mm_sd", 10.0), ("elongation_mean", 1.2), ("elongation_mean", 0.0),
     ("angularity", 1.5), ("roughness", 0.2), ("roughness", -0.01)],
)
def test_bad_parameters_raise(field, value):
    with pytest.raises(ValueError, match=field):
        ShapeModel(**{**BASE, field: value})


def test_outlines_are_ccw_centred_and_sized():
    model = ShapeModel(**BASE)
    outlines = model.sample(np.random.default_rng(0), 50, n_vertices=160)
    assert all(xy.shape == (160, 2) for xy in outlines)
    areas = np.array([signed_area(xy) for xy in outlines])
    assert (areas > 0).all()
    assert np.allclose([xy.mean(axis=0) for xy in outlines], 0, atol=0.3)
    diameters = np.sqrt(4 * areas / np.pi)
    assert diameters.mean() == pytest.approx(10.0, rel=0.1)


def test_same_seed_same_outlines():
    model = DEFAULT_SHAPE_MODELS["ballast"]
    a = model.sample(np.random.default_rng(3), 5)
    b = model.sample(np.random.default_rng(3), 5)
    c = model.sample(np.random.default_rng(4), 5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.allclose(a[0], c[0])


@pytest.mark.parametrize("angularity, elongation", [(0.0, 1.0), (0.0, 0.5), (1.0, 0.6)])
def test_extreme_parameters_give_expected_elongation(angularity, elongation):
    model = ShapeModel(10.0, 0.0, elongation, 0.0, angularity, 0.0)
    ei = measure(model.sample(np.random.default_rng(1), 20))["EI"]
    assert ei == pytest.approx(np.full(20, elongation), abs=0.05)
    assert ei.mean() == pytest.approx(elongation, abs=0.02)


def test_default_models_resemble_the_libraries():
    """Mean EI near the paper's libraries (ballast ~0.7, cobble 0.88, sand 0.92); ballast most angular."""
    rng = np.random.default_rng(2024)
    stats = {m: measure(model.sample(rng, 200)) for m, model in DEFAULT_SHAPE_MODELS.items()}
    assert stats["ballast"]["EI"].mean() == pytest.approx(0.70, abs=0.03)
    assert stats["cobble"]["EI"].mean() == pytest.approx(0.88, abs=0.03)
    assert stats["sand"]["EI"].mean() == pytest.approx(0.92, abs=0.03)
    assert stats["ballast"]["AI"].mean() > stats["cobble"]["AI"].mean()
    assert stats["sand"]["size"].mean() == pytest.approx(1.0, rel=0.1)


@pytest.mark.parametrize("material, target", [("cobble", 0.8807), ("sand", 0.9183)])
def test_config_models_hit_the_papers_mean_ei(demo_config, material, target):
    """The demo's shape knobs give the paper's library means (tune_to_mean_ei over 1500 outlines moves
    elongation_mean by less than 0.004 from them).

    Oracle: the standard error of a mean over 600 outlines is about 0.07 / sqrt(600) = 0.003,
    so a fresh seed lands within 0.01 (three standard errors) of the target.
    """
    model = ShapeModel(**demo_config["materials"][material]["shape"])
    assert mean_ei(model, seed=99, n=600) == pytest.approx(target, abs=0.01)


def test_tuning_reaches_a_target_and_refuses_an_impossible_one():
    model = ShapeModel(10.0, 1.0, 0.5, 0.05, 0.3, 0.0)
    tuned = tune_to_mean_ei(model, 0.75, seed=1, n=60, tol=0.005)
    assert mean_ei(tuned, seed=1, n=60) == pytest.approx(0.75, abs=0.005)
    assert dataclasses.replace(tuned, elongation_mean=model.elongation_mean) == model
    with pytest.raises(ValueError, match="out of reach"):
        tune_to_mean_ei(model, 0.1, seed=1, n=20)
