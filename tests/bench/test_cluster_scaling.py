"""bench/cluster_scaling.py's model: the 2-rank overhead fitted as a + b sqrt(N) and carried to P ranks."""

import math

import pytest


@pytest.fixture
def scaling(repo_root, monkeypatch):
    monkeypatch.syspath_prepend(str(repo_root / "bench"))
    import cluster_scaling

    return cluster_scaling


def _rows(k, a, b, sizes, steps=1000):
    """Measured rows as the worker returns them, of a machine that follows the model exactly."""
    rows = []
    for n in sizes:
        for ranks, t in ((1, k * n), (2, k * n / 2 + a + b * math.sqrt(n))):
            rows.append({"atoms": n, "ranks": ranks, "steps": steps, "servo_s": t * steps})
    return rows


def test_the_overhead_fit_recovers_latency_and_halo_terms(scaling):
    a, b = scaling.overhead_fit(_rows(1e-7, 2e-4, 3e-6, [10_000, 40_000, 90_000]))
    assert a == pytest.approx(2e-4, rel=1e-6) and b == pytest.approx(3e-6, rel=1e-6)
    # a machine whose overhead shrinks with size has no negative latency: the halo term alone
    a, b = scaling.overhead_fit(_rows(1e-7, -1e-3, 1e-5, [10_000, 40_000]))
    assert a == 0.0 and b > 0.0


def test_the_plan_at_p_ranks_follows_the_model(scaling):
    k, a, b = 1e-7, 2e-4, 3e-6
    rows = _rows(k, a, b, [10_000, 40_000])
    cfg = {"dem": {"final_axial_strain": 0.3, "axial_strain_rate_per_s": 0.0833, "coarse_size_m": 7.5e-3,
                   "density_kg_m3": 2600.0, "confining_stress_Pa": 2e5}}
    plan = scaling.paper_plan(rows, cfg, timestep=1e-6, paper_atoms=1.6e5, pack_steps=1e5, width_ratio=3.5)
    assert plan["efficiency_2_ranks"] == pytest.approx(plan["efficiency_2_ranks_model"])
    by = {r["ranks"]: r for r in plan["ranks"]}
    shear_steps = 0.3 / (0.0833 * 1e-6)
    assert by[1]["shear_h"] == pytest.approx(shear_steps * k * 1.6e5 / 3600) and by[1]["efficiency"] == 1.0
    t16 = k * 1.6e5 / 16 + a * (4 + 4) / 3 + b * math.sqrt(1.6e5) * 4 * math.sqrt(2 / 16)
    assert by[16]["shear_h"] == pytest.approx(shear_steps * t16 / 3600)
    assert by[16]["core_h"] == pytest.approx(16 * (shear_steps + 3.5e5) * t16 / 3600)
    effs = [by[n]["efficiency"] for n in (8, 16, 32, 64)]
    assert effs == sorted(effs, reverse=True) and effs[-1] < 1.0  # more ranks, less of each one used
