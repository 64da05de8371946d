"""Cost of rigid clumps: LAMMPS atom-steps per second against clump tolerance and plain discs.

    python bench/clump_cost.py --library results/library/ballast.h5 results/library/cobble.h5 \
        results/library/sand.h5 --out bench/results

For each library, templates are made by the old generator (greedy inscribed discs,
:func:`gsmtools.clumps.discs.fit_discs`) at the area-IoU tolerance the demo used for that
class before issue 12, and by the new one (:func:`gsmtools.clumps.fit.fit_clump`) at each
shape-tolerance triple |dEI| / Hausdorff (d_eq) / area IoU of ``TRIPLES``. A sample of
bodies drawn from each set (box 0.08 m x 0.16 m, 7.5 mm bodies, seeded) is compacted by the four
walls to a mean wall stress of 100 kPa, then timed over ``--atom-steps`` atom-steps of the
shearing contact law (friction 0.5) with the walls at rest, the fastest of ``--repeats``
timings (the others caught this shared machine busy). Beside each, in the same run, a sample
of plain discs (one disc per body, ``fix nve/sphere``) with as many atoms, in the same box, is
compacted and timed the same way. All on one core, one MPI rank. The time is the CPU time
of the process (LAMMPS runs in it, one thread): on a shared machine the wall time also
counts the waits for a core (both are in the JSON).

Writes ``clump_cost.json`` and ``.md``: per row the disc count, atom-steps/s and
body-steps/s of the clumps, the plain-disc atom-steps/s at the same atom count, and their
ratio (target: at least 0.7). Body-steps/s is what a sample of a given number of bodies
costs; the shape error each set leaves is ``clump_fidelity.md``'s.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math
import time
from pathlib import Path

import numpy as np

from gsmtools.clumps.discs import fit_discs
from gsmtools.clumps.fit import fit_clump
from gsmtools.clumps.shape_error import ShapeTolerance
from gsmtools.dem import lammps_env
from gsmtools.dem.sample import (
    DISC_POLAR_MOMENT,
    BodyTemplates,
    SampleSpec,
    generate_sample,
)
from gsmtools.dem.servo import OUTWARD, wall_stresses
from gsmtools.dem.simulation import Physics
from gsmtools.dem.stages import SERVO_INTERVAL_STEPS, smallest_body_radius
from gsmtools.dem.state import state_from_sample
from gsmtools.dem.timestep import stable_timestep
from gsmtools.library.store import read_library

from bench_io import save

OLD_DEMO_IOU = {"ballast": 0.90, "cobble": 0.90, "sand": 0.85}  # the demo's area-IoU tolerance before issue 12
TRIPLES = ((0.05, 0.08, 0.85), (0.03, 0.05, 0.90), (0.02, 0.035, 0.93))
BOX_M = (0.08, 0.16)
COARSE_M = 7.5e-3
COMPACT_STRESS_PA = 1e5  # walls stop closing in once their mean stress reaches this
KN, KN_WALL, KS_RATIO, FRICTION, LOCAL_DAMPING, TIMESTEP_FACTOR = 1e8, 1e9, 1.25, 0.5, 0.7, 0.2


def templates_at(path: Path, tolerance: float | tuple[float, float, float], max_discs: int) -> BodyTemplates:
    """Disc templates of every contour of a library: old generator for an IoU, new for a triple."""
    lib = read_library(path)
    if isinstance(tolerance, tuple):
        fits = [fit_clump(c, ShapeTolerance(*tolerance), max_discs) for c in lib.contours]
    else:
        fits = [fit_discs(c, tolerance, max_discs) for c in lib.contours]
    return BodyTemplates(xyr=[f.xyr for f in fits], polar_moment=np.array([f.polar_moment for f in fits]),
                         number=np.asarray(lib.number))


def plain_discs(n_atoms: int) -> tuple[BodyTemplates, float]:
    """One-disc templates and the diameter (m) that puts ``n_atoms`` discs at the clumps' solid area."""
    spec = SampleSpec(width_m=BOX_M[0], height_m=BOX_M[1], coarse_size_m=COARSE_M)
    area = spec.packed_solid_fraction * BOX_M[0] * BOX_M[1]
    one = BodyTemplates(xyr=[np.array([[0.0, 0.0, 0.5]])], polar_moment=np.array([DISC_POLAR_MOMENT]),
                        number=np.array([0]))
    return one, math.sqrt(4.0 * area / (math.pi * n_atoms))


