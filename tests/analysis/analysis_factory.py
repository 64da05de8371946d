"""Synthetic inputs of the analysis tests: direction samples and hand-built frames."""

import numpy as np


def sample_directions(rng: np.random.Generator, n: int, a: float, theta0: float) -> np.ndarray:
    """(n, 2) unit normals drawn from E(theta) = (1 + a cos 2(theta - theta0)) / 2 pi by rejection."""
    out = np.empty(0)
    while out.size < n:
        theta = rng.uniform(0, 2 * np.pi, 2 * n)
        keep = rng.uniform(0, 1 + abs(a), 2 * n) < 1 + a * np.cos(2 * (theta - theta0))
        out = np.concatenate([out, theta[keep]])
    theta = out[:n]
    return np.column_stack([np.cos(theta), np.sin(theta)])


def square_of_four(r: float, fx: float, fy: float) -> tuple[dict, dict, dict, np.ndarray]:
    """Four discs of radius r in a 2 x 2 square lattice filling a box of side 4r, in equilibrium.

    Each horizontal contact (disc-disc and disc-wall) carries the compression ``fx``, each
    vertical one ``fy`` (N/m). Bodies 1, 2 (bottom) are coarse, 3, 4 (top) sand. Returns the
    frame's bodies, contacts and wall_contacts tables and the walls (4,).
    """
    xy = np.array([[r, r], [3 * r, r], [r, 3 * r], [3 * r, 3 * r]])
    bodies = {"id": np.arange(1, 5), "class": np.array(["coarse", "coarse", "sand", "sand"]),
              "x": xy[:, 0], "y": xy[:, 1], "angle": np.zeros(4), "mass": np.ones(4)}
    pairs = np.array([[2, 1], [4, 3], [3, 1], [4, 2]])  # (atom/body 1, atom/body 2): right-left, top-bottom
    normal = xy[pairs[:, 0] - 1] - xy[pairs[:, 1] - 1]
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    contacts = {"atom1": pairs[:, 0], "atom2": pairs[:, 1], "body1": pairs[:, 0], "body2": pairs[:, 1],
                "point": 0.5 * (xy[pairs[:, 0] - 1] + xy[pairs[:, 1] - 1]), "normal": normal,
                "fn": np.array([fx, fx, fy, fy]), "ft": np.zeros((4, 2)), "overlap": np.full(4, 1e-6),
                "sliding": np.zeros(4, dtype=bool)}
    wall = np.array([0, 0, 1, 1, 2, 2, 3, 3])
    body = np.array([1, 3, 2, 4, 1, 2, 3, 4])
    point = np.column_stack([np.where(wall == 0, 0.0, np.where(wall == 1, 4 * r, xy[body - 1, 0])),
                             np.where(wall == 2, 0.0, np.where(wall == 3, 4 * r, xy[body - 1, 1]))])
    force = np.array([[fx, 0], [fx, 0], [-fx, 0], [-fx, 0], [0, fy], [0, fy], [0, -fy], [0, -fy]], dtype=float)
    walls = {"wall": wall, "atom": body, "body": body, "point": point, "force": force}
    return bodies, contacts, walls, np.array([0.0, 4 * r, 0.0, 4 * r])
