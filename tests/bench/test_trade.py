"""bench/trade.py's plan: one knob changed per level of the base, the base's own levels one shared setting,
the config's own point one level of the loading rate."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gsmtools.config import load_config
from gsmtools.dem.timestep import inertial_number


@pytest.fixture(scope="module")
def plan(repo_root):
    done = subprocess.run([sys.executable, "bench/trade.py", "--plan", "--samples", "SC0B", "SC20C",
                           "--replicates", "2"], cwd=repo_root, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return [json.loads(line) for line in done.stdout.splitlines()]


def test_every_knob_of_the_issue_has_its_levels(plan):
    levels = {}
    for p in plan:
        levels.setdefault(p["knob"], []).append(p["level"])
    assert {k: len(set(v)) for k, v in levels.items()} == {
        "loading_rate": 5, "damping": 3, "fines_mass_scaling": 2, "clump_tolerance": 3, "box_size": 3,
        "timestep_factor": 3, "sand_shape": 2}
    for knob in ("sand_shape", "fines_mass_scaling"):
        assert {p["sample"] for p in plan if p["knob"] == knob} == {"SC20C"}  # SC0B has no sand
    assert len(plan) == 17 * 2 * 2 + 4 * 2  # levels x samples x replicates, the sand's levels SC20C's only


def test_a_level_changes_its_knob_only_and_the_bases_own_levels_share_one_setting(plan, repo_root):
    cfg = load_config(repo_root / "config" / "config.yaml")
    dem = cfg["dem"]
    at_base = {p["setting"] for p in plan if p["is_base"]}
    assert len(at_base) == 1 and all(not p["changes"] for p in plan if p["is_base"])
    assert sum(p["is_base"] for p in plan) == 5 * 2 * 2 + 2 * 2  # one level of each knob
    by = {(p["knob"], p["level"]): p["changes"] for p in plan}
    # the config's own point: the base at the config's rate, the one level that is the study as configured
    study = [p for p in plan if p["is_study"]]
    assert {(p["knob"], p["level"]) for p in study} == {("loading_rate", "the config's")} and len(study) == 2 * 2
    assert study[0]["changes"] == {"dem.axial_strain_rate_per_s": dem["axial_strain_rate_per_s"]}
    rate = by[("loading_rate", "I = 0.004")]["dem.axial_strain_rate_per_s"]
    assert inertial_number(rate, dem["coarse_size_m"], dem["density_kg_m3"],
                           dem["confining_stress_Pa"]) == pytest.approx(4e-3)
    assert by[("loading_rate", "I = 0.004")]["dem.max_inertial_number"] >= 4e-3  # the limit lifted knowingly
    assert by[("damping", "dashpots 0.3")] == {"dem.local_damping": 0.0, "dem.contact_damping_ratio": 0.3}
    assert by[("timestep_factor", "0.35")] == {"dem.timestep_factor": 0.35}
    box = dem["boxes"][dem["scale"]]
    assert by[("box_size", "2 x")]["dem.boxes"][dem["scale"]] == {"width_m": 2 * box["width_m"],
                                                                    "height_m": 2 * box["height_m"]}
    assert by[("clump_tolerance", "all discs")]["clumps.max_discs"] == 1
    # the tight level: the reference's coarse tolerances, the sand as the config has it (sand_shape is its own knob)
    reference = load_config(repo_root / "config" / "reference.yaml")["clumps"]
    tight = by[("clump_tolerance", "tight")]
    assert {k: tight.get(f"clumps.{k}", v) for k, v in cfg["clumps"].items() if k.endswith("_coarse")} == {
        k: v for k, v in reference.items() if k.endswith("_coarse")}
    assert "clumps.sand_as_discs" not in tight
    assert by[("sand_shape", "discs")] == {"clumps.sand_as_discs": True}  # the demo's sand grains are clumps
    assert by[("sand_shape", "clumps")] == {}
    # replicates of a point: the same setting, their own run folders
    runs = [p["run"] for p in plan if p["knob"] == "damping" and p["level"] == "local 0.3" and p["sample"] == "SC0B"]
    assert len(set(runs)) == 2


def test_the_bases_runs_keep_their_names_when_the_configs_rate_changes(faked):
    """The curves' runs are measured around the base's rate: a new demo rate renames its own point only."""
    trade, _, _, cfg = faked
    faster = {**cfg, "dem": {**cfg["dem"], "axial_strain_rate_per_s": 2 * cfg["dem"]["axial_strain_rate_per_s"]}}

    def runs(c):
        return {(p["knob"], p["level"], p["sample"]): p["run"]
                for p in trade.plan(c, ["loading_rate", "damping"], ["SC0B"])}

    before, after = runs(cfg), runs(faster)
    for key, name in before.items():
        assert (after[key] == name) == (key[1] != "the config's"), key
    assert before[("loading_rate", "the base's", "SC0B")] == before[("damping", "local 0.7", "SC0B")]


def test_a_sand_setting_changed_keeps_the_sand_free_samples_runs_and_renames_the_others(faked):
    """A run is named by what its sample depends on: the sand's clumps are nothing to SC0B."""
    trade, _, _, cfg = faked
    changed = {**cfg, "clumps": {**cfg["clumps"], "sand_as_discs": not cfg["clumps"]["sand_as_discs"]}}
    coarse = {**cfg, "clumps": {**cfg["clumps"], "max_ei_error_coarse": 0.5 * cfg["clumps"]["max_ei_error_coarse"]}}

    def runs(c):
        return {(p["knob"], p["level"], p["sample"]): p["run"] for p in trade.plan(c, ["damping"], ["SC0B", "SC20C"])}

    before, after, other = runs(cfg), runs(changed), runs(coarse)
    for key, name in before.items():
        assert (after[key] == name) == (key[2] == "SC0B"), key  # SC20C's sand is now another
        assert other[key] != name, key  # the coarse bodies' clumps are every sample's


