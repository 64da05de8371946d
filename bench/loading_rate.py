"""Loading rate against accuracy: inertial number vs friction angles, dilation and servo error.

    python bench/loading_rate.py --clumps results/clumps --out bench/results

Packs one coarse-only sample per coarse material (box ``--box`` m, default 0.06 x 0.12, the
study's knobs otherwise, seeded), then shears that same packing at each rate of ``--rates``
(1/s) to the study's final strain, one core, one rank, side by side in this run. From the
walls: mobilised friction angle sin(phi) = (s_a - s_l) / (s_a + s_l) (s_a axial, s_l lateral
wall stress), its peak phi_p (over a running mean of 0.5 % strain) and its mean phi_c over the
residual window of the config; volumetric strain at the end; the lateral servo's error (mean
and worst interval); wall-clock time. Writes ``loading_rate.json`` and ``.md``, with each
figure's change against the slowest rate.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import copy
import json
import logging
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from gsmtools.config import derived_seed, load_config
from gsmtools.dem import lammps_env
from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.pipeline import make_sample

from bench_io import save

RATES = (1.0, 2.0, 5.0, 10.0)


def friction_angles(path: Path, residual_window: float) -> dict:
    """Peak and residual mobilised friction angle (degrees), end volumetric strain, servo error."""
    with h5py.File(path, "r") as f:
        stress = f["history/wall_stress"][...]
        strain = f["history/axial_strain"][...]
        walls = f["history/walls"][...]
        summary = json.loads(f.attrs["summary"])
    axial, lateral = stress[:, 2:].mean(axis=1), stress[:, :2].mean(axis=1)
    sin_phi = (axial - lateral) / (axial + lateral)
    window = max(1, int(round(0.005 / max(np.median(np.diff(strain)), 1e-12))))
    smooth = np.convolve(sin_phi, np.ones(window) / window, mode="valid")
    area = (walls[:, 1] - walls[:, 0]) * (walls[:, 3] - walls[:, 2])
    final = strain[-1]
    residual = strain >= final * (1.0 - residual_window)
    deviation = lateral / 2e5 - 1.0
    return {"phi_p_deg": float(np.degrees(np.arcsin(np.clip(smooth.max(), -1, 1)))),
            "phi_c_deg": float(np.degrees(np.arcsin(np.clip(sin_phi[residual].mean(), -1, 1)))),
            "volumetric_strain_end": float(1.0 - area[-1] / area[0]),
            "lateral_mean_abs_error": float(np.mean(np.abs(deviation[strain >= 0.01]))),
            "lateral_worst_error": float(summary["worst_lateral_deviation_after_1pct"]),
            "steps": int(summary["steps"])}


def run(cfg: dict, clumps: Path, box: tuple[float, float], rates: tuple[float, ...], work: Path) -> dict:
    from mpi4py import MPI

    from gsmtools.dem.driver import run_stage

    comm = MPI.COMM_WORLD
    cfg = copy.deepcopy(cfg)
    dem = cfg["dem"]
    dem["boxes"][dem["scale"]] = {"width_m": box[0], "height_m": box[1]}
    dem["max_inertial_number"] = 1.0  # this bench measures what the limit guards against
    rows = []
    coarse = sorted({m for m, c in cfg["materials"].items() if c["class"] == "coarse"})
    for material in coarse:
        name = f"SC0{material[0].upper()}"
        folder = work / name
        folder.mkdir(parents=True, exist_ok=True)
        sample = folder / "sample.h5"
        make_sample({"coarse": material, "sand_content_percent": 0}, dem_knobs(dem, "sample"),
                    derived_seed(cfg, "sample", name), clumps / f"{material}.h5", None, sample, folder / "sample.png")
        params, _ = stage_params("pack", dem_knobs(dem, "pack"), sample)
        (folder / "pack.json").write_text(json.dumps(params))
        run_stage(comm, "pack", sample, folder / "pack.h5", folder / "pack.json", folder / "ckpt")
        for rate in rates:
            dem["axial_strain_rate_per_s"] = rate
            params, inertial = stage_params("shear", dem_knobs(dem, "shear"), sample)
            (folder / "shear.json").write_text(json.dumps(params))
            out = folder / f"shear_{rate:g}.h5"
            t0 = time.perf_counter()
            run_stage(comm, "shear", folder / "pack.h5", out, folder / "shear.json", folder / "ckpt")
            row = {"sample": name, "rate_per_s": rate, "inertial_number": inertial,
                   "wall_s": time.perf_counter() - t0, **friction_angles(out, cfg["analysis"]["residual_window"])}
            rows.append(row)
            print(json.dumps(row), flush=True)
    for row in rows:
        slow = min((r for r in rows if r["sample"] == row["sample"]), key=lambda r: r["rate_per_s"])
        row["dphi_p_deg"] = row["phi_p_deg"] - slow["phi_p_deg"]
        row["dphi_c_deg"] = row["phi_c_deg"] - slow["phi_c_deg"]
    return {"box_m": list(box), "final_axial_strain": dem["final_axial_strain"], "rows": rows}


def markdown(result: dict) -> str:
    lines = ["# Loading rate against accuracy (one core, one rank)", "",
             f"Coarse-only samples in a {result['box_m'][0]} m x {result['box_m'][1]} m box, one packing each, sheared "
             f"to {result['final_axial_strain']:.0%} at each rate; angles from the wall stresses.", "",
             "| sample | rate 1/s | I | phi_p deg | d phi_p | phi_c deg | d phi_c | eps_v end | lateral mean abs err "
             "| lateral worst err | steps | wall s |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        lines.append(f"| {r['sample']} | {r['rate_per_s']:g} | {r['inertial_number']:.1e} | {r['phi_p_deg']:.1f} "
                     f"| {r['dphi_p_deg']:+.1f} | {r['phi_c_deg']:.1f} | {r['dphi_c_deg']:+.1f} "
                     f"| {r['volumetric_strain_end']:+.3f} | {100 * r['lateral_mean_abs_error']:.1f} % "
                     f"| {100 * r['lateral_worst_error']:.0f} % | {r['steps']} | {r['wall_s']:.0f} |")
    lines += ["", "d phi: change against the slowest rate of the same packing. I = rate d sqrt(rho / p) with the "
              "coarse size; quasi-static below 1e-3.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    parser.add_argument("--clumps", type=Path, default=Path("results/clumps"))
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--box", type=float, nargs=2, default=[0.06, 0.12], metavar=("W", "H"))
    parser.add_argument("--rates", type=float, nargs="+", default=list(RATES))
    args = parser.parse_args()
    lammps_env.preload_mpi()
    logging.basicConfig(level=logging.WARNING)
    with tempfile.TemporaryDirectory(prefix="gsm-bench-rate-") as work:
        result = run(load_config(args.config), args.clumps, tuple(args.box), tuple(args.rates), Path(work))
    save(args.out, "loading_rate", result, markdown(result))


if __name__ == "__main__":
    main()
