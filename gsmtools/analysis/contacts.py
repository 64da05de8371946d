"""Body-level contacts: the disc contacts of a frame merged per pair of bodies, and typed.

A coarse body is a clump of discs, so two bodies can touch at several disc pairs. The
analysis works on bodies (DESIGN.md section 7): all disc-disc contacts between the same
two bodies become one contact with

- force = the sum of the disc contacts' forces (on the body with the smaller id, "body 1");
- normal = the direction of the summed normal-force vectors sum(max(fn, 0) n), or of the
  summed normals when none of them pushes; it points from body 2 to body 1; the merged
  normal force is the summed force along it, the tangential force the rest;
- branch vector = centre of mass of body 1 minus that of body 2, m (Eq. 13's d);
- contact point = the mean of the disc contact points weighted by max(fn, 0) (plain mean
  when none pushes);
- sliding (Eq. 22) when it bears (merged f_n > 0) and any of its disc contacts bears and has
  |f_t| > threshold mu f_n (a contact of a frictionless run never slides: the ratio is
  undefined there; nor does one whose f_n is zero or tensile, which only a viscous dashpot
  pulling apart can make: its Coulomb limit is 0, and counting it would call every
  separating contact sliding).

Each contact is typed GG, GS or SS from the classes of its two bodies (G = "coarse",
S = "sand"). Wall contacts are not merged with them: they stay disc-wall records, used by
the stress (Eq. 13's boundary terms) and the rattler rule only.

**Rattlers**: a body with fewer than two contacts, counting each touching wall once, takes
no part in a force chain. Coordination numbers are given both ways (:mod:`micro`): over
every body (Eq. 20 as written) and over the bodies that are not rattlers, counting only the
contacts between two of them (one pass, no iteration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TYPES = ("GG", "GS", "SS")
"""Contact types, indexed by :attr:`BodyContacts.kind`: 0 gravel-gravel, 1 gravel-sand, 2 sand-sand."""


@dataclass(frozen=True, eq=False)
class Bodies:
    """The bodies of a frame.

    Attributes
    ----------
    id : (B,) ndarray of int, sorted
    xy : (B, 2) ndarray of float, centres of mass, m
    sand : (B,) ndarray of bool, True for class "sand" (S), False for "coarse" (G)
    """

    id: np.ndarray
    xy: np.ndarray
    sand: np.ndarray

    @classmethod
    def from_table(cls, table: dict[str, np.ndarray]) -> Bodies:
        """From a frame's ``bodies`` table (:mod:`gsmtools.dem.runfile`)."""
        ids = np.asarray(table["id"], dtype=np.int64)
        order = np.argsort(ids, kind="stable")
        classes = np.asarray(table["class"]).astype(str)[order]
        unknown = sorted(set(classes) - {"coarse", "sand"})
        if unknown:
            raise ValueError(f"unknown body classes {unknown}; expected 'coarse' or 'sand'")
        xy = np.column_stack([np.asarray(table["x"], dtype=np.float64), np.asarray(table["y"], dtype=np.float64)])
        return cls(id=ids[order], xy=xy[order], sand=classes == "sand")

    def index(self, ids: np.ndarray) -> np.ndarray:
        """Positions in this table of the body ids ``ids``; ValueError for an id not present."""
        ids = np.asarray(ids, dtype=np.int64)
        pos = np.searchsorted(self.id, ids)
        pos = np.minimum(pos, len(self.id) - 1)
        if len(self.id) == 0 or np.any(self.id[pos] != ids):
            bad = ids[self.id[pos] != ids] if len(self.id) else ids
            raise ValueError(f"contacts name bodies {np.unique(bad)[:5].tolist()} that the frame does not list")
        return pos

    @property
    def n_coarse(self) -> int:
        return int(np.count_nonzero(~self.sand))

    @property
    def n_sand(self) -> int:
        return int(np.count_nonzero(self.sand))


@dataclass(frozen=True, eq=False)
class BodyContacts:
    """Body-level particle-particle contacts of one frame (C contacts).

    Attributes
    ----------
    i1, i2 : (C,) ndarray of int
        Positions in :class:`Bodies` of body 1 (smaller id) and body 2.
    kind : (C,) ndarray of int
        0 GG, 1 GS, 2 SS (:data:`TYPES`).
    normal : (C, 2) ndarray of float
        Unit normal from body 2 to body 1.
    force : (C, 2) ndarray of float
        Total force on body 1, N/m.
    fn : (C,) ndarray of float
        Normal force ``force . normal``, N/m, compression positive.
    ft : (C, 2) ndarray of float
        Tangential force ``force - fn normal`` on body 1, N/m.
    branch : (C, 2) ndarray of float
        Centre of body 1 minus centre of body 2, m.
    point : (C, 2) ndarray of float
        Contact point, m.
    sliding : (C,) ndarray of bool
        Eq. 22's sliding test passed by any of the bearing disc contacts of a bearing contact.
    n_discs : (C,) ndarray of int
        Disc contacts merged into each.
    """

    i1: np.ndarray
    i2: np.ndarray
    kind: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    branch: np.ndarray
    point: np.ndarray
    sliding: np.ndarray
    n_discs: np.ndarray

    def __len__(self) -> int:
        return len(self.fn)

    def subset(self, mask: np.ndarray) -> BodyContacts:
        """The contacts where ``mask`` is True."""
        return BodyContacts(**{k: getattr(self, k)[mask] for k in self.__dataclass_fields__})


