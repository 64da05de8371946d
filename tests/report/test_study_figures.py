"""The study figures are drawn from analysis files, one PNG per stem."""

from pathlib import Path

import pytest
from matplotlib import colormaps
from matplotlib.colors import to_hex

from gsmtools.analysis.run import AnalysisSettings, analyse_run
from gsmtools.analysis.series import read_series, write_series
from gsmtools.report.figures import STUDY_FIGURES, TYPE_COLOURS, study_figures

from png_checks import colour_mask, pixels

RUN = Path(__file__).resolve().parents[1] / "data" / "analysis" / "T10C_shear.h5"
BY_SC = (to_hex(colormaps["viridis"](0.0)), to_hex(colormaps["viridis"](0.85)))  # SC 0 and SC 10 (the top)
SERIES = {  # the colours each figure's series take, for the two samples below (gsmtools.report.figures)
    "fig13_friction_angle": BY_SC, "fig15_volumetric_strain": BY_SC, "fig17_coordination": BY_SC,
    "fig19_sliding": BY_SC, "fig21_anisotropy": BY_SC,
    "fig14_peak_residual": ("C0", "C1"),  # peak and residual friction angle
    "fig16_normal_force": tuple(TYPE_COLOURS.values()), "fig18_coordination_parts": tuple(TYPE_COLOURS.values()),
    "fig20_eq28": ("C0", "C1", "C2"),
    "fig22_anisotropy_sc": ("C0", "C1", "C2"),  # a_c, a_n, a_t
}


def test_every_study_figure_draws_each_of_its_series(tmp_path):
    series = []
    for name, coarse, sc in (("A", "cobble", 10), ("B", "ballast", 0)):
        path = tmp_path / f"{name}.h5"
        write_series(path, name, {"coarse": coarse, "sand_content_percent": sc},
                     analyse_run(RUN, AnalysisSettings()), {"residual_window": 0.2})
        series.append(read_series(path))
    out = {stem: tmp_path / f"{stem}.png" for stem in STUDY_FIGURES}
    study_figures(series, out)
    assert set(SERIES) == set(STUDY_FIGURES)
    for stem, path in out.items():
        image = pixels(path)
        drawn = {c: int(colour_mask(image, c).sum()) for c in SERIES[stem]}
        assert min(drawn.values()) >= 100, f"{stem}: a series is missing, pixels per series colour {drawn}"


def test_no_samples_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="no analysed samples"):
        study_figures([], {})