@pytest.fixture
def faked(repo_root, monkeypatch):
    """bench/trade.py imported with MPI faked, and a function that puts ``result(cfg, calls)`` in place of
    a run: returns the module, the list of the runs made and the demo config."""
    import types

    monkeypatch.syspath_prepend(str(repo_root / "bench"))
    monkeypatch.setitem(sys.modules, "mpi4py", types.SimpleNamespace(MPI=types.SimpleNamespace(COMM_WORLD=None)))
    import trade

    calls = []

    def install(result):
        def fake_run(comm, cfg, libraries, sample, run_dir, work, replicate):
            calls.append(run_dir.name)
            return result(cfg, calls)

        monkeypatch.setattr(trade, "run_variant", fake_run)

    return trade, calls, install, load_config(repo_root / "config" / "config.yaml")


def test_a_run_in_the_ledger_is_not_run_again_and_a_new_one_is_added_at_once(tmp_path, faked):
    """The trade spans sessions whose run folders are lost: its finished runs live in the ledger."""
    trade, calls, install, cfg = faked
    install(lambda cfg, calls: {"phi_p_deg": 40.0 + len(calls), "core_s": 10.0, "quasi_static": True,
                                "clumps": {"big": 1}})
    ledger = tmp_path / "trade_runs.json"
    first = trade.run(cfg, tmp_path, ["damping"], ["SC0B"], 1, tmp_path / "work", ledger)
    assert len(calls) == 3 and [r["phi_p_deg"] for r in first] == [41.0, 42.0, 43.0]
    kept = json.loads(ledger.read_text())
    assert set(kept) == set(calls) and all("clumps" not in r and r["commit"] for r in kept.values())
    again = trade.run(cfg, tmp_path, ["damping", "timestep_factor"], ["SC0B"], 1, tmp_path / "work", ledger)
    # damping's three and the config's timestep factor (its "local 0.7" run) come from the ledger
    assert len(calls) == 3 + 2 and [r["phi_p_deg"] for r in again][:3] == [41.0, 42.0, 43.0]
    assert len(json.loads(ledger.read_text())) == 5


def test_levels_run_only_the_runs_of_those_levels(tmp_path, faked):
    """``--levels``: the replicates of one level (the config's) without the knob's other levels."""
    trade, calls, install, cfg = faked
    install(lambda cfg, calls: {"phi_p_deg": 40.0, "core_s": 10.0, "quasi_static": True})
    rows = trade.run(cfg, tmp_path, ["damping", "loading_rate"], ["SC0B"], 2, tmp_path / "work",
                     tmp_path / "trade_runs.json", levels=["the config's"])
    assert {r["level"] for r in rows} == {"the config's"} and [r["replicate"] for r in rows] == [1, 2]
    assert len(calls) == 2 and len(set(calls)) == 2  # its two replicates, each run once


