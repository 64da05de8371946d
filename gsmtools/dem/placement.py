"""Random sequential placement of rigid multi-disc bodies in a box, without overlap.

A body is a rigid set of discs ``(x, y, r)`` given in its own frame (a *shape*); placing it
means choosing a centre and an angle. Bodies are placed in a fixed queue of shapes, in
batches, all in numpy:

1. **Candidates.** Each body still waiting gets a candidate pose: an angle uniform in
   ``[0, 2 pi)`` and a centre uniform in the box inset by the body's *inner reach*
   ``max_i(r_i - |c_i|)`` (no pose with a centre closer to a wall can fit). Candidates with a
   disc outside the box are dropped. When few candidates succeed, the waiting bodies are
   repeated so that a batch still holds enough tries; the shape of a body never changes
   between tries, so the drawn shape distribution is not biased towards shapes that fit easily.
2. **Fast reject by bounding circles.** A cell list of the bodies placed so far (cells as wide
   as the largest sum of two bounding radii, so that only the 3 x 3 neighbouring cells need to
   be searched) gives, for every candidate, the placed bodies whose bounding circles overlap its
   own. All other pairs are dismissed without looking at their discs.
3. **Exact check.** For the remaining pairs, every disc of one body is tested against every
   disc of the other; a candidate with any disc pair closer than ``r_i + r_j`` is dropped.
4. **Within the batch.** The survivors are checked against each other the same way and
   accepted greedily in draw order: a candidate is kept if its body is not placed yet and it
   overlaps no candidate kept earlier in the batch.

Placement stops with :class:`BoxFullError` when ``max_failures`` candidates in a row were
rejected: the box is too full for random sequential placement.

Lengths are in any one unit (metres in :mod:`gsmtools.dem.sample`); angles in radians.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

MIN_BATCH = 64
"""Fewest candidates drawn per batch (keeps the per-batch overhead small near the end)."""
MAX_BATCH = 4096
"""Most candidates drawn per batch (bounds the memory of the pair checks)."""


class BoxFullError(ValueError):
    """Placement stalled: ``max_failures`` candidates in a row were rejected."""


@dataclass(frozen=True, eq=False)
class Placement:
    """Poses and discs of placed bodies, in queue order.

    Attributes
    ----------
    x, y : (N,) ndarray of float
        Body centre (origin of the shape frame), length unit of the box.
    angle : (N,) ndarray of float
        Rotation of the shape frame, rad, in ``[0, 2 pi)``.
    disc_x, disc_y, disc_r : (D,) ndarray of float
        Placed discs, grouped by body: body ``i`` owns ``disc_start[i]:disc_start[i + 1]``.
    disc_start : (N + 1,) ndarray of int
        Offsets of each body's discs.
    """

    x: np.ndarray
    y: np.ndarray
    angle: np.ndarray
    disc_x: np.ndarray
    disc_y: np.ndarray
    disc_r: np.ndarray
    disc_start: np.ndarray

    def __post_init__(self) -> None:
        n, d = len(self.x), len(self.disc_x)
        if not (len(self.y) == len(self.angle) == n and len(self.disc_start) == n + 1):
            raise ValueError("body arrays of a Placement differ in length")
        if not (len(self.disc_y) == len(self.disc_r) == d and self.disc_start[-1] == d):
            raise ValueError("disc arrays of a Placement differ in length")

    @property
    def n_discs(self) -> np.ndarray:
        """(N,) ndarray of int: number of discs of each body."""
        return np.diff(self.disc_start)


class _Bodies(NamedTuple):
    """Bodies for the pair checks: centre, bounding radius and flat discs."""

    cx: np.ndarray  # (n,)
    cy: np.ndarray  # (n,)
    bound: np.ndarray  # (n,) bounding radius about the centre
    dx: np.ndarray  # (d,) discs, grouped by body
    dy: np.ndarray
    dr: np.ndarray
    start: np.ndarray  # (n,) first disc of each body
    count: np.ndarray  # (n,) discs of each body


def place_bodies(
    box: tuple[float, float, float, float],
    shapes: Sequence[np.ndarray],
    queue: np.ndarray,
    rng: np.random.Generator,
    obstacles: Placement | None = None,
    max_failures: int = 20_000,
) -> Placement:
    """Place one body of shape ``shapes[queue[i]]`` for every ``i``, without any disc overlap.

    Parameters
    ----------
    box : (xlo, xhi, ylo, yhi) of float
        The box; every disc ends up entirely inside it.
    shapes : sequence of (k_t, 3) array_like of float
        Discs ``(x, y, r)`` of each shape in its body frame, box length unit; ``r > 0``.
    queue : (N,) array_like of int
        Shape index of each body to place.
    rng : numpy.random.Generator
        Source of all random draws (the result is a function of its state).
    obstacles : Placement, optional
        Bodies already in the box (for instance coarse bodies before sand); never moved,
        never overlapped.
    max_failures : int
        Rejected candidates in a row after which placement gives up.

    Returns
    -------
    Placement
        The new bodies only, in queue order.

    Raises
    ------
    ValueError
        If a queued shape cannot fit in the box in any pose (its inner reach exceeds half a side).
    BoxFullError
        If ``max_failures`` candidates in a row were rejected.
    """
    xlo, xhi, ylo, yhi = (float(v) for v in box)
    flat = np.concatenate([np.asarray(s, dtype=np.float64).reshape(-1, 3) for s in shapes])
    k = np.array([len(s) for s in shapes], dtype=np.int64)
    t_start = np.cumsum(k) - k
    dist = np.hypot(flat[:, 0], flat[:, 1])
    bound = np.maximum.reduceat(dist + flat[:, 2], t_start)
    inner = np.maximum(np.maximum.reduceat(flat[:, 2] - dist, t_start), 0.0)
    queue = np.asarray(queue, dtype=np.int64).reshape(-1)
    n = len(queue)
    if n and 2.0 * inner[queue].max() > min(xhi - xlo, yhi - ylo):
        raise ValueError(
            f"a shape reaches {inner[queue].max():g} from its centre in every direction: "
            f"it cannot fit in the box {box}"
        )

    placed = _from_placement(obstacles) if obstacles is not None else _empty()
    r_cand = float(bound[queue].max()) if n else 0.0
    cell = r_cand + max(r_cand, float(placed.bound.max(initial=0.0)))

    body_acc = np.zeros(n, dtype=bool)
    poses = np.zeros((n, 3))  # x, y, angle of each queued body
    new_groups: list[_Bodies] = []
    new_ids: list[np.ndarray] = []
    rate, failures = 1.0, 0
    while not body_acc.all():
        waiting = np.flatnonzero(~body_acc)
        m = int(np.clip(np.ceil(1.25 * len(waiting) / rate), MIN_BATCH, MAX_BATCH))
        cand_body = np.resize(waiting, m)
        t = queue[cand_body]
        ang = rng.uniform(0.0, 2.0 * np.pi, m)
        cx = rng.uniform(xlo + inner[t], xhi - inner[t])
        cy = rng.uniform(ylo + inner[t], yhi - inner[t])
        cand = _pose(flat, t_start[t], k[t], bound[t], cx, cy, ang)
        ok = _inside(cand, xlo, xhi, ylo, yhi)
        ok[ok] = ~_hits(_subset(cand, ok), placed, cell, (xlo, xhi, ylo, yhi))
        keep = _greedy(_subset(cand, ok), cand_body[ok], cell, (xlo, xhi, ylo, yhi))
        chosen = np.flatnonzero(ok)[keep]
        if len(chosen):
            group = _subset(cand, _mask(m, chosen))
            new_groups.append(group)
            new_ids.append(cand_body[chosen])
            placed = _concat([placed, group])
            body_acc[cand_body[chosen]] = True
            poses[cand_body[chosen]] = np.column_stack([cx[chosen], cy[chosen], ang[chosen]])
            failures = 0
        else:
            failures += m
            if failures >= max_failures:
                raise BoxFullError(
                    f"placed {int(body_acc.sum())} of {n} bodies; the last {failures} candidates all "
                    "overlapped a body already placed or a wall: the box is too full"
                )
        rate = max(len(chosen) / m, 1.0 / MAX_BATCH)
    return _in_queue_order(new_groups, new_ids, poses)


def _expand(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For groups of sizes ``counts``: the group of each element and its rank in the group."""
    counts = np.asarray(counts, dtype=np.int64)
    owner = np.repeat(np.arange(len(counts)), counts)
    local = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner, local