def timed(templates: BodyTemplates, size_m: float, atom_steps: float, repeats: int, seed: int) -> dict:
    """Compact a sample of ``templates`` at ``size_m``, time ``atom_steps`` atom-steps ``repeats`` times; one row."""
    from mpi4py import MPI

    from gsmtools.dem.simulation import Simulation

    sample = generate_sample(SampleSpec(width_m=BOX_M[0], height_m=BOX_M[1], coarse_size_m=size_m, seed=seed),
                             templates, None)
    state = state_from_sample(sample)
    dt = stable_timestep(float(np.min(sample.mass)), max(KN, KN_WALL), TIMESTEP_FACTOR)
    physics = Physics(kn_particle=KN, kn_wall=KN_WALL, kn_ks_ratio=KS_RATIO, friction=FRICTION, wall_friction=0.0,
                      local_damping=LOCAL_DAMPING, contact_damping_ratio=0.0, timestep=dt,
                      skin=float(state.atoms["radius"].min()), servo_steps=SERVO_INTERVAL_STEPS)
    speed = 0.5 * 2.0 * smallest_body_radius(state) / (SERVO_INTERVAL_STEPS * dt)  # half a body per interval
    with Simulation(MPI.COMM_SELF, state, physics, Path(f"/tmp/gsm-bench-clumps-{os.getpid()}")) as sim:
        while True:
            forces, _ = sim.wall_forces()
            if wall_stresses(forces, sim.walls()).mean() >= COMPACT_STRESS_PA:
                break
            sim.set_wall_velocities(-OUTWARD * speed)
            sim.run(SERVO_INTERVAL_STEPS)
        sim.set_wall_velocities(np.zeros(4))
        sim.run(SERVO_INTERVAL_STEPS)
        steps = max(SERVO_INTERVAL_STEPS, round(atom_steps / sample.n_atoms))
        times, walls = [], []
        for _ in range(repeats):
            t0, w0 = time.process_time(), time.perf_counter()
            sim.run(steps)
            times.append(time.process_time() - t0)
            walls.append(time.perf_counter() - w0)
    seconds = min(times)
    return {"bodies": sample.n_bodies, "atoms": sample.n_atoms, "rigid_bodies": int(np.sum(sample.n_discs > 1)),
            "steps": steps, "seconds": seconds, "all_seconds": times, "wall_seconds": walls,
            "atom_steps_per_s": sample.n_atoms * steps / seconds, "body_steps_per_s": sample.n_bodies * steps / seconds}


def tolerance_name(tol: float | tuple[float, float, float]) -> str:
    return f"old, IoU {tol:.2f}" if not isinstance(tol, tuple) else f"new, {tol[0]:g} / {tol[1]:g} / {tol[2]:.2f}"


def run(libraries: list[Path], triples: tuple[tuple[float, float, float], ...], max_discs: int, atom_steps: float,
        repeats: int) -> dict:
    rows = []
    for path in libraries:
        for k, tol in enumerate((OLD_DEMO_IOU.get(path.stem, 0.90), *triples)):
            clumps = timed(templates_at(path, tol, max_discs), COARSE_M, atom_steps, repeats, seed=k)
            one, size = plain_discs(clumps["atoms"])
            plain = timed(one, size, atom_steps, repeats, seed=k)
            rows.append({"library": path.stem, "tolerance": tolerance_name(tol),
                         "mean_discs": clumps["atoms"] / clumps["bodies"], "clumps": clumps, "plain": plain,
                         "ratio": clumps["atom_steps_per_s"] / plain["atom_steps_per_s"]})
            print(f"{path.stem} {rows[-1]['tolerance']}: {clumps['atoms']} atoms, clumps "
                  f"{clumps['atom_steps_per_s']:.3g}, plain {plain['atom_steps_per_s']:.3g} atom-steps/s, "
                  f"ratio {rows[-1]['ratio']:.2f}", flush=True)
    return {"box_m": BOX_M, "atom_steps": atom_steps, "repeats": repeats, "compact_stress_Pa": COMPACT_STRESS_PA,
            "rows": rows}


def markdown(result: dict) -> str:
    lines = ["# Cost of rigid clumps (one core, one rank)", "",
             f"Coarse-only samples in a {result['box_m'][0]} m x {result['box_m'][1]} m box, compacted to "
             f"{result['compact_stress_Pa'] / 1e3:.0f} kPa, {result['atom_steps']:.0e} atom-steps of the shearing law "
             f"timed (CPU time of the process), the fastest of {result['repeats']}; plain discs: as many single discs "
             "in the same box, timed the same way in the same run.", "",
             "| library | generator, tolerance (|dEI| / Hausdorff d_eq / IoU) | bodies | mean discs | atoms "
             "| clump atom-steps/s | clump body-steps/s | plain atom-steps/s | clumps / plain |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        c, p = r["clumps"], r["plain"]
        lines.append(f"| {r['library']} | {r['tolerance']} | {c['bodies']} | {r['mean_discs']:.2f} | {c['atoms']} "
                     f"| {c['atom_steps_per_s']:.3g} | {c['body_steps_per_s']:.3g} | {p['atom_steps_per_s']:.3g} "
                     f"| {r['ratio']:.2f} |")
    lines += ["", "Target: clumps at least 0.7 of the plain-disc rate. Shape error against tolerance: "
              "`clump_fidelity.md`.", ""]
    return "\n".join(lines)


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", type=Path, nargs="+", required=True)
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--max-discs", type=int, default=24)
    parser.add_argument("--atom-steps", type=float, default=1e7, help="atom-steps per timing (default 1e7, ~2 s)")
    parser.add_argument("--repeats", type=int, default=3, help="timings per sample; the fastest counts")
    args = parser.parse_args()
    lammps_env.preload_mpi()
    result = run(args.library, TRIPLES, args.max_discs, args.atom_steps, args.repeats)
    save(args.out, "clump_cost", result, markdown(result))


if __name__ == "__main__":
    main()
