"""How quasi-static is the shearing, and what the rate, the sand's density scaling and the damping change.

    python bench/quasi_static.py --runs results/runs --out bench/results          # every case (hours)
    python bench/quasi_static.py --runs results/runs --out bench/results --only rate_1e-03

Starts from the demo's packings of SC0B, SC20B, SC0C and SC20C (run ``snakemake --cores 2``
first, or its ``pack`` targets) and shears each, with the demo config's shearing knobs, in
each case:

* ``rate_I``: inertial number I = 4e-3, 1e-3, 3e-4, 1e-4 (rate = I / (d sqrt(rho / p))),
  local damping 0.7, the sand's density scaled (the demo's settings but the rate);
* ``true_masses``: I = 1e-3 with the sand's true masses (``dem.shearing_fines_mass_scaling``
  off: the timestep about 5x smaller), sand-bearing samples only;
* ``dashpots``: I = 1e-3 with viscous dashpots of 0.3 of critical on every contact and no
  local damping (the viscous option), instead of local damping;
* ``lab_frame``: I = 1e-3 with local damping in the lab frame (PFC's) instead of relative to
  the walls' affine deformation (``dem.local_damping_frame``).

Each run goes through the MPI driver (one rank) to ``--final-strain`` and is analysed; its
figures go to ``quasi_static/{case}_{sample}.json`` under ``--out`` as soon as it ends, so an
interrupted bench resumes where it stopped (the run files stay in ``--work``, not in the
repository). The table: the quasi-static figures (median and largest contact-vs-wall gap
after 1 % strain, worst opposite-wall difference over 1 % of strain, unbalanced-force
ratio), phi_p, phi_c, eps_v at the end, Z at the critical state, and the core-seconds (CPU
time of the driver). Writes ``quasi_static.json``, ``.md`` and ``quasi_static.png``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

import yaml

from gsmtools.config import validate_config
from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.run_digest import canonical_sha256

SAMPLES = ("SC0B", "SC20B", "SC0C", "SC20C")
RATES = (4e-3, 1e-3, 3e-4, 1e-4)
QUANTITIES = ("phi_p", "phi_c", "volumetric_strain_end", "Z_cs")


def cases() -> dict[str, dict]:
    """Case name -> changes to the demo's dem section (inertial number instead of the rate)."""
    out = {f"rate_{i:.0e}": {"inertial_number": i} for i in RATES}
    out["true_masses"] = {"inertial_number": 1e-3, "shearing_fines_mass_scaling": False, "sand_only": True}
    out["dashpots"] = {"inertial_number": 1e-3, "local_damping": 0.0, "contact_damping_ratio": 0.3}
    out["lab_frame"] = {"inertial_number": 1e-3, "local_damping_frame": "lab"}
    return out


def shear_params(dem: dict, change: dict, sample_h5: Path, final_strain: float) -> dict:
    """The shearing parameters of one case (the demo's, changed)."""
    dem = dict(dem)
    dem.update({k: v for k, v in change.items() if k not in ("inertial_number", "sand_only")})
    scale = dem["coarse_size_m"] * math.sqrt(dem["density_kg_m3"] / dem["confining_stress_Pa"])
    dem["axial_strain_rate_per_s"] = change["inertial_number"] / scale
    dem["max_inertial_number"] = 1.0
    dem["final_axial_strain"] = final_strain
    params, _ = stage_params("shear", dem_knobs(dem, "shear"), sample_h5)
    return params


def provenance(dem: dict, pack: Path) -> dict:
    """Where a row comes from: the code's commit, a digest of the config's dem section and of the packing."""
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip() or "unknown"
    return {"commit": commit, "dem_config_digest": canonical_sha256(dem)[:12],
            "pack_digest": hashlib.sha256(pack.read_bytes()).hexdigest()[:12]}


