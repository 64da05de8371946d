"""Probability densities of EI, AI, Rg with normal and Lorentz (Cauchy) fits (paper Fig. 11).

For each library and each index the statistics hold the histogram density, the maximum-
likelihood normal fit (mean, sd), the maximum-likelihood Lorentz fit (location x0, half width
gamma; :func:`scipy.stats.cauchy.fit`, started from the median and half the interquartile
range), and, for both fits, the log-likelihood and the Kolmogorov-Smirnov statistic. Both
fits have two parameters, so the one with the larger log-likelihood is reported as
``better_fit``. An index with fewer than 3 values, or with all values equal, has no fits
(``None``). The Lorentz MLE does not exist when half or more of the values are equal (Copas
1975, Biometrika 62: the likelihood grows without bound as gamma -> 0), as for AI = 0 of
many smooth convex outlines; values within 1e-9 of their range count as equal, so that
round-off ties too. Then ``cauchy`` is ``None`` and ``better_fit`` is ``normal``.

JSON layout written by :func:`write_stats`::

    {"libraries": [
        {"material": "ballast", "library_name": "L_B", "n": 768,
         "indexes": {"EI": {"n": 768, "mean": ..., "sd": ..., "median": ...,
                            "histogram": {"edges": [...], "density": [...]},
                            "normal": {"mean": ..., "sd": ..., "loglik": ..., "ks": ...},
                            "cauchy": {"location": ..., "scale": ..., "loglik": ..., "ks": ...},
                            "better_fit": "normal" | "cauchy"},
                     "AI": {...}, "Rg": {...}}},
        ...]}

Libraries keep the order they are given in (the config's materials: ballast, cobble, sand in
the demo), as the rows of Fig. 11.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from scipy import stats as st

from gsmtools.io.atomic import atomic_path
from gsmtools.library.store import ShapeLibrary, read_library

#: The indexes of Fig. 11, one column each.
FIG11_INDEXES = ("EI", "AI", "Rg")
#: Values closer than this fraction of their range count as equal (round-off, e.g. AI ~ 1e-17).
_TIE = 1e-9


def fit_index(values: np.ndarray, bins: int | str = "auto") -> dict[str, Any]:
    """Histogram density and normal and Lorentz fits of one index.

    Parameters
    ----------
    values : (N,) ndarray of float
        Index values of a library (dimensionless).
    bins : int or str
        Histogram bins, as :func:`numpy.histogram_bin_edges` takes them.

    Returns
    -------
    dict
        ``n``, ``mean``, ``sd`` (population, the MLE), ``median``, ``histogram`` (``edges``
        (B + 1,), ``density`` (B,)), ``normal``, ``cauchy`` and ``better_fit`` as in the module
        docstring; plain Python floats and lists.
    """
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    density, edges = np.histogram(x, bins=bins, density=True)
    out: dict[str, Any] = {
        "n": int(len(x)),
        "mean": float(np.mean(x)),
        "sd": float(np.std(x)),
        "median": float(np.median(x)),
        "histogram": {"edges": edges.tolist(), "density": density.tolist()},
        "normal": None,
        "cauchy": None,
        "better_fit": None,
    }
    if len(x) < 3 or np.ptp(x) == 0:
        return out
    mean, sd = st.norm.fit(x)
    out["normal"] = {
        "mean": float(mean),
        "sd": float(sd),
        "loglik": float(st.norm.logpdf(x, mean, sd).sum()),
        "ks": float(st.kstest(x, "norm", args=(mean, sd)).statistic),
    }
    out["better_fit"] = "normal"
    ties = np.unique(np.round((x - x.min()) / np.ptp(x) / _TIE), return_counts=True)[1].max()
    if 2 * ties >= len(x):
        return out
    location, scale = st.cauchy.fit(x)
    out["cauchy"] = {
        "location": float(location),
        "scale": float(scale),
        "loglik": float(st.cauchy.logpdf(x, location, scale).sum()),
        "ks": float(st.kstest(x, "cauchy", args=(location, scale)).statistic),
    }
    out["better_fit"] = "normal" if out["normal"]["loglik"] >= out["cauchy"]["loglik"] else "cauchy"
    return out


def library_stats(libs: Sequence[ShapeLibrary], bins: int | str = "auto") -> dict[str, Any]:
    """Fig. 11 statistics of EI, AI and Rg for each library.

    Parameters
    ----------
    libs : sequence of ShapeLibrary
        One to three (or more) libraries.
    bins : int or str
        Histogram bins (see :func:`fit_index`).

    Returns
    -------
    dict
        ``{"libraries": [...]}`` in the order of ``libs`` (module docstring).
    """
    return {
        "libraries": [
            {
                "material": lib.material,
                "library_name": lib.library_name,
                "n": len(lib),
                "indexes": {name: fit_index(getattr(lib, name), bins) for name in FIG11_INDEXES},
            }
            for lib in libs
        ]
    }


def write_stats(path_json: str | os.PathLike, stats: dict[str, Any]) -> None:
    """Write the statistics of :func:`library_stats` as JSON, atomically."""
    with atomic_path(path_json) as tmp:
        tmp.write_text(json.dumps(stats, indent=1) + "\n")


def plot_fig11(path_png: str | os.PathLike, stats: dict[str, Any]) -> None:
    """Draw Fig. 11: a row per library, a column per index, density histograms and both fits.

    Parameters
    ----------
    path_png : path-like
        Destination PNG, written atomically.
    stats : dict
        Output of :func:`library_stats`.
    """
    rows = stats["libraries"]
    fig = Figure(figsize=(12.0, 3.3 * len(rows)), dpi=110, layout="constrained")
    axes = fig.subplots(len(rows), len(FIG11_INDEXES), squeeze=False)
    for r, entry in enumerate(rows):
        for c, name in enumerate(FIG11_INDEXES):
            _panel(axes[r, c], entry["indexes"][name], name)
            letter = "abcdefghijklmnopqrstuvwxyz"[(r * len(FIG11_INDEXES) + c) % 26]
            axes[r, c].set_title(f"({letter}) U_{entry['material']} ({entry['library_name']}): {name}", fontsize=10)
    with atomic_path(path_png) as tmp:
        fig.savefig(tmp, format="png")


def _panel(ax, s: dict[str, Any], name: str) -> None:
    edges = np.asarray(s["histogram"]["edges"])
    density = np.asarray(s["histogram"]["density"])
    ax.bar(edges[:-1], density, width=np.diff(edges), align="edge", color="0.78", edgecolor="0.45",
           linewidth=0.5, label=f"data (n = {s['n']})")
    pad = 0.1 * (edges[-1] - edges[0])
    x = np.linspace(edges[0] - pad, edges[-1] + pad, 400)
    n, cy = s["normal"], s["cauchy"]
    if n is not None:
        ax.plot(x, st.norm.pdf(x, n["mean"], n["sd"]), color="tab:blue",
                label=rf"Normal $\mu$={n['mean']:.4g}, $\sigma$={n['sd']:.3g}")
    if cy is not None:
        x = np.sort(np.append(x, cy["location"]))  # a sharp peak is drawn to its top
        ax.plot(x, st.cauchy.pdf(x, cy["location"], cy["scale"]), color="tab:red", linestyle="--",
                label=rf"Lorentz $x_0$={cy['location']:.4g}, $\gamma$={cy['scale']:.3g}")
    elif n is not None:
        ax.plot([], [], " ", label="Lorentz: no MLE (half the values equal)")
    ax.set_xlabel(name)
    ax.set_ylabel("Probability density")
    ax.legend(fontsize=7.5, loc="best")


def stats_figure(
    lib_paths: Sequence[str | os.PathLike],
    out_png: str | os.PathLike,
    out_json: str | os.PathLike,
    bins: int | str = "auto",
) -> dict[str, Any]:
    """Read libraries, compute their Fig. 11 statistics, write the JSON and the figure.

    Parameters
    ----------
    lib_paths : sequence of path-like
        Library files (one to three).
    out_png : path-like
        Fig. 11 picture.
    out_json : path-like
        Statistics (module docstring).
    bins : int or str
        Histogram bins of each density (a count, or a numpy rule such as ``"auto"``).

    Returns
    -------
    dict
        The statistics written.
    """
    if not lib_paths:
        raise ValueError("stats_figure needs at least one library file")
    stats = library_stats([read_library(p) for p in lib_paths], bins=bins)
    write_stats(out_json, stats)
    plot_fig11(out_png, stats)
    return stats
