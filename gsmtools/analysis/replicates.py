"""Replicates of a sample: independent packings of the same sample, their mean and 95 % confidence interval.

A study with ``study.replicates: N`` runs every sample N times from independent packings
(:func:`gsmtools.config.replicate_runs`); each run has its own analysis file. Here they are
grouped by sample, and every summary quantity and every curve gets the mean over the
replicates and the half width of its 95 % confidence interval, Student's t with N - 1
degrees of freedom: t_{0.975, N-1} s / sqrt(N), s the sample standard deviation. With one
replicate the interval is undefined (NaN): a single packing says nothing about the scatter.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from gsmtools.analysis.series import SampleSeries

CONFIDENCE = 0.95


def t_interval(values: Sequence[float]) -> tuple[float, float]:
    """Mean and half width of the :data:`CONFIDENCE` interval (Student t) of ``values``, NaN values left out.

    Returns (NaN, NaN) without a finite value and (mean, NaN) with one.
    """
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan")
    if v.size == 1:
        return float(v[0]), float("nan")
    t = stats.t.ppf(0.5 + CONFIDENCE / 2, v.size - 1)
    return float(v.mean()), float(t * v.std(ddof=1) / np.sqrt(v.size))


@dataclass(frozen=True, eq=False)
class SampleReplicates:
    """The runs of one sample.

    Attributes
    ----------
    sample, coarse : str
        Sample name and coarse material.
    sand_content_percent : float
    runs : list of SampleSeries
        Its analysed runs, by replicate number.
    """

    sample: str
    coarse: str
    sand_content_percent: float
    runs: list[SampleSeries]

    @property
    def n(self) -> int:
        """Number of replicates."""
        return len(self.runs)

    @property
    def first(self) -> SampleSeries:
        """Replicate 1 (the run whose figures the report shows)."""
        return self.runs[0]

    def summary(self, key: str) -> tuple[float, float]:
        """Mean and confidence half width of summary quantity ``key`` over the replicates."""
        return t_interval([run.summary.get(key, float("nan")) for run in self.runs])

    def curve(self, key: str, source: str = "frames") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A series against axial strain: strain of replicate 1, the mean and the confidence half width.

        Every replicate is interpolated onto replicate 1's axial strains (the frames of all runs
        lie at the same nominal strains; the wall histories differ by a servo interval or so).
        ``source`` is ``"frames"`` or ``"history"``.
        """
        x = np.asarray(getattr(self.first, source)["axial_strain"], dtype=np.float64)
        rows = []
        for run in self.runs:
            data = getattr(run, source)
            rows.append(np.interp(x, data["axial_strain"], data[key], left=np.nan, right=np.nan))
        rows = np.array(rows)
        if self.n == 1:
            return x, rows[0], np.full(len(x), np.nan)
        mean = np.nanmean(rows, axis=0)
        t = stats.t.ppf(0.5 + CONFIDENCE / 2, self.n - 1)
        half = t * np.nanstd(rows, axis=0, ddof=1) / np.sqrt(self.n)
        return x, mean, half

    def quasi_static_count(self) -> int:
        """How many replicates passed the quasi-static criteria (:mod:`gsmtools.analysis.quasistatic`)."""
        return sum(run.summary.get("qs_quasi_static", 0.0) == 1.0 for run in self.runs)


def group_replicates(series: Sequence[SampleSeries]) -> list[SampleReplicates]:
    """The analysed runs grouped by sample, sorted by coarse material, sand content and name.

    Raises
    ------
    ValueError
        When one replicate number appears twice for a sample, or the runs of a sample disagree
        on its material or sand content (files of two studies mixed).
    """
    groups: dict[str, list[SampleSeries]] = {}
    for s in series:
        groups.setdefault(s.sample, []).append(s)
    out = []
    for name, runs in groups.items():
        runs = sorted(runs, key=lambda r: r.replicate)
        numbers = [r.replicate for r in runs]
        if len(set(numbers)) != len(numbers):
            raise ValueError(f"sample {name}: replicate numbers {numbers} repeat (analysis files of two studies?)")
        if len({(r.coarse, r.sand_content_percent) for r in runs}) != 1:
            raise ValueError(f"sample {name}: its replicates differ in coarse material or sand content")
        out.append(SampleReplicates(name, runs[0].coarse, runs[0].sand_content_percent, runs))
    return sorted(out, key=lambda g: (g.coarse, g.sand_content_percent, g.sample))
