"""The study figures are drawn from analysis files, one PNG per stem."""

from pathlib import Path

import pytest

from gsmtools.analysis.run import AnalysisSettings, analyse_run
from gsmtools.analysis.series import read_series, write_series
from gsmtools.report.figures import STUDY_FIGURES, study_figures

RUN = Path(__file__).resolve().parents[1] / "data" / "analysis" / "T10C_shear.h5"


def test_every_study_figure_is_written(tmp_path):
    series = []
    for name, coarse, sc in (("A", "cobble", 10), ("B", "ballast", 0)):
        path = tmp_path / f"{name}.h5"
        write_series(path, name, {"coarse": coarse, "sand_content_percent": sc},
                     analyse_run(RUN, AnalysisSettings()), {"residual_window": 0.2})
        series.append(read_series(path))
    out = {stem: tmp_path / f"{stem}.png" for stem in STUDY_FIGURES}
    study_figures(series, out)
    for path in out.values():
        assert path.read_bytes()[:4] == b"\x89PNG"


def test_no_samples_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="no analysed samples"):
        study_figures([], {})
