"""Micro quantities of one frame: forces and counts by contact type (paper Eqs. 20-22).

Contacts are the body-level particle-particle contacts of :mod:`contacts` (wall contacts
are not counted). G = coarse (gravel) body, S = sand body.

- Eq. 20: Z = 2 N_c / N_p, N_p = N_G + N_S.
- Eq. 21, as the paper writes it: Z_GG = N_c^GG / N_G, Z_GS = N_c^GS / N_p,
  Z_SS = N_c^SS / N_S. These are not parts of Z (Z = 2 (N_GG + N_GS + N_SS) / N_p); a
  ratio whose body count is zero (Z_SS without sand) is NaN.
- Strong (weak) contacts carry a normal force above (at or below) the mean normal force of
  all contacts of the frame; their coordination numbers use Eq. 21's denominators.
- Eq. 22: S_CP = 100 N_CS / N_C, percent of contacts sliding.

Every coordination number is given twice: over all bodies, and with rattlers removed
(suffix ``_nr``: bodies with fewer than two contacts and their contacts left out).
"""

from __future__ import annotations

import numpy as np

from gsmtools.analysis.contacts import TYPES, Bodies, BodyContacts


def _ratio(a: float, b: float) -> float:
    return float(a) / b if b > 0 else float("nan")


def coordination(bodies: Bodies, contacts: BodyContacts, keep: np.ndarray | None = None,
                 suffix: str = "") -> dict[str, float]:
    """Z, Z_GG, Z_GS, Z_SS and their strong and weak parts (dimensionless), over the bodies ``keep``.

    Parameters
    ----------
    keep : (B,) bool, optional
        Bodies counted (default all); a contact counts when both its bodies are kept.
    suffix : str
        Appended to every key (``"_nr"`` for the rattler-free counts).
    """
    keep = np.ones(len(bodies.id), dtype=bool) if keep is None else keep
    counted = keep[contacts.i1] & keep[contacts.i2]
    n_g = int(np.count_nonzero(keep & ~bodies.sand))
    n_s = int(np.count_nonzero(keep & bodies.sand))
    n_p = n_g + n_s
    kind, fn = contacts.kind[counted], contacts.fn[counted]
    strong = fn > (contacts.fn.mean() if len(contacts) else 0.0)
    out = {f"Z{suffix}": _ratio(2 * len(kind), n_p)}
    for k, (name, denominator) in enumerate(zip(TYPES, (n_g, n_p, n_s))):
        of_type = kind == k
        out[f"Z_{name}{suffix}"] = _ratio(np.count_nonzero(of_type), denominator)
        out[f"Z_{name}_strong{suffix}"] = _ratio(np.count_nonzero(of_type & strong), denominator)
        out[f"Z_{name}_weak{suffix}"] = _ratio(np.count_nonzero(of_type & ~strong), denominator)
    return out


def force_statistics(contacts: BodyContacts) -> dict[str, float]:
    """Mean normal force (N/m), contact counts and sliding percentage (Eq. 22), overall and per type."""
    out = {"fn_mean": float(contacts.fn.mean()) if len(contacts) else float("nan"), "n_contacts": float(len(contacts)),
           "S_CP": 100.0 * _ratio(np.count_nonzero(contacts.sliding), len(contacts))}
    strong = contacts.fn > out["fn_mean"]
    out["strong_fraction"] = _ratio(np.count_nonzero(strong), len(contacts))
    for k, name in enumerate(TYPES):
        of_type = contacts.kind == k
        n = int(np.count_nonzero(of_type))
        out[f"fn_{name}"] = float(contacts.fn[of_type].mean()) if n else float("nan")
        out[f"n_{name}"] = float(n)
        out[f"S_CP_{name}"] = 100.0 * _ratio(np.count_nonzero(contacts.sliding & of_type), n)
    return out
