"""bench/cluster_scaling.py's model: computation per disc-step by size, the 2-rank communication fitted
as a + b sqrt(N) and carried to P ranks; and the LAMMPS timer breakdown it reads."""

import math

import pytest


@pytest.fixture
def scaling(repo_root, monkeypatch):
    monkeypatch.syspath_prepend(str(repo_root / "bench"))
    import cluster_scaling

    return cluster_scaling


def _k(n):
    """A machine whose computation per disc-step grows with the share a rank holds (caches)."""
    return 1e-7 * (1.0 + 0.1 * math.log10(n / 1e4))


def _rows(a, b, sizes, steps=1000):
    """Measured rows as the worker returns them, of a machine that follows the model exactly."""
    rows = []
    for n in sizes:
        t1 = _k(n) * n
        comm = a + b * math.sqrt(n)
        t2 = _k(n / 2) * n / 2 + comm
        rows += [{"atoms": n, "ranks": 1, "steps": steps, "servo_s": t1 * steps, "comm_share": 0.0},
                 {"atoms": n, "ranks": 2, "steps": steps, "servo_s": t2 * steps, "comm_share": comm / t2}]
    return rows


def test_the_overhead_fit_recovers_latency_and_halo_terms(scaling):
    a, b = scaling.overhead_fit(_rows(2e-4, 3e-6, [10_000, 40_000, 90_000]))
    assert a == pytest.approx(2e-4, rel=1e-6) and b == pytest.approx(3e-6, rel=1e-6)
    k = scaling.compute_cost(_rows(2e-4, 3e-6, [10_000, 100_000]))
    assert k(10_000) == pytest.approx(_k(10_000)) and k(100_000) == pytest.approx(_k(100_000))
    assert k(1_000) == pytest.approx(_k(10_000)) and k(31_623) == pytest.approx(_k(31_623), rel=1e-4)  # log n


def test_the_plan_at_p_ranks_follows_the_model(scaling):
    a, b = 2e-4, 3e-6
    rows = _rows(a, b, [10_000, 100_000])
    cfg = {"dem": {"final_axial_strain": 0.3, "axial_strain_rate_per_s": 0.0833, "coarse_size_m": 7.5e-3,
                   "density_kg_m3": 2600.0, "confining_stress_Pa": 2e5}}
    plan = scaling.paper_plan(rows, cfg, timestep=1e-6, paper_atoms=1.6e5, pack_steps=1e5, width_ratio=3.5)
    by = {r["ranks"]: r for r in plan["ranks"]}
    shear_steps = 0.3 / (0.0833 * 1e-6)
    assert by[1]["shear_h"] == pytest.approx(shear_steps * _k(1e5) * 1.6e5 / 3600)  # k held beyond the sizes
    assert by[1]["efficiency"] == 1.0 and by[1]["comm_share"] == pytest.approx(0.0)
    share = 1.6e5 / 16
    t16 = _k(share) * share + a * (4 + 4) / 3 + b * math.sqrt(1.6e5) * 4 * math.sqrt(2 / 16)
    assert by[16]["shear_h"] == pytest.approx(shear_steps * t16 / 3600)
    assert by[16]["core_h"] == pytest.approx(16 * (shear_steps + 3.5e5) * t16 / 3600)
    shares = [by[n]["comm_share"] for n in (8, 16, 32, 64)]
    assert shares == sorted(shares) and 0.0 < shares[0] < shares[-1] < 1.0  # more ranks, more of a step talks


def test_the_timer_breakdown_of_every_run_is_summed(repo_root, monkeypatch):
    monkeypatch.syspath_prepend(str(repo_root / "bench"))
    from dem_throughput import timer_shares

    run = """Loop time of {loop} on 2 procs for 100 steps with 12411 atoms

MPI task timing breakdown:
Section |  min time  |  avg time  |  max time  |%varavg| %total
---------------------------------------------------------------
Pair    | 0.2        | 0.25       | 0.3        |   1.0 | 50.00
Comm    | 0.01       | {comm}     | 0.09       |   1.0 | 10.00
Modify  | 0.1        | 0.15       | 0.2        |   1.0 | 30.00
"""
    shares = timer_shares(run.format(loop=0.5, comm=0.05) + run.format(loop=1.5, comm=0.25))
    assert shares["comm_share"] == pytest.approx(0.3 / 2.0) and shares["modify_share"] == pytest.approx(0.3 / 2.0)
    with pytest.raises(ValueError, match="no run"):
        timer_shares("nothing here")
