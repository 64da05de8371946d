"""The speed/accuracy trade: each knob of the demo against the converged reference, with its cost.

    python bench/trade.py --config config/config.yaml --libraries results/library --out bench/results
    python bench/trade.py --knobs loading_rate timestep_factor --samples SC0B SC20C   # a part of it
    python bench/trade.py --knobs damping --levels "local 0.3" --replicates 3        # one level's runs
    python bench/trade.py --plan                                                      # what it would run

Each level of a knob of ``KNOBS`` is the base (:func:`base`: the study of ``--config`` at the
loading rate ``BASE_RATE_PER_S``, 0.35 /s, the demo's when the curves were measured) with that one
knob changed, the others at the base's values (the base level of every knob is one and the same
run). The config's own point is the loading-rate level "the config's" (the demo's 0.2 /s). Each
sample of ``--samples`` runs at each level on one rank (``bench/variant_runs.py``:
generated, packed, sheared and analysed as the rules do; resumable, the run folders under
``--work`` kept). The knobs, their levels and what each changes:

* ``loading_rate``: the inertial number I = rate d sqrt(rho / p) of 4e-3, 1e-3, the base's
  (3.0e-4), the config's (the demo's 1.7e-4) and 1e-4 (``dem.axial_strain_rate_per_s``; the
  quasi-static limit lifted above 1e-3);
* ``damping``: local damping 0.7 (the paper's, the base's), 0.3, and none with contact dashpots
  of 0.3 of critical;
* ``fines_mass_scaling``: the sand as heavy as the lightest coarse body in shearing (the
  base's) or its true mass;
* ``clump_tolerance``: one disc per body, the demo's tolerances, and the tight tolerances
  of ``bench/variant_runs.py`` (0.02 / 0.035 / 0.93, the reference's) with the sand as the
  config has it;
* ``sand_shape``: sand grains one disc each or clumps of the config's sand tolerances (the
  base's); samples with sand only;
* ``box_size``: 0.5, 1 and 2 times the config's box, the same aspect;
* ``timestep_factor``: 0.1, 0.2 (the base's) and 0.35 of the critical timestep.

Why a base apart from the config: the curves (days of runs) were measured around the demo at
0.35 /s; the demo then slowed to 0.2 /s, because at 0.35 /s about one run in 16 had a frame whose
contact stress was more than 5 % off the walls' (README, "Quick start"). Measured around the
config, every level would have to be run again; around the base they keep their runs, and the
demo's own point is the one level run at its rate.

With ``--replicates N`` each level and sample runs N times from independent packings (the
seeds of the study's replicates) and is tabled as the mean with its 95 % CI (Student t):
the scatter between packings is as large as many knobs' effects (the quick run's three
timestep factors moved phi_c by 7 degrees), so a single run per point measures the packing
as much as the knob.

Against the reference (``bench/results/reference.json``: ``make reference``, then
``bench/reference.py``): per level and sample, the difference of phi_p, phi_c, eps_v at the
end, Z_cs, a_c, a_n and a_t from the reference's mean, and whether it lies within the 95 %
band of that difference (the two CIs combined; for a point of one run, the reference's
prediction interval for one more run, its CI times sqrt(n + 1)). Writes ``trade.json`` and ``.md`` and the
figures ``trade_{knob}.png`` (core-seconds of a run on x, the difference on y with the
point's CI, the reference's CI as a band around 0) and ``trade_pareto.png`` (a panel per group
of samples that two or more settings ran, the largest first: each such setting's core-seconds
on them against its mean error in units of the reference's CI, the settings no other beats on
both marked). Without a reference the values themselves are tabled and drawn, and
the Pareto plot is left out.

Every finished run is kept in ``trade_runs.json`` beside the results (its row and the commit
that made it; a run's name holds the digest of what the sample's run depends on,
``gsmtools.run_digest.run_digest``: a change of the sand's settings leaves SC0B's runs valid), and a run
found there is not run again: the trade, days on two cores, grows across sessions whose run
folders are lost. A run that fails (the stability guards stop an unstable integration) is kept
as the result of its level, with its message, and tabled as failed. Two processes, one per
core with their own ``--samples`` and ``--work``, share it (it is written under a lock); a last
run over every sample then finds all its runs there and tables them.

``--quick`` shrinks the box to 0.06 m x 0.12 m and shears to 3 % only: a check that the
script runs, not a measurement.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import copy
import fcntl
import json
import logging
import math
import sys
import tempfile
import time
from pathlib import Path

from gsmtools.analysis.replicates import t_interval
from gsmtools.config import load_config
from gsmtools.dem import lammps_env
from gsmtools.dem.simulation import StageError
from gsmtools.dem.timestep import inertial_number
from gsmtools.report.measured import TRADE_QUANTITIES as QUANTITIES
from gsmtools.report.measured import difference_band
from gsmtools.run_digest import run_digest

from bench_io import provenance, save
from variant_runs import TOLERANCE_SETS, clumps_config, digest, run_variant, shrink_to_quick


def _rate(cfg: dict, inertial: float) -> dict:
    dem = cfg["dem"]
    per_unit = inertial_number(1.0, dem["coarse_size_m"], dem["density_kg_m3"], dem["confining_stress_Pa"])
    return {"axial_strain_rate_per_s": inertial / per_unit,
            "max_inertial_number": max(dem["max_inertial_number"], 1.01 * inertial)}


def _box(cfg: dict, factor: float) -> dict:
    dem = cfg["dem"]
    box = dem["boxes"][dem["scale"]]
    return {"boxes": {**dem["boxes"], dem["scale"]: {"width_m": factor * box["width_m"],
                                                     "height_m": factor * box["height_m"]}}}


#: The loading rate (/s) of the base the knobs are measured around: the demo's until it slowed to 0.2 /s.
BASE_RATE_PER_S = 0.35


def base(cfg: dict) -> dict:
    """The study config at the base's loading rate, ``BASE_RATE_PER_S`` (its other settings the config's)."""
    out = copy.deepcopy(cfg)
    out["dem"]["axial_strain_rate_per_s"] = BASE_RATE_PER_S
    return out


#: Knob -> levels: (label, function of the study config giving the changed ``dem`` values, or
#: for the clumps (:data:`CLUMP_KNOBS`) the changed values of a tolerance set of bench/variant_runs.py).
CLUMP_KNOBS = ("clump_tolerance", "sand_shape")
#: Knobs only samples with sand have (the others' runs would repeat the config's).
SAND_KNOBS = ("fines_mass_scaling", "sand_shape")
KNOBS = {
    "loading_rate": [*((f"I = {i:g}", lambda c, i=i: _rate(c, i)) for i in (4e-3, 1e-3)),
                     ("the base's", lambda c: {}),
                     ("the config's", lambda c: {"axial_strain_rate_per_s": c["dem"]["axial_strain_rate_per_s"]}),
                     ("I = 0.0001", lambda c: _rate(c, 1e-4))],
    "damping": [("local 0.7", lambda c: {"local_damping": 0.7, "contact_damping_ratio": 0.0}),
                ("local 0.3", lambda c: {"local_damping": 0.3, "contact_damping_ratio": 0.0}),
                ("dashpots 0.3", lambda c: {"local_damping": 0.0, "contact_damping_ratio": 0.3})],
    "fines_mass_scaling": [("scaled", lambda c: {"shearing_fines_mass_scaling": True}),
                           ("true masses", lambda c: {"shearing_fines_mass_scaling": False})],
    "clump_tolerance": [("all discs", TOLERANCE_SETS["all discs"]), ("demo", TOLERANCE_SETS["demo"]),
                        ("tight", {k: v for k, v in TOLERANCE_SETS["tight"].items() if k != "sand_as_discs"})],
    "sand_shape": [("discs", {"sand_as_discs": True}), ("clumps", {"sand_as_discs": False})],
    "box_size": [(f"{f:g} x", lambda c, f=f: _box(c, f)) for f in (0.5, 1.0, 2.0)],
    "timestep_factor": [(f"{f:g}", lambda c, f=f: {"timestep_factor": f}) for f in (0.1, 0.2, 0.35)],
}


def variant(cfg: dict, knob: str, level) -> dict:
    """The base (:func:`base`) of the study config with one knob at one level."""
    out = base(cfg)
    if knob in CLUMP_KNOBS:
        out["clumps"] = clumps_config(cfg, level)
    else:
        out["dem"] = {**out["dem"], **level(cfg)}
    return out


def plan(cfg: dict, knobs: list[str], samples: list[str], replicates: int = 1,
         levels: list[str] | None = None) -> list[dict]:
    """Every (knob, level, sample, replicate) to run; ``setting`` digests the variant config, so equal
    variants (every knob's level that is the base's own) share their runs, and ``run`` names the
    run by the settings the sample depends on (:func:`gsmtools.run_digest.run_digest`), so that a sample keeps
    its runs when a setting it never uses changes. A sample without sand has no level of
    :data:`SAND_KNOBS`. ``levels``: only the levels of these labels (e.g. "the config's"), all when None."""
    rows, at_base = [], base(cfg)
    for knob in knobs:
        for label, level in KNOBS[knob]:
            if levels is not None and label not in levels:
                continue
            v = variant(cfg, knob, level)
            setting = digest(v)
            changes = {f"{section}.{k}": v[section][k] for section in ("dem", "clumps")
                       for k in v[section] if v[section][k] != at_base[section][k]}
            for sample in samples:
                if knob in SAND_KNOBS and cfg["samples"][sample]["sand_content_percent"] == 0:
                    continue
                run = f"{sample}-{run_digest(v, sample)[:12]}"
                for k in range(1, replicates + 1):
                    rows.append({"knob": knob, "level": label, "sample": sample, "replicate": k,
                                 "is_study": v == cfg, "is_base": v == at_base, "setting": setting,
                                 "changes": changes,
                                 "run": run + (f"-r{k}" if k > 1 else ""), "config": v})
    return rows


def points(rows: list[dict]) -> list[dict]:
    """The runs of each (knob, level, sample) as one point: mean and 95 % CI half width (Student t, NaN
    with one replicate) of every quantity, the mean core-seconds of a run, and how many runs were
    quasi-static."""
    groups = {}
    for r in rows:
        groups.setdefault((r["knob"], r["level"], r["sample"]), []).append(r)
    out = []
    for (knob, level, sample), runs in groups.items():
        point = {"knob": knob, "level": level, "sample": sample, "setting": runs[0]["setting"],
                 "is_study": runs[0]["is_study"], "is_base": runs[0]["is_base"], "runs": len(runs),
                 "core_s": sum(r["core_s"] for r in runs) / len(runs),
                 "quasi_static": sum(bool(r["quasi_static"]) for r in runs),
                 "failed": [r["failed"] for r in runs if "failed" in r]}
        for key, _, _, _ in QUANTITIES:
            point[key], point[f"{key}_ci95"] = t_interval([r[key] for r in runs])
        out.append(point)
    return out


def compare(pts: list[dict], reference: dict | None) -> None:
    """Add to each point its difference from the reference's mean and whether it lies within the 95 %
    band of that difference (:func:`gsmtools.report.measured.difference_band`: the reference's and
    the point's CIs combined, or for a point of one run the reference's prediction interval)."""
    ref = {r["sample"]: r for r in reference["rows"]} if reference else {}
    for p in pts:
        r = ref.get(p["sample"])
        p["diff"], p["within_ci"], p["ci95"] = {}, {}, {}
        for key, column, factor, _ in QUANTITIES:
            if r is None or not math.isfinite(p[key]):  # no reference, or every run of the point failed
                continue
            d = factor * p[key] - r[column]["mean"]
            band = difference_band(r[column]["ci95"], r["replicates"], factor * p[f"{key}_ci95"])
            p["diff"][key], p["ci95"][key] = d, r[column]["ci95"]
            p["within_ci"][key] = bool(abs(d) <= band)


def settings_error(pts: list[dict]) -> list[dict]:
    """The settings compared on each group of samples that two or more of them ran: per group (its
    ``samples``, largest first) and setting that ran all of them, the core-seconds of one run of
    each sample, summed, the mean |difference| over those samples and quantities in units of the
    reference's CI, how many of the differences lie outside their 95 % band (``outside`` of
    ``compared``: one quantity far off hides in a mean over seven), how many of those runs
    were quasi-static, and whether no other setting of the group whose runs all were is both
    cheaper and closer (its Pareto front: a run that is not the quasi-static experiment is no
    answer to weigh, however close its numbers). A setting is compared on the samples it has in
    common with the others: the trade's levels run on some samples before others (the sand
    samples cost 5-8 times the coarse ones), and a setting measured on SC0B and SC0C only is
    still weighed against the base's runs of those two."""
    by = {}
    for p in pts:
        s = by.setdefault(p["setting"], {"labels": set(), "points": {}})
        s["labels"].add("study as configured" if p["is_study"] else "the base" if p["is_base"]
                        else f"{p['knob']}: {p['level']}")
        s["points"][p["sample"]] = p
    sets = sorted({frozenset(s["points"]) for s in by.values()}, key=lambda g: (-len(g), sorted(g)))
    groups = []
    for group in sets:
        members = [s for s in by.values() if group <= s["points"].keys()]
        if len(members) < 2:
            continue
        rows = []
        for s in members:
            mine = [s["points"][x] for x in group]
            errors = [abs(d) / p["ci95"][k] for p in mine for k, d in p["diff"].items() if p["ci95"][k] > 0]
            rows.append({"setting": " / ".join(sorted(s["labels"])), "core_s": sum(p["core_s"] for p in mine),
                         "error_ci": sum(errors) / len(errors) if errors else math.nan,
                         "outside": sum(not w for p in mine for w in p["within_ci"].values()),
                         "compared": sum(len(p["within_ci"]) for p in mine),
                         "quasi_static": sum(p["quasi_static"] for p in mine), "runs": sum(p["runs"] for p in mine)})
        weighed = [s for s in rows if s["quasi_static"] == s["runs"] and math.isfinite(s["error_ci"])]
        for s in rows:
            s["pareto"] = s in weighed and not any(
                o is not s and o["core_s"] <= s["core_s"] and o["error_ci"] <= s["error_ci"]
                and (o["core_s"] < s["core_s"] or o["error_ci"] < s["error_ci"]) for o in weighed)
        groups.append({"samples": sorted(group), "settings": sorted(rows, key=lambda s: s["core_s"])})
    return groups


