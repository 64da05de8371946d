"""Packing and shearing of a tiny sample through the MPI driver: targets, ranks, blow-ups, resume."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from gsmtools.dem.lammps_env import mpirun, subprocess_env
from gsmtools.dem.params import dem_knobs, stage_params
from gsmtools.dem.sample import SampleSpec, generate_sample, write_sample
from gsmtools.dem.stages import lateral_deviations

from dem_runs import ELONGATED, ROUND, driver

pytestmark = pytest.mark.slow

@pytest.fixture(scope="module")
def tiny(tmp_path_factory, repo_root):
    """A 6 cm x 12 cm sample of clumps and sand (the demo box), its stage parameters, and its packing."""
    import yaml

    tmp = tmp_path_factory.mktemp("dem")
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    dem = cfg["dem"]
    dem.update(final_axial_strain=0.02, output_strain_interval=0.005, checkpoint_strain_interval=0.005,
               axial_strain_rate_per_s=1.0)  # quasi-static (I = 8.6e-4)
    spec = SampleSpec(width_m=0.06, height_m=0.12, sand_content=0.1, seed=3)
    write_sample(tmp / "sample.h5", generate_sample(spec, ELONGATED, ROUND))
    for stage in ("pack", "shear"):
        params, _ = stage_params(stage, dem_knobs(dem, stage), tmp / "sample.h5")
        (tmp / f"{stage}.json").write_text(json.dumps(params))
    out = driver("pack", tmp / "sample.h5", tmp / "pack.h5", tmp / "pack.json", tmp / "ck")
    assert out.returncode == 0, out.stderr[-3000:]
    return tmp, dem


def test_packing_reaches_the_confining_stress(tiny):
    tmp, dem = tiny
    with h5py.File(tmp / "pack.h5") as f:
        summary = json.loads(f.attrs["summary"])
        stress = f["history/wall_stress"][-1]
        assert f["frames"]  # start and end frames
    target = dem["confining_stress_Pa"]
    assert all(abs(s / target - 1) <= dem["stress_tolerance"] for s in summary["axis_stress_Pa"])
    assert summary["unbalanced_force_ratio"] <= dem["unbalanced_force_ratio"]
    # the equilibrium is reached under the config's damping alone: local damping, no dashpots
    assert summary["equilibrium_damping"] == {"local_damping": 0.7, "contact_damping_ratio": 0.0}
    assert summary["steps_with_own_damping"] > 0
    assert np.all(np.abs(stress / target - 1) < 0.05)
    assert not (tmp / "ck" / "pack.ckpt.h5").exists()  # removed once the stage is done


@pytest.fixture(scope="module")
def sheared(tiny):
    tmp, _ = tiny
    runs = {}
    for ranks in (1, 2):
        out = driver("shear", tmp / "pack.h5", tmp / f"shear{ranks}.h5", tmp / "shear.json", tmp / f"ck{ranks}", ranks)
        assert out.returncode == 0, out.stderr[-3000:]
        with h5py.File(tmp / f"shear{ranks}.h5") as f:
            runs[ranks] = {k: f[f"history/{k}"][...] for k in ("axial_strain", "wall_stress")}
            runs[ranks]["summary"] = json.loads(f.attrs["summary"])
            runs[ranks]["frames"] = len(f["frames"])
            runs[ranks]["contacts"] = {k: f[f"frames/{sorted(f['frames'])[-1]}/contacts/{k}"][...]
                                       for k in ("fn", "ft")}
    return runs


def test_shearing_reaches_the_final_strain_with_lateral_servo(sheared, tiny):
    _, dem = tiny
    run = sheared[1]
    assert run["axial_strain"][-1] == pytest.approx(dem["final_axial_strain"], abs=1e-4)
    assert run["frames"] == round(dem["final_axial_strain"] / dem["output_strain_interval"]) + 1
    # the target, read strictly: each lateral wall within 2 % of the confining stress in every
    # servo interval (this quasi-static run at 1 /s: 0.12 %, from the start of shearing)
    d = lateral_deviations(run["wall_stress"], run["axial_strain"], dem["confining_stress_Pa"],
                           dem["final_axial_strain"])
    assert d["worst_lateral_deviation"] < 0.02
    axial = run["wall_stress"][:, 2:].mean(axis=1)
    assert axial[-1] > 1.2 * dem["confining_stress_Pa"]  # the sample carries a deviator
    ft, fn = np.linalg.norm(run["contacts"]["ft"], axis=1), run["contacts"]["fn"]
    # Coulomb: |ft| <= mu |fn| with fn the damped normal force, which can be tensile in a fast separation
    assert np.all(ft <= dem["friction_shearing"] * np.abs(fn) * (1 + 1e-6) + 1e-9)


def _servo_run(tiny, tmp_path, monkeypatch, plugin: bool) -> dict:
    """Five undamped servo intervals of shearing from the tiny packing, in this process, with the
    compiled plugin (compute gsm/wall/forces, fix gsm/lateral/servo) or without it (compute reduce,
    fix controller); with the plugin also the reductions of wall_forces.lmp, beside its compute."""
    from gsmtools.dem import lammps_env
    from gsmtools.dem.deck import fill
    from gsmtools.dem.runfile import read_final_state
    from gsmtools.dem.servo import LATERAL_INTEGRAL, lateral_gains
    from gsmtools.dem.simulation import Physics, Simulation
    from gsmtools.dem.stages import StageParams

    lammps_env.preload_mpi()
    from mpi4py import MPI

    if plugin:
        monkeypatch.delenv("GSMTOOLS_NO_PLUGIN", raising=False)
    else:
        monkeypatch.setenv("GSMTOOLS_NO_PLUGIN", "1")
    tmp, _ = tiny
    state, body_class = read_final_state(tmp / "pack.h5")
    p = StageParams.from_json((tmp / "shear.json").read_text())
    physics = Physics(kn_particle=p.kn_particle_N_m, kn_wall=p.kn_wall_N_m, kn_ks_ratio=p.kn_ks_ratio,
                      friction=p.friction, wall_friction=0.0, local_damping=0.0, contact_damping_ratio=0.0,
                      timestep=p.timestep_s, skin=float(state.atoms["radius"].min()), servo_steps=40)
    v = 0.5 * p.axial_strain_rate_per_s * (state.walls[3] - state.walls[2])
    scale = np.where(body_class == "sand", p.fines_mass_scale, 1.0)  # the sand as heavy as shearing makes it
    with Simulation(MPI.COMM_SELF, state, physics, tmp_path / ("plugin" if plugin else "fallback"), scale) as sim:
        sim.servo_lateral_walls(LATERAL_INTEGRAL / p.timestep_s)
        for _ in range(5):
            _, contacts = sim.wall_forces()
            sim.set_lateral_servo(lateral_gains(contacts, sim.lateral_dashpots(), sim.walls(), p.kn_wall_N_m,
                                                p.timestep_s, 4 * v, p.confining_stress_Pa), p.confining_stress_Pa)
            sim.set_wall_velocities(np.array([0.0, 0.0, v, -v]))
            sim.run(40)
        out = {"uses_plugin": sim.uses_plugin, "start": np.array(state.walls), "walls": sim.walls(),
               "wall_forces": sim.wall_forces(), "sums": sim.resume_state()["lateral_sums"],
               "x": sim.snapshot().atoms["x"]}
        if plugin:
            sim.commands(fill("wall_forces.lmp", {}))
            sim.run(0)
            out["compute"] = sim.lmp.numpy.extract_compute("walls", 0, 1).copy()
            out["reduce"] = [sim.lmp.numpy.extract_compute(f"f{w}", 0, 1).copy() for w in ("xlo", "xhi", "ylo", "yhi")]
    return out


def test_the_plugins_wall_forces_and_servo_are_the_fallbacks_to_the_bit(tiny, tmp_path, monkeypatch):
    """The compiled wall-force compute and lateral servo do the floating-point operations of the
    reductions and fix controllers they replace (in one pass instead of several a step): the
    undamped servo moves the walls, and every disc, identically."""
    fast = _servo_run(tiny, tmp_path, monkeypatch, plugin=True)
    slow = _servo_run(tiny, tmp_path, monkeypatch, plugin=False)
    assert fast["uses_plugin"] and not slow["uses_plugin"]
    assert np.all(fast["walls"][:2] != fast["start"][:2])  # the lateral walls moved ...
    np.testing.assert_array_equal(fast["walls"], slow["walls"])  # ... to the same place
    np.testing.assert_array_equal(fast["sums"], slow["sums"])
    np.testing.assert_array_equal(fast["x"], slow["x"])
    for a, b in zip(fast["wall_forces"], slow["wall_forces"]):
        np.testing.assert_array_equal(a, b)
    # the compute's eight sums are the four reductions' (force, contacts) pairs
    np.testing.assert_array_equal(fast["compute"][:4], [r[0] for r in fast["reduce"]])
    np.testing.assert_array_equal(fast["compute"][4:], [r[1] for r in fast["reduce"]])
    assert fast["compute"][4:].sum() > 0  # the walls touch discs


def test_a_shearing_run_reports_its_quasi_static_evidence(sheared, tiny):
    """The run file's summary carries the figures of gsmtools.analysis.quasistatic over the frames past 1 %,
    and the verdict follows them."""
    from gsmtools.analysis.quasistatic import GAP_MAX, GAP_MEDIAN, WALL_AGREEMENT

    _, dem = tiny
    q = sheared[1]["summary"]["quasi_static"]
    assert q["frames_checked"] == 3  # 1, 1.5 and 2 % strain
    assert q["inertial_number"] == pytest.approx(1.0 * dem["coarse_size_m"] * np.sqrt(2600 / 2e5))
    figures = [q[k] for k in ("gap_xx_max", "gap_yy_max", "gap_xx_median", "gap_yy_median", "axial_walls_worst_1pct",
                              "lateral_walls_worst_1pct", "unbalanced_median", "unbalanced_max")]
    assert np.all(np.isfinite(figures)) and min(figures) >= 0
    passed = (max(figures[:2]) <= GAP_MAX and max(figures[2:4]) <= GAP_MEDIAN and max(figures[4:6]) <= WALL_AGREEMENT)
    assert q["quasi_static"] == (1.0 if passed else 0.0)


def test_every_shearing_frame_reads_the_walls_as_the_dynamics_left_them(sheared):
    """Eq. 13 with its wall terms equals the walls' stress in a quasi-static frame (1 /s here). A frame
    read after the set-up that the contact computes need would see the lateral walls where their
    servo put them for the next step (about 0.6 of an overlap further out at 1 /s in the demo box),
    not where the forces were computed: their contacts 40 % weaker than the walls' mean."""
    q = sheared[1]["summary"]["quasi_static"]
    assert q["gap_xx_max"] < 0.03 and q["gap_yy_max"] < 0.03


