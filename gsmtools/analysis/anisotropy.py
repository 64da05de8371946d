"""Second-order anisotropy of the contact network (paper Eqs. 23-28).

For contacts with unit normals n, normal forces f_n, tangential forces f_t and branch
vectors d (split into d_n = d . n and d_t = d - d_n n), the directional distributions are
taken to second order (Rothenburg and Bathurst; Guo and Zhao 2013, the paper's [19]):

    E(n)       = (1 + a^c_ij n_i n_j) / 2 pi                      contact normals (Eq. 24)
    f_n(n)     = f_0 (1 + a^n_ij n_i n_j)                          mean normal force
    f_t(n)_i   = f_0 (a^t_ik n_k - a^t_kl n_k n_l n_i)             mean tangential force
    d_n(n)     = d_0 (1 + a^dn_ij n_i n_j),  d_t(n)_i likewise with a^dt

and the tensors come from the contacts as (averages over the C contacts)

    a^c  = 4 dev<n n>
    F^n  = <f_n n n / (1 + a^c:nn)>,   f_0 = tr F^n,   a^n  = 4 dev F^n / f_0
    F^t  = <f_t n / (1 + a^c:nn)>,                     a^t  = 4 sym F^t / f_0
    D^n, D^t the same with d_n and d_t,   d_0 = tr D^n,  a^dn, a^dt over d_0

(the division by 2 pi E(n) turns sums over contacts into the directional averages; it is
floored at 0.1 so that a subset too small for a second-order fit cannot blow up). Each
coefficient is a_* = sign(S_r) sqrt(a_ij a_ij / 2) (Eq. 25) with S_r = a_ij s_ij, s the
deviatoric stress: positive when the anisotropy lines up with the major principal stress.
Under this model q/p = (a_c + a_n + a_t + a_dn + a_dt) / 2 (Eq. 28), neglecting the cross
products of the coefficients; the check reports both sides and the residual.

Eq. 25's sign keeps only whether a tensor lines up with the stress. Rothenburg and
Bathurst's form keeps the angle: with theta_k the major principal direction of tensor k and
theta_sigma that of the stress, q/p = sum_k |a_k| cos 2(theta_k - theta_sigma) / 2
(:meth:`Anisotropy.directional_half_sum`); it equals Eq. 28 when every tensor is coaxial
with the stress and shows how far the fabric has turned away from it otherwise.

Subsets (GG, GS, SS) are fitted on their own contacts. Eq. 27 weights their sums by each
subset's share of the mean stress, eps_m = alpha_m f_m d_m / sum_k alpha_k f_k d_k, with
alpha_m the subset's share of the contacts, f_m its mean normal force and d_m its mean
normal branch length (the fits' f_0 and d_0): a subset's stress is N_m f_m d_m (1 + ...) / 2V
(Eq. 26). The paper's gamma_m = f_m / f_0 leaves out d_m, which is exact only when every
subset has the same mean branch length; here GG branches are about five times the SS ones
(7.5 mm gravel, 1.5 mm sand).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gsmtools.analysis.contacts import TYPES, BodyContacts

SOURCES = ("c", "n", "t", "dn", "dt")
"""The five sources of anisotropy: contact normals, normal force, tangential force, normal and tangential branch."""

_FLOOR = 0.1  # floor of 1 + a^c:nn in the directional averages


def _dev(a: np.ndarray) -> np.ndarray:
    return a - 0.5 * np.trace(a) * np.eye(2)


def _sym(a: np.ndarray) -> np.ndarray:
    return 0.5 * (a + a.T)


@dataclass(frozen=True, eq=False)
class Anisotropy:
    """Anisotropy of one set of contacts.

    Attributes
    ----------
    n_contacts : int
    tensors : dict of str to (2, 2) ndarray
        a^c, a^n, a^t, a^dn, a^dt keyed by :data:`SOURCES`, dimensionless, deviatoric.
    coefficients : dict of str to float
        Signed scalars a_c ... a_dt (Eq. 25); NaN for an empty set.
    f0 : float
        Mean normal force of the fit, N/m.
    d0 : float
        Mean normal branch length of the fit, m.
    """

    n_contacts: int
    tensors: dict[str, np.ndarray]
    coefficients: dict[str, float]
    f0: float
    d0: float

    @property
    def half_sum(self) -> float:
        """(a_c + a_n + a_t + a_dn + a_dt) / 2, the right side of Eq. 28."""
        return 0.5 * sum(self.coefficients[s] for s in SOURCES)

    @property
    def directions(self) -> dict[str, float]:
        """Major principal direction of each tensor, degrees in (-90, 90] (:func:`major_direction`)."""
        return {s: major_direction(t) for s, t in self.tensors.items()}

    def directional_half_sum(self, stress_direction_deg: float) -> float:
        """sum_k |a_k| cos 2(theta_k - theta_sigma) / 2 over the five sources (see the module docstring).

        ``stress_direction_deg``: the major principal direction of the stress, degrees.
        """
        total = 0.0
        for s in SOURCES:
            magnitude, theta = abs(self.coefficients[s]), self.directions[s]
            if magnitude > 0:
                total += magnitude * np.cos(2.0 * np.radians(theta - stress_direction_deg))
        return 0.5 * float(total)


def major_direction(a: np.ndarray) -> float:
    """Direction of the major principal axis of a symmetric (2, 2) tensor, degrees in (-90, 90].

    For a deviatoric tensor ``a = m [[cos 2t, sin 2t], [sin 2t, -cos 2t]]`` (m >= 0) it is t;
    NaN for a tensor with no major axis (isotropic, or NaN entries).
    """
    a = np.asarray(a, dtype=np.float64)
    c, s = 0.5 * (a[0, 0] - a[1, 1]), 0.5 * (a[0, 1] + a[1, 0])
    if not np.isfinite(c + s) or np.hypot(c, s) == 0:
        return float("nan")
    theta = 0.5 * np.degrees(np.arctan2(s, c))
    return float(theta + 180.0 if theta <= -90.0 else theta)


def signed_magnitude(a: np.ndarray, deviator: np.ndarray) -> float:
    """Eq. 25: sign(a : s) sqrt(a : a / 2) for a (2, 2) anisotropy tensor and deviatoric stress."""
    return float(np.copysign(np.sqrt(0.5 * np.sum(a * a)), np.sum(a * deviator)))


def fit(normal: np.ndarray, fn: np.ndarray, ft: np.ndarray, branch: np.ndarray, deviator: np.ndarray) -> Anisotropy:
    """Second-order anisotropy of a set of contacts (see the module docstring).

    Parameters
    ----------
    normal : (C, 2) unit normals
    fn : (C,) normal forces, N/m
    ft : (C, 2) tangential forces, N/m (perpendicular to ``normal``)
    branch : (C, 2) branch vectors, m
    deviator : (2, 2) deviatoric stress, Pa (only its direction matters: the signs of Eq. 25)
    """
    c = len(fn)
    if c == 0:
        nan = float("nan")
        return Anisotropy(0, {s: np.full((2, 2), nan) for s in SOURCES}, {s: nan for s in SOURCES}, nan, nan)
    nn = np.einsum("ci,cj->cij", normal, normal)
    a_c = 4.0 * _dev(nn.mean(axis=0))
    weight = 1.0 / np.maximum(1.0 + np.einsum("ij,cij->c", a_c, nn), _FLOOR) / c
    dn = np.einsum("ci,ci->c", branch, normal)
    dt = branch - dn[:, None] * normal
    force_n = np.einsum("c,cij->ij", weight * fn, nn)
    force_t = np.einsum("c,ci,cj->ij", weight, ft, normal)
    branch_n = np.einsum("c,cij->ij", weight * dn, nn)
    branch_t = np.einsum("c,ci,cj->ij", weight, dt, normal)
    f0, d0 = float(np.trace(force_n)), float(np.trace(branch_n))
    tensors = {"c": a_c, "n": 4.0 * _dev(force_n) / f0, "t": 4.0 * _dev(_sym(force_t)) / f0,
               "dn": 4.0 * _dev(branch_n) / d0, "dt": 4.0 * _dev(_sym(branch_t)) / d0}
    return Anisotropy(c, tensors, {s: signed_magnitude(t, deviator) for s, t in tensors.items()}, f0, d0)


def network_anisotropy(contacts: BodyContacts, deviator: np.ndarray) -> dict[str, Anisotropy]:
    """Fits of all contacts (key ``"all"``) and of each type subset (keys of :data:`TYPES`)."""
    fits = {"all": fit(contacts.normal, contacts.fn, contacts.ft, contacts.branch, deviator)}
    for k, name in enumerate(TYPES):
        sub = contacts.subset(contacts.kind == k)
        fits[name] = fit(sub.normal, sub.fn, sub.ft, sub.branch, deviator)
    return fits


def subset_weights(contacts: BodyContacts, fits: dict[str, Anisotropy]) -> dict[str, float]:
    """Eq. 27's eps_m of each type subset present: alpha_m f_m d_m / sum_k alpha_k f_k d_k.

    alpha_m is the subset's share of the contacts, f_m and d_m its fit's f_0 (N/m) and d_0 (m);
    the weights are the subsets' shares of the mean stress (see the module docstring).
    """
    shares = {}
    for k, name in enumerate(TYPES):
        of_type = contacts.kind == k
        if of_type.any():
            shares[name] = of_type.mean() * fits[name].f0 * fits[name].d0
    total = sum(shares.values())
    return {name: float(v / total) for name, v in shares.items()} if total else {}


def weighted_half_sum(contacts: BodyContacts, fits: dict[str, Anisotropy]) -> float:
    """Eq. 27: sum_m eps_m (a_c^m + ... + a_dt^m) / 2 over the type subsets present."""
    weights = subset_weights(contacts, fits)
    return float(sum(w * fits[name].half_sum for name, w in weights.items())) if weights else float("nan")


def angular_histogram(normal: np.ndarray, fn: np.ndarray, bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact normals by direction, both n and -n counted (a contact has no front).

    Returns
    -------
    centres : (bins,) bin centres, rad, over [0, 2 pi)
    density : (bins,) fraction of contacts per radian (integrates to 1 over the circle)
    mean_fn : (bins,) mean normal force of the bin, N/m (NaN where the bin is empty)
    """
    theta = np.mod(np.arctan2(normal[:, 1], normal[:, 0]), 2 * np.pi)
    both = np.concatenate([theta, np.mod(theta + np.pi, 2 * np.pi)])
    forces = np.concatenate([fn, fn])
    edges = np.linspace(0.0, 2 * np.pi, bins + 1)
    counts = np.histogram(both, edges)[0]
    sums = np.histogram(both, edges, weights=forces)[0]
    width = 2 * np.pi / bins
    mean_fn = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return 0.5 * (edges[1:] + edges[:-1]), counts / max(len(both), 1) / width, mean_fn