def _mask(n: int, idx: np.ndarray) -> np.ndarray:
    m = np.zeros(n, dtype=bool)
    m[idx] = True
    return m


def _pose(flat, start, count, bound, cx, cy, ang) -> _Bodies:
    """Discs of shapes ``flat[start:start + count]`` rotated by ``ang`` and moved to ``(cx, cy)``."""
    owner, local = _expand(count)
    src = start[owner] + local
    c, s = np.cos(ang)[owner], np.sin(ang)[owner]
    dx = cx[owner] + c * flat[src, 0] - s * flat[src, 1]
    dy = cy[owner] + s * flat[src, 0] + c * flat[src, 1]
    return _Bodies(cx, cy, bound, dx, dy, flat[src, 2], np.cumsum(count) - count, count)


def _inside(b: _Bodies, xlo, xhi, ylo, yhi) -> np.ndarray:
    """(n,) bool: every disc of the body lies inside the box."""
    out = (b.dx - b.dr < xlo) | (b.dx + b.dr > xhi) | (b.dy - b.dr < ylo) | (b.dy + b.dr > yhi)
    owner, _ = _expand(b.count)
    return np.bincount(owner[out], minlength=len(b.cx)) == 0


def _subset(b: _Bodies, mask: np.ndarray) -> _Bodies:
    """The bodies selected by ``mask``, their discs re-packed."""
    owner, _ = _expand(b.count)
    disc = mask[owner]
    count = b.count[mask]
    return _Bodies(
        b.cx[mask], b.cy[mask], b.bound[mask], b.dx[disc], b.dy[disc], b.dr[disc], np.cumsum(count) - count, count
    )