def run_case(name: str, change: dict, sample: str, runs: Path, work: Path, dem: dict, final_strain: float) -> dict:
    """Shear one sample in one case and analyse it; the row of the table."""
    from gsmtools.analysis.run import AnalysisSettings, analyse_run
    from gsmtools.dem.lammps_env import mpirun, subprocess_env

    folder = work / name / sample
    folder.mkdir(parents=True, exist_ok=True)
    params = shear_params(dem, change, runs / sample / "sample.h5", final_strain)
    (folder / "shear.json").write_text(json.dumps(params))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [str(mpirun()), "-np", "1", sys.executable, "-m", "gsmtools.dem.driver", "shear",
           str(runs / sample / "pack.h5"), str(folder / "shear.h5"), "--params", str(folder / "shear.json"),
           "--checkpoint", str(folder / "ck")]
    with open(folder / "shear.log", "w") as log:
        subprocess.run(cmd, env=subprocess_env(), stderr=log, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    summary = analyse_run(folder / "shear.h5", AnalysisSettings()).summary
    row = {"case": name, "sample": sample, "inertial_number": change["inertial_number"],
           "rate_per_s": params["axial_strain_rate_per_s"], "timestep_s": params["timestep_s"],
           "fines_mass_scale": params["fines_mass_scale"], "local_damping": params["local_damping"],
           "local_damping_affine": params.get("local_damping_affine", 0.0),
           "contact_damping_ratio": params["contact_damping_ratio"], "final_axial_strain": final_strain,
           "core_seconds": cpu, "wall_seconds": time.perf_counter() - t0,
           **{q: summary[q] for q in QUANTITIES}, **{k: v for k, v in summary.items() if k.startswith("qs_")},
           **provenance(dem, runs / sample / "pack.h5")}
    return row


def table(rows: list[dict]) -> str:
    lines = ["# Quasi-static shearing: rate, density scaling, damping", "",
             "Demo packings sheared on one rank (`python bench/quasi_static.py`); gaps and wall differences over the "
             "frames past 1 % strain, in % (gap: contact / wall stress - 1, larger axis; walls: worst 1 %-strain mean "
             "of top vs bottom or left vs right); QS: the quasi-static verdict of gsmtools.analysis.quasistatic.", "",
             "| case | sample | I | gap median | gap max | walls | unbalanced median | QS | phi_p | phi_c "
             "| eps_v end (%) | Z_cs | core-s |",
             "|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|"]
    origins = sorted({(r.get("commit", "?"), r.get("dem_config_digest", "?")) for r in rows})
    lines[2:2] = ["Rows from " + "; ".join(f"commit {c}, dem config digest {d}" for c, d in origins)
                  + " (`provenance` in quasi_static.json: also each packing's digest).", ""]
    for r in sorted(rows, key=lambda r: (SAMPLES.index(r["sample"]), r["case"])):
        gap_med = max(r["qs_gap_xx_median"], r["qs_gap_yy_median"])
        gap_max = max(r["qs_gap_xx_max"], r["qs_gap_yy_max"])
        walls = max(r["qs_axial_walls_worst_1pct"], r["qs_lateral_walls_worst_1pct"])
        lines.append(f"| {r['case']} | {r['sample']} | {r['inertial_number']:.0e} | {100 * gap_med:.2f} | "
                     f"{100 * gap_max:.2f} | {100 * walls:.2f} | {r['qs_unbalanced_median']:.2e} | "
                     f"{'yes' if r['qs_quasi_static'] == 1.0 else 'no'} | {r['phi_p']:.1f} | {r['phi_c']:.1f} | "
                     f"{100 * r['volumetric_strain_end']:.2f} | {r['Z_cs']:.2f} | {r['core_seconds']:.0f} |")
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.4), layout="constrained")
    ax_gap, ax_phi, ax_cost = fig.subplots(1, 3)
    for k, sample in enumerate(SAMPLES):
        rate = sorted((r for r in rows if r["sample"] == sample and r["case"].startswith("rate_")),
                      key=lambda r: r["inertial_number"])
        if not rate:
            continue
        i = [r["inertial_number"] for r in rate]
        ax_gap.loglog(i, [100 * max(r["qs_gap_xx_max"], r["qs_gap_yy_max"]) for r in rate], "o-", color=f"C{k}",
                      label=sample)
        ax_phi.semilogx(i, [r["phi_p"] for r in rate], "o-", color=f"C{k}", label=f"{sample} $\\varphi_p$")
        ax_phi.semilogx(i, [r["phi_c"] for r in rate], "s--", color=f"C{k}")
        ax_cost.loglog(i, [r["core_seconds"] for r in rate], "o-", color=f"C{k}", label=sample)
    ax_gap.axhline(5.0, color="k", lw=0.8, ls=":")
    ax_gap.set(xlabel="inertial number I", ylabel="largest contact-vs-wall gap past 1 % (%)",
               title="gap (dotted: the 5 % criterion)")
    ax_phi.set(xlabel="inertial number I", ylabel="friction angle (deg)", title="$\\varphi_p$ (o), $\\varphi_c$ (s)")
    ax_cost.set(xlabel="inertial number I", ylabel="core-seconds", title="cost")
    for ax in (ax_gap, ax_phi, ax_cost):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("results/runs"))
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--work", type=Path, default=Path("/tmp/gsm-quasi-static"))
    parser.add_argument("--final-strain", type=float, default=0.30)
    parser.add_argument("--only", nargs="*", help="case names (default: all)")
    parser.add_argument("--samples", nargs="*", default=list(SAMPLES))
    args = parser.parse_args()
    cfg = validate_config(yaml.safe_load(args.config.read_text()))
    done_dir = args.out / "quasi_static"
    done_dir.mkdir(parents=True, exist_ok=True)
    chosen = {k: v for k, v in cases().items() if not args.only or k in args.only}
    for name, change in chosen.items():
        for sample in args.samples:
            if change.get("sand_only") and cfg["samples"][sample]["sand_content_percent"] == 0:
                continue
            out = done_dir / f"{name}_{sample}.json"
            if out.exists():
                continue
            if not (args.runs / sample / "pack.h5").exists():
                sys.exit(f"{args.runs / sample / 'pack.h5'} is missing: "
                         f"run `snakemake --cores 2 {args.runs / sample}/pack.h5`")
            print(f"{name} {sample} ...", flush=True)
            row = run_case(name, change, sample, args.runs, args.work, cfg["dem"], args.final_strain)
            out.write_text(json.dumps(row, indent=2))
            print(f"  {row['core_seconds']:.0f} core-s, quasi-static {row['qs_quasi_static'] == 1.0}", flush=True)
    rows = [json.loads(p.read_text()) for p in sorted(done_dir.glob("*.json"))]
    text = table(rows)
    (args.out / "quasi_static.json").write_text(json.dumps({"rows": rows}, indent=2))
    (args.out / "quasi_static.md").write_text(text)
    figure(rows, args.out / "quasi_static.png")
    print(text)


if __name__ == "__main__":
    main()
