"""The report's clump section: per-body shape errors, and the sand-as-discs simplification named."""

from __future__ import annotations

import numpy as np
import pytest

from gsmtools.clumps.shape_error import ShapeTolerance
from gsmtools.clumps.templates import build_templates, write_templates
from gsmtools.config import load_config
from gsmtools.report.clump_errors import clump_error_figure, clump_error_rows
from gsmtools.report.page import _clumps, _Page
from gsmtools.shapes.indexes import ShapeIndexSettings, measure

TOL = ShapeTolerance(0.03, 0.05, 0.9)


def _shapes() -> list[np.ndarray]:
    t = 2 * np.pi * np.arange(600) / 600
    return [np.column_stack([np.cos(t), np.sin(t)]), np.column_stack([2 * np.cos(t), np.sin(t)]),
            np.array([[0, 0], [3, 0], [3, 3], [0, 3]], dtype=float)]


@pytest.fixture(scope="module")
def clump_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("clumps")
    shapes = _shapes()
    ref = measure(shapes)
    paths = []
    for material, name, discs_only in (("ballast", "L_B", False), ("sand", "L_F", True)):
        t = build_templates(shapes, [1, 2, 3], ref, TOL, 24, ShapeIndexSettings(), material, name, discs_only)
        write_templates(folder / f"{material}.h5", t, {})
        paths.append(folder / f"{material}.h5")
    return paths


def test_rows_count_discs_and_errors(clump_files):
    from gsmtools.clumps.templates import read_templates

    ballast, sand = (read_templates(p) for p in clump_files)
    r = clump_error_rows(ballast)
    assert r["bodies"] == 3 and r["single_disc_pct"] == pytest.approx(100 / 3) and r["missed"] == 0
    assert r["hausdorff_p90"] <= 0.05
    s = clump_error_rows(sand)
    assert s["discs_mean"] == 1.0 and s["missed"] == 2  # one disc each: the ellipse and the square miss it
    # a 2:1 ellipse as its equal-area disc: the tips are sqrt(2)/2 - 1/2 d_eq away
    assert sand.hausdorff[1] == pytest.approx(np.sqrt(2) / 2 - 0.5, abs=0.005)


def test_section_names_the_simplification_and_shows_the_figure(tmp_path, clump_files, repo_root):
    from gsmtools.clumps.templates import read_templates

    cfg = load_config(repo_root / "config" / "config.yaml")
    figure = tmp_path / "figures" / "clump_errors.png"
    figure.parent.mkdir()
    clump_error_figure([read_templates(p) for p in clump_files], figure)
    page = _Page(tmp_path / "report", {"clump_errors": figure})
    _clumps(page, cfg, clump_files)
    html = "\n".join(page.parts)
    assert "Simplification: every sand grain (L_F) is one disc" in html
    assert "ballast grain" not in html
    assert "../figures/clump_errors.png" in html
    assert f"Hausdorff &lt;= {cfg['clumps']['max_hausdorff_coarse']} d_eq" in html