def _ledger(path: Path, run: str | None = None, row: dict | None = None) -> dict:
    """The run ledger at ``path`` ({} before the first run), with ``run``'s ``row`` added and written back
    when given. Under a lock, read and written whole, so that one trade process per core (each
    with its own ``--samples``) can share the ledger."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = json.loads(path.read_text()) if path.exists() else {}
        if run is not None:
            done[run] = row
            part = path.with_suffix(".part")
            part.write_text(json.dumps(done, indent=1, sort_keys=True))
            part.replace(path)
    return done


def run(cfg: dict, libraries: Path, knobs: list[str], samples: list[str], replicates: int, work: Path,
        ledger: Path, collect: bool = False, levels: list[str] | None = None) -> list[dict]:
    """Every run of the plan, each taken from the ledger ``ledger`` (JSON: run name -> result row with
    the commit that made it) when there, else run and added to it at once; so a trade spread over
    sessions whose run folders are lost keeps every run that finished. ``collect``: the runs of
    the ledger only, nothing run (the others are named on stderr). ``levels``: as :func:`plan`."""
    from mpi4py import MPI

    commit = provenance(cfg)["commit"]
    rows, missing = [], []
    for p in plan(cfg, knobs, samples, replicates, levels):
        done = _ledger(ledger)
        if p["run"] not in done and collect:
            missing.append(f"{p['knob']} {p['level']} {p['sample']} r{p['replicate']}")
            continue
        if p["run"] not in done:
            t0 = time.process_time()
            try:
                result = run_variant(MPI.COMM_WORLD, p["config"], libraries, p["sample"], work / p["run"], work,
                                     p["replicate"])
                kept = {k: v for k, v in result.items() if k != "clumps"}
            except StageError as exc:  # an unstable or crashed run is a result of its level: kept, not rerun
                print(f"{p['run']} ({p['knob']} {p['level']}, {p['sample']}) failed: {exc}", file=sys.stderr)
                kept = {"failed": str(exc), "core_s": time.process_time() - t0, "quasi_static": False}
            done = _ledger(ledger, p["run"], kept | {"commit": commit})
        row = {k: v for k, v in p.items() if k != "config"} | {key: math.nan for key, _, _, _ in QUANTITIES}
        row |= done[p["run"]]
        rows.append(row)
        print(json.dumps(row), flush=True)
    if missing:
        print(f"{len(missing)} runs of the plan not yet in {ledger}: {'; '.join(missing)}", file=sys.stderr)
    return rows


def markdown(result: dict) -> str:
    ref, prov = result["reference"], result["provenance"]
    lines = ["# The speed/accuracy trade, one knob at a time (one core, one rank)", "",
             f"Each level: the base (the config at {BASE_RATE_PER_S:g} /s, the demo's rate when the curves were "
             "measured; the config's own point is the loading-rate level \"the config's\") with that knob changed; "
             f"samples {', '.join(result['samples'])}, "
             f"up to {result['replicates']} replicate(s) each, the runs done of a point counted under QS runs (mean; "
             "+- its 95 % CI with more than one). "
             + ("Differences from the reference's mean (bench/results/reference.md, its commit "
                f"{ref['provenance']['commit'][:10]}); `*`: outside the 95 % band of the difference (the CIs "
                "combined; one run: the reference's prediction interval)."
                if ref else "No reference yet (bench/results/reference.json: `make reference`, then "
                "bench/reference.py): the values themselves."), ""]
    labels = [label for _, _, _, label in QUANTITIES]
    for knob in result["knobs"]:
        lines += [f"## {knob}", "", "| level | sample | core-s a run | " + " | ".join(labels) + " | QS runs |",
                  "|---|---|---:|" + "---:|" * len(labels) + "---|"]
        for p in (p for p in result["points"] if p["knob"] == knob):
            cells = []
            for k, _, f, _ in QUANTITIES:
                ci = f"+-{f * p[f'{k}_ci95']:.2g}" if math.isfinite(p[f"{k}_ci95"]) else ""
                if ref:
                    cells.append(f"{p['diff'][k]:+.3g}{ci}{'' if p['within_ci'][k] else '*'}" if k in p["diff"]
                                 else "-")
                else:
                    cells.append(f"{f * p[k]:.3g}{ci}")
            if len(p["failed"]) == p["runs"]:
                cells = ["failed"] * len(QUANTITIES)
            lines.append(f"| {p['level']} | {p['sample']} | {p['core_s']:.0f} | " + " | ".join(cells)
                         + f" | {p['quasi_static']}/{p['runs']} |")
        lines.append("")
        lines += [f"Failed: {p['level']}, {p['sample']}: {message}" for p in result["points"]
                  if p["knob"] == knob for message in p["failed"]]
        if lines[-1] != "":
            lines.append("")
    if ref and result["settings"]:
        lines += ["## Every setting: cost and error", "", "Each table weighs the settings that ran the same samples: "
                  "core-s, one run of each of them; error, the mean |difference| over those samples and the "
                  "quantities, in units of the reference's 95 % CI; outside, the differences outside their 95 % "
                  "band (`*` above) of those compared; QS runs, those of its runs that were quasi-static; "
                  "Pareto: no other setting of the table whose runs all were is both cheaper and closer (a "
                  "setting with a run that was not is left off the front).", ""]
        for group in result["settings"]:
            lines += [f"### On {', '.join(group['samples'])}", "",
                      "| setting | core-s | error (CIs) | outside | QS runs | Pareto |", "|---|---:|---:|---|---|---|"]
            lines += [f"| {s['setting']} | {s['core_s']:.0f} | {s['error_ci']:.2f} | {s['outside']}/{s['compared']} "
                      f"| {s['quasi_static']}/{s['runs']} | {'yes' if s['pareto'] else ''} |"
                      for s in group["settings"]]
            lines.append("")
    lines += [f"Commit {prov['commit']}, config SHA-256 {prov['config_sha256'][:16]}.", ""]
    return "\n".join(lines)


def figures(result: dict, out: Path) -> list[Path]:
    """``trade_{knob}.png`` per knob and, with a reference, ``trade_pareto.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    def log_cost_axis(ax, label: str) -> None:
        """Core-seconds on a log axis labelled at 1, 2 and 5 of each decade (the runs span less than one)."""
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(label)

    ref = result["reference"]
    paths = []
    for knob in result["knobs"]:
        rows = [p for p in result["points"] if p["knob"] == knob]
        fig, axes = plt.subplots(2, 4, figsize=(15, 6.5))
        for ax, (key, _, factor, label) in zip(axes.flat, QUANTITIES):
            for i, sample in enumerate(result["samples"]):
                mine = [r for r in rows if r["sample"] == sample]
                colour = f"C{i}"
                y = [r["diff"].get(key, math.nan) if ref else factor * r[key] for r in mine]
                err = [factor * r[f"{key}_ci95"] if math.isfinite(r[f"{key}_ci95"]) else 0.0 for r in mine]
                ax.errorbar([r["core_s"] for r in mine], y, yerr=err, fmt="o-", color=colour, capsize=2, label=sample)
                for r, yy in zip(mine, y):
                    ax.annotate(r["level"], (r["core_s"], yy), fontsize=6, xytext=(2, 2), textcoords="offset points")
                if ref and mine and key in mine[0]["ci95"]:
                    ax.axhspan(-mine[0]["ci95"][key], mine[0]["ci95"][key], color=colour, alpha=0.12)
            if ref:
                ax.axhline(0.0, color="k", lw=0.6)
            log_cost_axis(ax, "core-seconds")
            ax.set_ylabel(("difference of " if ref else "") + label)
        axes.flat[-1].axis("off")
        axes.flat[0].legend(fontsize=7)
        fig.suptitle(f"{knob}: " + ("difference from the reference (band: its 95 % CI)" if ref else
                                    "values (no reference yet)"))
        fig.tight_layout()
        paths.append(out / f"trade_{knob}.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    if ref and result["settings"]:
        groups = result["settings"]
        fig, axes = plt.subplots(1, len(groups), figsize=(7 * len(groups), 5), squeeze=False)
        for ax, group in zip(axes[0], groups):
            for s in group["settings"]:
                ax.plot(s["core_s"], s["error_ci"], "o" if s["quasi_static"] == s["runs"] else "x",
                        color="C3" if s["pareto"] else "C7")
                ax.annotate(s["setting"], (s["core_s"], s["error_ci"]), fontsize=6, xytext=(2, 2),
                            textcoords="offset points")
            front = [s for s in group["settings"] if s["pareto"]]
            ax.plot([s["core_s"] for s in front], [s["error_ci"] for s in front], "-", color="C3",
                    label="Pareto front")
            ax.axhline(1.0, color="k", lw=0.6, ls="--", label="within the reference's CI on average")
            ax.plot([], [], "x", color="C7", label="a run not quasi-static: off the front")
            log_cost_axis(ax, f"core-seconds ({', '.join(group['samples'])})")
            ax.set_ylabel("mean |difference| / reference CI")
            ax.legend(fontsize=7)
        fig.tight_layout()
        paths.append(out / "trade_pareto.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--libraries", type=Path, default=Path("results/library"))
    parser.add_argument("--samples", nargs="+", default=["SC0B", "SC20B", "SC0C", "SC20C"])
    parser.add_argument("--knobs", nargs="+", choices=list(KNOBS), default=list(KNOBS))
    parser.add_argument("--reference", type=Path, default=None,
                        help="the reference's result (default bench/results/reference.json; none with --quick)")
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "gsm-trade",
                        help="run folders, kept for resuming")
    parser.add_argument("--replicates", type=int, default=1,
                        help="runs per level and sample from independent packings (3 for CIs of the points)")
    parser.add_argument("--levels", nargs="+", default=None,
                        help="only these levels of the knobs (labels as trade.md names them, e.g. \"the config's\")")
    parser.add_argument("--plan", action="store_true", help="print what would run (JSON lines) and stop")
    parser.add_argument("--collect", action="store_true", help="table the runs of the ledger only, running none")
    parser.add_argument("--quick", action="store_true", help="small box, 3 %% strain: does the script run")
    args = parser.parse_args()
    cfg = load_config(args.config)
    name = "trade"
    if args.quick:
        shrink_to_quick(cfg)
        name = "trade_quick"
    missing = [s for s in args.samples if s not in cfg["samples"]]
    if missing:
        raise SystemExit(f"samples {missing} are not in {args.config}")
    if args.plan:
        for p in plan(cfg, args.knobs, args.samples, args.replicates, args.levels):
            print(json.dumps({k: v for k, v in p.items() if k != "config"}))
        return
    ref_path = args.reference or (None if args.quick else Path("bench/results/reference.json"))
    reference = json.loads(ref_path.read_text()) if ref_path is not None and ref_path.exists() else None
    lammps_env.preload_mpi()
    logging.basicConfig(level=logging.WARNING)
    out = args.out if not args.quick else Path(tempfile.gettempdir())
    rows = run(cfg, args.libraries, args.knobs, args.samples, args.replicates, args.work / name,
               out / f"{name}_runs.json", args.collect, args.levels)
    if not rows:
        raise SystemExit(f"no run of the plan is in {out / f'{name}_runs.json'} yet: run bench/trade.py "
                         "without --collect")
    pts = points(rows)
    compare(pts, reference)
    result = {"knobs": args.knobs, "samples": args.samples, "replicates": args.replicates,
              "reference": reference and {"provenance": reference["provenance"]}, "provenance": provenance(cfg),
              "rows": rows, "points": pts, "settings": settings_error(pts) if reference else []}
    save(out, name, result, markdown(result))
    figures(result, out)


if __name__ == "__main__":
    main()
