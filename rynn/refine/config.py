"""RefinerConfig: the validated, serialisable description of a GeoRefiner (saved as config.json beside its weights).

Every action quantity (the bound `bound`, the loss weights per dimension) is per action dimension, in the base
policy's native action units: for the rynn suite, [dx, dy, dz, drx, dry, drz, gripper] in [-1, 1]
(rynn.constants.ACTION_DIM).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rynn.config import ConfigError, from_dict, to_dict
from rynn.constants import ACTION_DIM, STATE_DIM, VIEWS

CHUNK_ANCHORS = ("start", "end")
# Default bound s: a translation/rotation correction of at most 0.5 action units per step (2.5 cm, 0.25 rad in the
# suite) and a gripper correction of 2, enough to flip an open command (-1) to closed (+1) and back.
DEFAULT_BOUND = (0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 2.0)


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


@dataclass
class RefinerConfig:
    """Sizes and loss weights of a GeoRefiner.

    chunk_size (K): steps refined together. chunk_anchor: which step of the chunk the observation belongs to:
    `start` for bases that predict a chunk from one observation (RynnPolicy.predict_action_chunk), `end` for
    step-wise bases (the experts), whose chunk is the window of their last K actions (rynn.refine.policy).
    bound (s): the largest correction per dimension; |A_refined - A_nominal| <= s holds by construction.
    state_window: each step of the nominal window also carries the state the base acted from, as its difference
        from the current state (chunk_anchor 'end' only): how far the arm moved since each nominal action.
    gate_init_bias: the gate MLP's last bias (gamma = sigmoid of it at init, about 0.12 at -2); an untrained
        refiner is the identity through its zeroed residual head, not through a closed gate.
    """

    benchmark: str = "rynn"  # which fixed converters the adapter uses (rynn.refine.adapter.CONVERTERS)
    chunk_size: int = 8
    chunk_anchor: str = "end"
    action_dim: int = ACTION_DIM
    state_dim: int = STATE_DIM
    views: tuple[str, ...] = VIEWS
    image_size: int = 64  # the view adapter's output side (px)
    patch: int = 8  # image side / patch = patch tokens per side
    hidden: int = 64
    heads: int = 4
    text_len: int = 128  # bytes of the instruction kept
    text_layers: int = 1
    geometry_layers: int = 1
    region_queries: int = 4
    region_layers: int = 1
    temporal_layers: int = 1
    refiner_layers: int = 2
    dropout: float = 0.0
    bound: tuple[float, ...] = DEFAULT_BOUND
    gate_init_bias: float = -2.0
    use_gate: bool = True  # False: the ablation without the gate (gamma = 1)
    use_regions: bool = True  # False: the ablation without region tokens (C = G)
    state_window: bool = False  # True: the window's states join the action encoder (see the class docstring)
    lambda_gate: float = 0.01
    lambda_smooth: float = 0.1
    dim_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 1.0)
    # smooth-L1's beta in the action loss: errors below it are penalised quadratically (0.5 x^2 / beta), above it
    # linearly; at 1.0 every action error of the suite (|x| <= 2) is nearly in the quadratic zone
    action_beta: float = 1.0
    depth_max: float = 3.0  # metres; depth targets are divided by it

    def __post_init__(self) -> None:
        for name in ("chunk_size", "action_dim", "state_dim", "image_size", "patch", "hidden", "heads", "text_len",
                     "text_layers", "geometry_layers", "region_queries", "region_layers", "temporal_layers",
                     "refiner_layers"):
            _check(getattr(self, name) > 0, f"refiner {name} must be > 0, got {getattr(self, name)}")
        _check(self.chunk_anchor in CHUNK_ANCHORS,
               f"refiner chunk_anchor must be one of {CHUNK_ANCHORS}, got {self.chunk_anchor!r}")
        _check(not self.state_window or self.chunk_anchor == "end",
               "refiner state_window needs chunk_anchor 'end' (a window of past steps, each with its state), got "
               f"{self.chunk_anchor!r}")
        self.views = tuple(self.views)
        _check(len(self.views) > 0 and len(set(self.views)) == len(self.views),
               f"refiner views must be distinct and at least one, got {list(self.views)}")
        _check(self.image_size % self.patch == 0,
               f"refiner image_size ({self.image_size}) must be divisible by patch ({self.patch})")
        _check(self.patch in (4, 8, 16), f"refiner patch must be 4, 8 or 16 (the CNN halves 2-4 times), got {self.patch}")
        _check(self.hidden % self.heads == 0,
               f"refiner hidden ({self.hidden}) must be divisible by heads ({self.heads})")
        _check(0.0 <= self.dropout < 1.0, f"refiner dropout must be in [0, 1), got {self.dropout}")
        self.bound, self.dim_weights = tuple(float(b) for b in self.bound), tuple(float(w) for w in self.dim_weights)
        for name in ("bound", "dim_weights"):
            values = getattr(self, name)
            _check(len(values) == self.action_dim,
                   f"refiner {name} must have action_dim={self.action_dim} values, got {len(values)}: {list(values)}")
        bad = [b for b in self.bound if not (math.isfinite(b) and b > 0)]
        _check(not bad, f"refiner bound (s) must be finite and > 0 in every dimension, got {list(self.bound)}")
        bad = [w for w in self.dim_weights if not (math.isfinite(w) and w >= 0)]
        _check(not bad and sum(self.dim_weights) > 0,
               f"refiner dim_weights must be finite, >= 0 and not all 0, got {list(self.dim_weights)}")
        for name in ("lambda_gate", "lambda_smooth"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value >= 0, f"refiner {name} must be finite and >= 0, got {value}")
        _check(math.isfinite(self.gate_init_bias), f"refiner gate_init_bias must be finite, got {self.gate_init_bias}")
        _check(self.depth_max > 0, f"refiner depth_max must be > 0, got {self.depth_max}")
        _check(math.isfinite(self.action_beta) and self.action_beta > 0,
               f"refiner action_beta must be finite and > 0, got {self.action_beta}")

    @property
    def grid(self) -> int:
        """Patch tokens per side of one view."""
        return self.image_size // self.patch

    def to_dict(self) -> dict[str, Any]:
        return to_dict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RefinerConfig:
        return from_dict(cls, data)

    @classmethod
    def from_json(cls, path: str | Path) -> RefinerConfig:
        return from_dict(cls, json.loads(Path(path).read_text()))