def _concat(parts: Sequence[_Bodies]) -> _Bodies:
    count = np.concatenate([p.count for p in parts])
    cols = [np.concatenate([getattr(p, f) for p in parts]) for f in ("cx", "cy", "bound", "dx", "dy", "dr")]
    return _Bodies(*cols, np.cumsum(count) - count, count)


def _empty() -> _Bodies:
    z, zi = np.zeros(0), np.zeros(0, dtype=np.int64)
    return _Bodies(z, z, z, z, z, z, zi, zi)


def _from_placement(p: Placement) -> _Bodies:
    count = p.n_discs.astype(np.int64)
    owner, _ = _expand(count)
    reach = np.hypot(p.disc_x - p.x[owner], p.disc_y - p.y[owner]) + p.disc_r
    bound = np.zeros(len(count))
    np.maximum.at(bound, owner, reach)
    return _Bodies(p.x, p.y, bound, p.disc_x, p.disc_y, p.disc_r, p.disc_start[:-1].astype(np.int64), count)


def _bounding_pairs(q: _Bodies, p: _Bodies, cell: float, box) -> tuple[np.ndarray, np.ndarray]:
    """Pairs ``(i, j)`` whose bounding circles overlap, from a cell list of ``p``.

    ``cell`` must be at least the largest ``q.bound + p.bound``, so that the 3 x 3 cells around
    a query's cell hold every partner. ``box`` is ``(xlo, xhi, ylo, yhi)``.
    """
    xlo, xhi, ylo, yhi = box
    nx = max(1, int(np.ceil((xhi - xlo) / cell)))
    ny = max(1, int(np.ceil((yhi - ylo) / cell)))

    def cell_of(x, y):
        ix = np.clip(((x - xlo) / cell).astype(np.int64), 0, nx - 1)
        iy = np.clip(((y - ylo) / cell).astype(np.int64), 0, ny - 1)
        return ix, iy

    px, py = cell_of(p.cx, p.cy)
    p_cell = py * nx + px
    order = np.argsort(p_cell, kind="stable")
    n_in = np.bincount(p_cell, minlength=nx * ny)
    first = np.cumsum(n_in) - n_in

    qx, qy = cell_of(q.cx, q.cy)
    step = np.array([-1, 0, 1])
    nbx = (qx[:, None, None] + step[None, None, :]).repeat(3, axis=1).reshape(len(q.cx), 9)
    nby = (qy[:, None, None] + step[None, :, None]).repeat(3, axis=2).reshape(len(q.cx), 9)
    valid = (nbx >= 0) & (nbx < nx) & (nby >= 0) & (nby < ny)
    nb = np.where(valid, nby * nx + nbx, 0).ravel()
    counts = np.where(valid.ravel(), n_in[nb], 0)
    owner, local = _expand(counts)
    i = owner // 9
    j = order[first[nb][owner] + local]
    close = (q.cx[i] - p.cx[j]) ** 2 + (q.cy[i] - p.cy[j]) ** 2 < (q.bound[i] + p.bound[j]) ** 2
    return i[close], j[close]


