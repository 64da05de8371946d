"""Second-order anisotropy: coefficients recovered from known distributions, zero for isotropic sets.

Statistical bounds: for N directions the estimator a_c = 2 |(<cos 2 theta>, <sin 2 theta>)|
has each component of standard deviation sqrt(1 / 2N), so a_c scatters by about sqrt(2 / N)
(0.0045 at N = 1e5). A tolerance of 0.02 is 4.5 standard deviations; an isotropic set's
a_c is Rayleigh-distributed with scale sqrt(2 / N) and exceeds 4 sqrt(2 / N) with
probability exp(-8) = 3e-4. Forces with a coefficient of variation v scale the bound of
a_n by sqrt(1 + v^2). All seeds are fixed.
"""

import numpy as np
import pytest

from gsmtools.analysis.anisotropy import angular_histogram, fit, signed_magnitude

from analysis_factory import sample_directions

N = 100_000
AXIAL = np.diag([-1.0, 1.0])  # a deviatoric stress with the major principal direction along y


def tensor(a: float, theta0: float) -> np.ndarray:
    """The deviatoric tensor with a_ij n_i n_j = a cos 2(theta - theta0)."""
    c, s = np.cos(2 * theta0), np.sin(2 * theta0)
    return a * np.array([[c, s], [s, -c]])


@pytest.mark.parametrize("a, theta0", [(0.4, 0.3), (0.15, np.pi / 2), (0.7, -1.0)])
def test_contact_normals_recover_a_c(rng, a, theta0):
    normal = sample_directions(rng, N, a, theta0)
    result = fit(normal, np.ones(N), np.zeros((N, 2)), normal * 0.01, tensor(1.0, theta0))
    assert abs(result.coefficients["c"] - a) < 0.02
    assert np.allclose(result.tensors["c"], tensor(a, theta0), atol=0.02)


def test_isotropic_set_gives_coefficients_near_zero(rng):
    normal = sample_directions(rng, N, 0.0, 0.0)
    fn = rng.exponential(1000.0, N)  # coefficient of variation 1
    ft = rng.normal(0, 100.0, N)[:, None] * np.column_stack([-normal[:, 1], normal[:, 0]])
    branch = normal * rng.uniform(0.005, 0.01, N)[:, None]
    result = fit(normal, fn, ft, branch, AXIAL)
    bound = 4 * np.sqrt(2 / N)
    assert abs(result.coefficients["c"]) < bound
    assert abs(result.coefficients["n"]) < bound * np.sqrt(2)
    assert abs(result.coefficients["dn"]) < bound
    # zero-mean tangential noise of sd 100 N/m against f0 = 1000 N/m: the a_c bound scaled by 0.1
    assert abs(result.coefficients["t"]) < bound * 0.1
    assert abs(result.coefficients["dt"]) < 1e-12


def test_normal_force_anisotropy_recovered_on_an_anisotropic_fabric(rng):
    """f_n(n) = f0 (1 + a_n cos 2(theta - theta0)) on normals with a_c = 0.3: the 1/E weighting is needed."""
    normal = sample_directions(rng, N, 0.3, 0.2)
    theta = np.arctan2(normal[:, 1], normal[:, 0])
    fn = 2000.0 * (1 + 0.5 * np.cos(2 * (theta - 0.2)))
    result = fit(normal, fn, np.zeros((N, 2)), normal * 0.01, tensor(1.0, 0.2))
    assert abs(result.coefficients["c"] - 0.3) < 0.02
    assert abs(result.coefficients["n"] - 0.5) < 0.02
    assert result.f0 == pytest.approx(2000.0, rel=0.02)


def test_tangential_force_anisotropy_recovered(rng):
    """f_t(n) = f0 (a^t n - (a^t : nn) n) with a_t = 0.25 on isotropic normals."""
    normal = sample_directions(rng, N, 0.0, 0.0)
    a_t = tensor(0.25, 0.6)
    ft = 1000.0 * (normal @ a_t - np.einsum("ij,ci,cj->c", a_t, normal, normal)[:, None] * normal)
    result = fit(normal, np.full(N, 1000.0), ft, normal * 0.01, tensor(1.0, 0.6))
    assert result.coefficients["t"] == pytest.approx(0.25, abs=0.01)


def test_branch_anisotropies_recovered(rng):
    normal = sample_directions(rng, N, 0.0, 0.0)
    theta = np.arctan2(normal[:, 1], normal[:, 0])
    a_dt = tensor(0.1, 0.4)
    dn = 0.01 * (1 + 0.2 * np.cos(2 * (theta - 0.4)))
    dt = 0.01 * (normal @ a_dt - np.einsum("ij,ci,cj->c", a_dt, normal, normal)[:, None] * normal)
    result = fit(normal, np.ones(N), np.zeros((N, 2)), dn[:, None] * normal + dt, tensor(1.0, 0.4))
    assert result.coefficients["dn"] == pytest.approx(0.2, abs=0.01)
    assert result.coefficients["dt"] == pytest.approx(0.1, abs=0.01)
    assert result.d0 == pytest.approx(0.01, rel=0.01)


def test_sign_follows_the_major_principal_stress():
    a = tensor(0.3, 0.0)  # along x
    assert signed_magnitude(a, np.diag([1.0, -1.0])) == pytest.approx(0.3)
    assert signed_magnitude(a, np.diag([-1.0, 1.0])) == pytest.approx(-0.3)


def test_empty_set_gives_nan():
    result = fit(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)), AXIAL)
    assert result.n_contacts == 0 and np.isnan(result.half_sum)


def test_rose_histogram_integrates_to_one_and_follows_the_fit(rng):
    normal = sample_directions(rng, N, 0.4, 0.0)
    centres, density, mean_fn = angular_histogram(normal, np.ones(N), 36)
    assert np.sum(density) * 2 * np.pi / 36 == pytest.approx(1.0)
    expected = (1 + 0.4 * np.cos(2 * centres)) / (2 * np.pi)
    assert np.max(np.abs(density - expected)) < 0.1 * expected.max()
    assert np.allclose(mean_fn, 1.0)
