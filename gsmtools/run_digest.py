"""Which settings a DEM run of one sample depends on, as a digest.

A bench (``bench/trade.py``, ``bench/reference.py``) names each run by this digest, and the study
report finds the bench's runs of exactly its own settings by it: equal digests mean the same
seed, sample, materials and recognition, shape, clump, DEM and analysis settings.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any


def canonical_sha256(obj: Any) -> str:
    """SHA-256 (hex) of ``obj`` as canonical JSON: keys sorted, a value JSON lacks written as its str."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def run_digest(cfg: Mapping[str, Any], sample: str) -> str:
    """SHA-256 of what a run of ``sample`` depends on: the root seed, the sample, its materials, and
    the recognition, shape, clump, DEM and analysis settings, the sand's clump settings only for
    a sample with sand. A run stays valid when a setting it never used changes (the sand's clumps
    for SC0B), and is to be run again when one it used does."""
    spec = cfg["samples"][sample]
    sand = spec["sand_content_percent"] > 0
    used = {spec["coarse"]} | ({m for m, v in cfg["materials"].items() if v["class"] == "sand"} if sand else set())
    clumps = {k: v for k, v in cfg["clumps"].items() if sand or not (k.endswith("_sand") or k == "sand_as_discs")}
    relevant = {"seed": cfg["study"]["seed"], "sample": spec, "materials": {m: cfg["materials"][m] for m in used},
                "clumps": clumps, **{k: cfg[k] for k in ("contours", "recognition", "shapes", "library", "dem",
                                                        "analysis")}}
    return canonical_sha256(relevant)