def _discs_touch(q: _Bodies, p: _Bodies, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(P,) bool: some disc of body ``q[i]`` overlaps some disc of body ``p[j]``.

    Only discs that reach into the other body's bounding circle can touch it; all pairs of
    those discs are tested exactly.
    """
    qa, qn = _discs_near(q, i, p.cx[j], p.cy[j], p.bound[j])
    pb, pn = _discs_near(p, j, q.cx[i], q.cy[i], q.bound[i])
    owner, local = _expand(qn * pn)
    pn_o = pn[owner]
    a = qa[(np.cumsum(qn) - qn)[owner] + local // pn_o]
    b = pb[(np.cumsum(pn) - pn)[owner] + local % pn_o]
    hit = (q.dx[a] - p.dx[b]) ** 2 + (q.dy[a] - p.dy[b]) ** 2 < (q.dr[a] + p.dr[b]) ** 2
    return np.bincount(owner[hit], minlength=len(i)) > 0


def _discs_near(b: _Bodies, i: np.ndarray, cx, cy, radius) -> tuple[np.ndarray, np.ndarray]:
    """Discs of bodies ``b[i]`` overlapping the circles ``(cx, cy, radius)``, one circle per entry of ``i``.

    Returns the disc indices, grouped by entry, and the number of discs kept per entry.
    """
    owner, local = _expand(b.count[i])
    disc = b.start[i][owner] + local
    near = (b.dx[disc] - cx[owner]) ** 2 + (b.dy[disc] - cy[owner]) ** 2 < (b.dr[disc] + radius[owner]) ** 2
    return disc[near], np.bincount(owner[near], minlength=len(i))


def _hits(q: _Bodies, p: _Bodies, cell: float, box) -> np.ndarray:
    """(n_q,) bool: candidate ``q[i]`` overlaps some placed body of ``p``."""
    if len(p.cx) == 0 or len(q.cx) == 0:
        return np.zeros(len(q.cx), dtype=bool)
    i, j = _bounding_pairs(q, p, cell, box)
    touch = _discs_touch(q, p, i, j)
    return np.bincount(i[touch], minlength=len(q.cx)) > 0


def _greedy(q: _Bodies, body: np.ndarray, cell: float, box) -> np.ndarray:
    """(n_q,) bool: candidates kept in draw order, one per body, none overlapping another kept."""
    keep = np.zeros(len(q.cx), dtype=bool)
    if len(q.cx) == 0:
        return keep
    i, j = _bounding_pairs(q, q, cell, box)
    later = i > j  # i conflicts with an earlier candidate j
    i, j = i[later], j[later]
    touch = _discs_touch(q, q, i, j)
    i, j = i[touch], j[touch]
    order = np.argsort(i, kind="stable")
    i, j = i[order], j[order]
    lo = np.searchsorted(i, np.arange(len(q.cx)), "left")
    hi = np.searchsorted(i, np.arange(len(q.cx)), "right")
    taken: set[int] = set()
    for c, (b, a, z) in enumerate(zip(body.tolist(), lo.tolist(), hi.tolist())):
        if b in taken or keep[j[a:z]].any():
            continue
        keep[c] = True
        taken.add(b)
    return keep


def _in_queue_order(groups: list[_Bodies], ids: list[np.ndarray], poses: np.ndarray) -> Placement:
    """Assemble the accepted bodies, placed in batches, into a Placement in queue order."""
    if not groups:
        z = np.zeros(0)
        return Placement(z, z, z, z, z, z, np.zeros(1, dtype=np.int64))
    allb = _concat(groups)
    order = np.argsort(np.concatenate(ids), kind="stable")
    count = allb.count[order]
    owner, local = _expand(count)
    src = allb.start[order][owner] + local
    start = np.concatenate([[0], np.cumsum(count)])
    return Placement(poses[:, 0], poses[:, 1], poses[:, 2], allb.dx[src], allb.dy[src], allb.dr[src], start)