@dataclass(frozen=True, eq=False)
class WallContacts:
    """Disc-wall contacts of one frame (W records), as the run file gives them.

    ``body`` (W,) positions in :class:`Bodies`; ``wall`` (W,) 0 xlo, 1 xhi, 2 ylo, 3 yhi;
    ``point`` (W, 2) m; ``force`` (W, 2) N/m, the wall's force on the disc.
    """

    body: np.ndarray
    wall: np.ndarray
    point: np.ndarray
    force: np.ndarray

    @classmethod
    def from_table(cls, table: dict[str, np.ndarray], bodies: Bodies) -> WallContacts:
        return cls(body=bodies.index(table["body"]), wall=np.asarray(table["wall"], dtype=np.int64),
                   point=np.asarray(table["point"], dtype=np.float64).reshape(-1, 2),
                   force=np.asarray(table["force"], dtype=np.float64).reshape(-1, 2))


def _group_sum(inverse: np.ndarray, weights: np.ndarray, m: int) -> np.ndarray:
    return np.bincount(inverse, weights=weights, minlength=m)


def merge_contacts(bodies: Bodies, contacts: dict[str, np.ndarray], mu: float,
                   sliding_threshold: float) -> BodyContacts:
    """Merge a frame's disc-disc contacts into body-level contacts (see the module docstring).

    Parameters
    ----------
    bodies : Bodies
    contacts : dict
        The frame's ``contacts`` table: ``body1``, ``body2`` (D,), ``point`` (D, 2) m,
        ``normal`` (D, 2) from atom 2 to atom 1, ``fn`` (D,) N/m, ``ft`` (D, 2) N/m on atom 1.
    mu : float
        Particle friction coefficient of the run.
    sliding_threshold : float
        Eq. 22's threshold on |f_t| / (mu f_n) (paper: 0.9999).
    """
    b1 = np.asarray(contacts["body1"], dtype=np.int64)
    b2 = np.asarray(contacts["body2"], dtype=np.int64)
    normal = np.asarray(contacts["normal"], dtype=np.float64).reshape(-1, 2)
    fn = np.asarray(contacts["fn"], dtype=np.float64)
    ft = np.asarray(contacts["ft"], dtype=np.float64).reshape(-1, 2)
    point = np.asarray(contacts["point"], dtype=np.float64).reshape(-1, 2)
    if np.any(b1 == b2):
        raise ValueError("a disc contact joins two discs of the same body (intra-body pairs must be excluded)")
    slides = (np.hypot(ft[:, 0], ft[:, 1]) > sliding_threshold * mu * fn) & (fn > 0) & (mu > 0)
    sign = np.where(b1 > b2, -1.0, 1.0)[:, None]  # make body 1 the smaller id: normal and force flip
    normal, ft = normal * sign, ft * sign
    i1 = bodies.index(np.minimum(b1, b2))
    i2 = bodies.index(np.maximum(b1, b2))
    key = i1 * len(bodies.id) + i2
    unique, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    m = len(unique)
    force = fn[:, None] * normal + ft
    total = np.column_stack([_group_sum(inverse, force[:, 0], m), _group_sum(inverse, force[:, 1], m)])
    push = np.maximum(fn, 0.0)
    pushing = _group_sum(inverse, push, m) > 0
    weight = np.where(pushing[inverse], push, 1.0)
    direction = np.column_stack([_group_sum(inverse, weight * normal[:, 0], m),
                                 _group_sum(inverse, weight * normal[:, 1], m)])
    length = np.hypot(direction[:, 0], direction[:, 1])
    merged_normal = np.where(length[:, None] > 0, direction / np.where(length > 0, length, 1.0)[:, None],
                             normal[first])  # opposite normals of zero force: keep the first
    w_sum = _group_sum(inverse, weight, m)
    merged_point = np.column_stack([_group_sum(inverse, weight * point[:, 0], m),
                                    _group_sum(inverse, weight * point[:, 1], m)]) / w_sum[:, None]
    fn_merged = np.einsum("ij,ij->i", total, merged_normal)
    j1, j2 = i1[first], i2[first]
    return BodyContacts(
        i1=j1, i2=j2, kind=bodies.sand[j1].astype(np.int64) + bodies.sand[j2],
        normal=merged_normal, force=total, fn=fn_merged, ft=total - fn_merged[:, None] * merged_normal,
        branch=bodies.xy[j1] - bodies.xy[j2], point=merged_point,
        sliding=(_group_sum(inverse, slides.astype(np.float64), m) > 0) & (fn_merged > 0),
        n_discs=np.bincount(inverse, minlength=m),
    )


def rattlers(bodies: Bodies, contacts: BodyContacts, walls: WallContacts) -> np.ndarray:
    """(B,) bool: bodies with fewer than two contacts (each touching wall counted once)."""
    n = len(bodies.id)
    count = np.bincount(contacts.i1, minlength=n) + np.bincount(contacts.i2, minlength=n)
    body_wall = np.unique(walls.body * 4 + walls.wall)
    count += np.bincount(body_wall // 4, minlength=n)
    return count < 2
