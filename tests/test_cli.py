"""The `gsm` verbs end to end: build, query to DXF and PNG, measure outlines, refuse bad configs."""

import csv
import json
import subprocess
import sys

import ezdxf
import numpy as np
import pytest
import yaml

from gsmtools.library.store import read_library

GSM = [sys.executable, "-m", "gsmtools.cli"]


def gsm(*args, cwd=None):
    return subprocess.run([*GSM, *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd)


@pytest.fixture(scope="module")
def small_study(tmp_path_factory, repo_root):
    """A ballast library built through the CLI from two small scenes."""
    tmp = tmp_path_factory.mktemp("cli")
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    cfg["materials"]["ballast"]["scenes"].update(count=2, image_size_px=384)
    config = tmp / "config.yaml"
    config.write_text(yaml.safe_dump(cfg))
    steps = [
        ("scenes", "generate", "--material", "ballast", "--out", tmp / "scenes.h5", "--config", config),
        ("contours", "extract", tmp / "scenes.h5", "--out", tmp / "contours.h5", "--config", config),
        ("library", "build", tmp / "contours.h5", "--out", tmp / "lib.h5", "--config", config),
    ]
    for step in steps:
        out = gsm(*step)
        assert out.returncode == 0, out.stderr
    return tmp, config


def test_query_exports_dxf_that_ezdxf_reads_back(small_study):
    tmp, _ = small_study
    lib = read_library(tmp / "lib.h5")
    lo, hi = np.quantile(lib.EI, [0.25, 0.75])
    out = gsm("library", "query", tmp / "lib.h5", "--ei", f"{lo}:{hi}", "--size", "0:", "--out", tmp / "sel.dxf",
              "--png", tmp / "sel.png")
    assert out.returncode == 0, out.stderr
    expected = np.flatnonzero((lib.EI >= lo) & (lib.EI <= hi))
    assert f"{len(expected)} of the library's records match" in out.stdout
    doc = ezdxf.readfile(tmp / "sel.dxf")
    assert doc.header["$INSUNITS"] == 4  # millimetres
    polylines = list(doc.modelspace().query("LWPOLYLINE"))
    assert len(polylines) == len(expected) and all(p.closed for p in polylines)
    selected = [lib.contours[i] for i in expected]
    for p in polylines:
        pts = np.array([(x, y) for x, y, *_ in p.get_points()])
        assert min(np.abs(pts - c).max() for c in selected if c.shape == pts.shape) < 1e-6
    assert (tmp / "sel.png").stat().st_size > 0


def test_empty_query_is_an_error(small_study):
    tmp, _ = small_study
    out = gsm("library", "query", tmp / "lib.h5", "--ei", "2:3", "--out", tmp / "none.dxf")
    assert out.returncode == 2 and "lib.h5" in out.stderr
    assert not (tmp / "none.dxf").exists()


def test_measure_csv_of_a_circle_and_a_square(tmp_path):
    rows = [("circle", 10 * np.cos(t), 10 * np.sin(t)) for t in np.linspace(0, 2 * np.pi, 400, endpoint=False)]
    rows += [("square", x, y) for x, y in [(0, 0), (20, 0), (20, 20), (0, 20)]]
    src = tmp_path / "outlines.csv"
    with src.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["contour_id", "x", "y"])
        w.writerows(rows)
    out = gsm("shapes", "measure", src, "--out", tmp_path / "m.json")
    assert out.returncode == 0, out.stderr
    recs = {r["contour_id"]: r for r in json.loads((tmp_path / "m.json").read_text())["records"]}
    assert recs["circle"]["EI"] == pytest.approx(1, abs=1e-3) and recs["circle"]["AI"] < 1e-3
    assert recs["circle"]["size"] == pytest.approx(20, rel=1e-3)
    assert recs["square"]["size"] == pytest.approx(np.sqrt(4 * 400 / np.pi), rel=1e-3)
    assert recs["square"]["AI"] > 0.3


def test_bad_config_fails_before_any_work(tmp_path, repo_root):
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    cfg["samples"]["SC10B"]["sand_content_percent"] = 140
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    out = gsm("scenes", "generate", "--material", "ballast", "--out", tmp_path / "s.h5", "--config", bad)
    assert out.returncode == 2
    assert "samples.SC10B.sand_content_percent" in out.stderr and "<= 100" in out.stderr
    assert not (tmp_path / "s.h5").exists()


def test_clumps_and_sample_verbs(small_study):
    tmp, config = small_study
    out = gsm("clumps", tmp / "lib.h5", "--out", tmp / "clumps.h5", "--config", config)
    assert out.returncode == 0, out.stderr
    out = gsm("sample", "SC0B", "--coarse", tmp / "clumps.h5", "--out", tmp / "sample.h5", "--config", config)
    assert out.returncode == 0, out.stderr
    from gsmtools.dem.sample import read_sample

    sample = read_sample(tmp / "sample.h5")
    assert sample.n_sand == 0 and sample.n_coarse > 100
    assert (tmp / "sample.png").stat().st_size > 0
    out = gsm("sample", "SC10B", "--coarse", tmp / "clumps.h5", "--out", tmp / "s10.h5", "--config", config)
    assert out.returncode == 2 and "sand" in out.stderr  # SC > 0 needs sand templates