def test_a_failed_run_is_kept_as_its_levels_result_and_tabled_as_failed(tmp_path, faked):
    from gsmtools.dem.simulation import StageError

    trade, calls, install, cfg = faked

    def result(cfg, calls):
        if cfg["dem"]["timestep_factor"] == 0.35:
            raise StageError("discs shake at step 137200: the integration is unstable")
        return {key: 1.0 for key, _, _, _ in trade.QUANTITIES} | {"core_s": 10.0, "quasi_static": True}

    install(result)
    ledger = tmp_path / "trade_runs.json"
    for _ in range(2):  # the second time every run, the failed one too, comes from the ledger
        rows = trade.run(cfg, tmp_path, ["timestep_factor"], ["SC0B"], 1, tmp_path / "work", ledger)
    assert len(calls) == 3
    failed = [r for r in rows if r["level"] == "0.35"]
    assert len(failed) == 1 and "unstable" in failed[0]["failed"] and np.isnan(failed[0]["phi_p_deg"])
    pts = trade.points(rows)
    trade.compare(pts, None)
    md = trade.markdown({"knobs": ["timestep_factor"], "samples": ["SC0B"], "replicates": 1, "reference": None,
                         "provenance": {"commit": "c", "config_sha256": "0" * 64}, "points": pts, "settings": []})
    assert "| 0.35 | SC0B |" in md and "| failed |" in md and "Failed: 0.35, SC0B: discs shake" in md


def test_settings_are_weighed_on_the_samples_they_have_in_common(faked):
    """A setting run on the coarse samples only is compared with the study's runs of those samples."""
    trade = faked[0]

    def point(setting, sample, core_s, diff, is_study=False, quasi_static=3):
        return {"knob": "k", "level": setting, "sample": sample, "setting": setting, "is_study": is_study,
                "is_base": setting == "slow",
                "core_s": core_s, "diff": {"phi_p_deg": diff}, "ci95": {"phi_p_deg": 1.0},
                "within_ci": {"phi_p_deg": abs(diff) <= 1.2},
                "quasi_static": quasi_static, "runs": 3}

    pts = [point("study", "SC0B", 200, 0.5, True), point("study", "SC0C", 100, 0.1, True),
           point("study", "SC20B", 1000, 0.4, True),
           point("fast", "SC0B", 50, 2.0), point("fast", "SC0C", 40, 1.0),  # cheaper and worse: on the front
           point("slow", "SC0B", 400, 0.5), point("slow", "SC0C", 300, 0.3),  # dearer and worse: dominated
           # cheaper and closer than the study, but one run of six not quasi-static: neither on the front nor over it
           point("shaky", "SC0B", 60, 0.1, quasi_static=2), point("shaky", "SC0C", 60, 0.1),
           point("sand", "SC20B", 3000, -0.2)]
    groups = trade.settings_error(pts)
    assert [g["samples"] for g in groups] == [["SC0B", "SC0C"], ["SC20B"]]  # {all three}: the study alone
    coarse = {s["setting"]: s for s in groups[0]["settings"]}
    assert coarse["study as configured"]["core_s"] == 300 and coarse["study as configured"]["error_ci"] == 0.3
    assert coarse["k: fast"]["core_s"] == 90 and coarse["k: fast"]["error_ci"] == 1.5
    assert {k: s["pareto"] for k, s in coarse.items()} == {"study as configured": True, "k: fast": True,
                                                          "the base": False, "k: shaky": False}
    assert (coarse["k: shaky"]["quasi_static"], coarse["k: shaky"]["runs"]) == (5, 6)
    assert (coarse["k: fast"]["outside"], coarse["k: fast"]["compared"]) == (1, 2)
    sand = {s["setting"]: (s["core_s"], s["error_ci"], s["pareto"]) for s in groups[1]["settings"]}
    assert sand == {"study as configured": (1000, 0.4, True), "k: sand": (3000, 0.2, True)}
    md = trade.markdown({"knobs": [], "samples": ["SC0B", "SC0C", "SC20B"], "replicates": 1,
                         "reference": {"provenance": {"commit": "r" * 40}}, "points": [], "settings": groups,
                         "provenance": {"commit": "c", "config_sha256": "0" * 64}})
    assert "### On SC0B, SC0C" in md and "| the base | 700 | 0.40 | 0/2 | 6/6 |  |" in md
    assert "| k: shaky | 120 | 0.10 | 0/2 | 5/6 |  |" in md and "| k: sand | 3000 | 0.20 | 0/1 | 3/3 | yes |" in md
