"""Weights files of the recognition networks: plain state dicts, loaded with ``weights_only=True``.

A weights file is a ``torch.save`` of a dict of plain types only::

    {"kind": "detector" | "unet", "arch": {field: value}, "state_dict": {name: float16 tensor},
     "history": {metric: [value per epoch]}, ...}

Floating-point tensors are stored as float16 (halving the shipped files; the round-off,
1e-3 relative, changes no detection or mask measurably) and come back as float32.
Nothing is ever downloaded: the files are written by the training rules
(:mod:`gsmtools.recognition.training`) or shipped in ``gsmtools/recognition/weights/``.
"""

from __future__ import annotations

import os
from dataclasses import asdict
from typing import Any

import torch

from gsmtools.io.atomic import atomic_path


def save_weights(path: str | os.PathLike, kind: str, arch: Any, state_dict: dict[str, torch.Tensor],
                 history: dict[str, list[float]], extra: dict[str, Any] | None = None) -> None:
    """Save a state dict (as float16) with its architecture and training history, atomically."""
    payload = {"kind": kind, "arch": asdict(arch),
               "state_dict": {k: (v.half() if v.is_floating_point() else v) for k, v in state_dict.items()},
               "history": history, **(extra or {})}
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_weights(path: str | os.PathLike, kind: str) -> dict[str, Any]:
    """Load a weights file with ``weights_only=True``; check its kind; state dict as float32."""
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as exc:  # a truncated or foreign file
        raise ValueError(f"{os.fspath(path)} is not a readable weights file ({exc}); retrain it "
                         "(recognition.retrain: true) or restore the shipped file") from None
    if not isinstance(payload, dict) or payload.get("kind") != kind:
        raise ValueError(f"{os.fspath(path)} does not hold {kind} weights")
    payload["state_dict"] = {k: (v.float() if v.is_floating_point() else v) for k, v in payload["state_dict"].items()}
    return payload


