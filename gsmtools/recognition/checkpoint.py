"""Weights files of the recognition networks: plain state dicts, loaded with ``weights_only=True``.

A weights file is a ``torch.save`` of a dict of plain types only::

    {"kind": "detector" | "unet", "arch": {field: value}, "state_dict": {name: float16 tensor},
     "history": {metric: [value per epoch]}, ...}

Floating-point tensors are stored as float16 (halving the shipped files; the round-off,
1e-3 relative, changes no detection or mask measurably) and come back as float32.
Nothing is ever downloaded: the files are written by the training rules
(:mod:`gsmtools.recognition.training`) or shipped in ``gsmtools/recognition/weights/``.

A *training state* file (:func:`save_training_state`, :func:`load_training_state`) holds a
training stopped midway, in full precision: model, optimiser, schedule and weight-average
states, the random generators' states and the history so far, under the fingerprint of
what is being trained. A training started again with the same fingerprint resumes from it
and ends with the same weights as a run never stopped; one of another fingerprint (other
data, recipe, architecture or seed) starts afresh.
"""

from __future__ import annotations

import logging
import os
from dataclasses import asdict
from typing import Any

import numpy as np
import torch

from gsmtools.io.atomic import atomic_path

log = logging.getLogger("gsmtools")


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


def save_training_state(path: str | os.PathLike, fingerprint: str, state: dict[str, Any]) -> None:
    """Save a training's state (plain types and tensors, full precision) atomically; numpy
    scalars (a learning rate from a schedule's lambda) are stored as Python numbers."""
    with atomic_path(path) as tmp:
        torch.save(_plain_numbers({"kind": "training state", "fingerprint": fingerprint, **state}), tmp)


def _plain_numbers(value: Any) -> Any:
    """``value`` with every numpy scalar inside dicts, lists and tuples made a Python number."""
    if isinstance(value, dict):
        return {k: _plain_numbers(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_plain_numbers(v) for v in value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def load_training_state(path: str | os.PathLike, fingerprint: str) -> dict[str, Any] | None:
    """The state saved at ``path`` for ``fingerprint``; None when there is none, it is of
    another training, or it cannot be read (the training then starts afresh)."""
    if not os.path.exists(path):
        return None
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # a truncated or foreign file: start afresh, saying so
        log.warning("ignoring the unreadable training state %s (%s); training starts afresh", os.fspath(path), exc)
        return None
    if not isinstance(state, dict) or state.get("kind") != "training state":
        log.warning("ignoring %s: not a training state; training starts afresh", os.fspath(path))
        return None
    if state.get("fingerprint") != fingerprint:
        log.info("the training state %s is of another training (data, recipe, architecture or seed); "
                 "training starts afresh", os.fspath(path))
        return None
    return state
