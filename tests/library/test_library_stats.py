"""Fig. 11 statistics: fits recover known distributions; figure and JSON are written."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.image import imread

from gsmtools.library.stats import fit_index, library_stats, plot_fig11, stats_figure, write_stats
from gsmtools.library.store import write_library

from png_checks import cells_with


def test_normal_fit_recovers_mean_and_sd():
    x = np.random.default_rng(1).normal(0.82, 0.07, 5000)
    s = fit_index(x)
    assert s["normal"]["mean"] == pytest.approx(0.82, rel=0.03)
    assert s["normal"]["sd"] == pytest.approx(0.07, rel=0.03)
    assert s["better_fit"] == "normal"
    assert s["normal"]["ks"] < s["cauchy"]["ks"]


def test_cauchy_fit_recovers_location_and_scale():
    x = 0.15 + 0.02 * np.random.default_rng(2).standard_cauchy(5000)
    s = fit_index(x)
    assert s["cauchy"]["location"] == pytest.approx(0.15, rel=0.03)
    assert s["cauchy"]["scale"] == pytest.approx(0.02, rel=0.05)
    assert s["better_fit"] == "cauchy"


def test_histogram_is_a_density():
    s = fit_index(np.random.default_rng(3).uniform(0, 2, 1000), bins=20)
    edges, density = np.array(s["histogram"]["edges"]), np.array(s["histogram"]["density"])
    assert len(edges) == 21 and np.sum(density * np.diff(edges)) == pytest.approx(1.0)


def test_constant_index_has_no_fit():
    s = fit_index(np.zeros(10))
    assert s["normal"] is None and s["cauchy"] is None and s["sd"] == 0.0


def _libs(make_library, rng, materials):
    return [
        make_library(m, EI=np.clip(rng.normal(0.8, 0.08, 300), 0, 1), AI=0.1 + 0.02 * rng.standard_cauchy(300) ** 2,
                     Rg=np.abs(rng.normal(0.02, 0.01, 300)))
        for m in materials
    ]


def test_rows_follow_the_order_given(make_library, rng):
    """The rule gives the libraries in the config's materials order (ballast, cobble, sand: Fig. 11's rows)."""
    stats = library_stats(_libs(make_library, rng, ["sand", "ballast", "cobble"]))
    assert [e["library_name"] for e in stats["libraries"]] == ["L_F", "L_B", "L_C"]
    assert set(stats["libraries"][0]["indexes"]) == {"EI", "AI", "Rg"}


@pytest.mark.parametrize("materials", [["ballast"], ["ballast", "sand"], ["ballast", "cobble", "sand"]])
def test_fig11_png(tmp_path, make_library, rng, materials):
    stats = library_stats(_libs(make_library, rng, materials))
    plot_fig11(tmp_path / "fig11.png", stats)
    image = imread(tmp_path / "fig11.png")
    assert image.shape[0] > 300 * len(materials) and image.shape[1] > 1000
    rows = len(materials)
    for colour in ("0.78", "tab:blue", "tab:red"):  # histogram bars, normal fit, Lorentz fit
        assert cells_with(tmp_path / "fig11.png", colour, rows, 3) == 3 * rows, colour  # in every panel


def test_stats_figure_writes_json_and_png(tmp_path, make_library, rng):
    paths = []
    for lib in _libs(make_library, rng, ["ballast", "cobble"]):
        paths.append(tmp_path / f"{lib.material}.h5")
        write_library(paths[-1], lib, {})
    stats = stats_figure(paths, tmp_path / "fig.png", tmp_path / "stats.json")
    assert json.loads((tmp_path / "stats.json").read_text()) == stats
    assert cells_with(tmp_path / "fig.png", "0.78", 2, 3) == 6  # a histogram in each of the 2 x 3 panels
    with pytest.raises(ValueError, match="at least one"):
        stats_figure([], tmp_path / "f.png", tmp_path / "s.json")


def test_write_stats_round_trip(tmp_path):
    stats = {"libraries": [{"material": "sand", "indexes": {"EI": fit_index(np.linspace(0, 1, 50))}}]}
    write_stats(tmp_path / "s.json", stats)
    assert json.loads((tmp_path / "s.json").read_text()) == stats


def test_cauchy_fit_refused_when_half_the_values_tie():
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.normal(0, 1e-17, 60), rng.uniform(0.01, 0.2, 40)])  # round-off ties
    s = fit_index(x)
    assert s["cauchy"] is None and s["normal"] is not None and s["better_fit"] == "normal"
    assert fit_index(x[25:])["cauchy"] is not None