def test_one_and_two_ranks_agree(sheared):
    a, b = sheared[1], sheared[2]
    n = min(len(a["axial_strain"]), len(b["axial_strain"]))
    early = a["axial_strain"][:n] <= 0.01  # the first 1 % of strain: tightly, the rest statistically
    np.testing.assert_allclose(a["axial_strain"][:n], b["axial_strain"][:n], atol=1e-9)
    sa, sb = a["wall_stress"][:n, 2:].mean(axis=1), b["wall_stress"][:n, 2:].mean(axis=1)
    np.testing.assert_allclose(sa[early], sb[early], rtol=0.01)  # round-off grows chaotically after that
    assert abs(sa[~early].mean() / sb[~early].mean() - 1) < 0.1


def test_unstable_timestep_stops_without_output(tiny):
    tmp, _ = tiny
    params = json.loads((tmp / "shear.json").read_text())
    params["timestep_s"] *= 40  # far past the critical timestep
    (tmp / "bad.json").write_text(json.dumps(params))
    out = driver("shear", tmp / "pack.h5", tmp / "bad.h5", tmp / "bad.json", tmp / "ckbad")
    assert out.returncode != 0
    assert "dem.timestep_factor" in out.stderr
    assert not (tmp / "bad.h5").exists()


def test_killed_run_resumes_from_its_checkpoint(tiny, sheared):
    tmp, dem = tiny
    ckpt = tmp / "ckkill"
    cmd = [str(mpirun()), "-np", "1", sys.executable, "-m", "gsmtools.dem.driver", "shear", str(tmp / "pack.h5"),
           str(tmp / "killed.h5"), "--params", str(tmp / "shear.json"), "--checkpoint", str(ckpt)]
    proc = subprocess.Popen(cmd, env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 300
    while not (ckpt / "shear.ckpt.h5").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)  # poll often: what is left of the run after the checkpoint takes well under a second
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (ckpt / "shear.ckpt.h5").exists() and not (tmp / "killed.h5").exists()
    with h5py.File(ckpt / "shear.ckpt.h5") as f:
        resumed_from = f["history/axial_strain"][-1]
    assert 0 < resumed_from < dem["final_axial_strain"]
    out = driver("shear", tmp / "pack.h5", tmp / "killed.h5", tmp / "shear.json", ckpt)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "resuming" in out.stderr
    with h5py.File(tmp / "killed.h5") as f:
        strain = f["history/axial_strain"][...]
        frames = len(f["frames"])
    assert strain[-1] == pytest.approx(dem["final_axial_strain"], abs=1e-4)
    assert np.all(np.diff(strain) > 0)  # one continuous history through the restart
    assert frames == sheared[1]["frames"]


def test_sand_only_sample_packs(tmp_path, tiny):
    """SC = 100 %: no rigid body at all (DESIGN.md section 8's extreme), still packs to target."""
    _, dem = tiny
    write_sample(tmp_path / "sample.h5", generate_sample(SampleSpec(width_m=0.02, height_m=0.04, sand_content=1.0,
                                                                    seed=1), None, ROUND))
    params, _ = stage_params("pack", dem_knobs(dem, "pack"), tmp_path / "sample.h5")
    (tmp_path / "pack.json").write_text(json.dumps(params))
    out = driver("pack", tmp_path / "sample.h5", tmp_path / "pack.h5", tmp_path / "pack.json", tmp_path / "ck")
    assert out.returncode == 0, out.stderr[-3000:]
    with h5py.File(tmp_path / "pack.h5") as f:
        summary = json.loads(f.attrs["summary"])
        assert len(f["final_state/bodies/body_id"]) == 0
    assert summary["unbalanced_force_ratio"] <= dem["unbalanced_force_ratio"]
    # the equilibrium is reached under the config's damping alone: local damping, no dashpots
    assert summary["equilibrium_damping"] == {"local_damping": 0.7, "contact_damping_ratio": 0.0}
    assert summary["steps_with_own_damping"] > 0
