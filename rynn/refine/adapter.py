"""The benchmark adapter (seed Method, "Benchmark Adapter"): fixed converters into the canonical end-effector space,
the MLP calibrations giving F^a and F^s, and the view adapter. Only the calibrations have parameters, and they
are the only ones stage 3 trains (`BenchmarkAdapter.parameters()`, prefixed `adapter.` in the refiner).

Canonical action (Eq. 1): [dx, dy, dz, drx, dry, drz, g] in the robot-base frame. The rynn suite's native
action already is exactly that (rynn.sim.env.RynnEnv: a world-frame eef translation and axis-angle rotation,
the robot base being fixed at the world origin, and a gripper command), already normalised to [-1, 1], so its
action converter is the identity. Its state [eef position (m), eef axis-angle (rad), two finger positions (m)] is
already eef-centric, and its converter only rescales each entry from the env's state bounds to [-1, 1]. Another
benchmark adds its own AffineConverter pair to CONVERTERS (a frame change would be a rotation, not an affine
diagonal; none is needed yet).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from rynn.refine.config import RefinerConfig

PIXEL_MEAN, PIXEL_STD = 0.5, 0.25  # fixed normalisation of [0, 1] pixels (no pretrained encoder to match)


@dataclass(frozen=True)
class AffineConverter:
    """canonical = (native - offset) * scale per dimension; `to_native` is its exact inverse."""

    offset: tuple[float, ...]
    scale: tuple[float, ...]

    def to_canonical(self, x: torch.Tensor) -> torch.Tensor:
        offset, scale = x.new_tensor(self.offset), x.new_tensor(self.scale)
        return (x - offset) * scale

    def to_native(self, c: torch.Tensor) -> torch.Tensor:
        offset, scale = c.new_tensor(self.offset), c.new_tensor(self.scale)
        return c / scale + offset


def _rynn_converters(config: RefinerConfig) -> tuple[AffineConverter, AffineConverter]:
    from rynn.sim.env import STATE_HIGH, STATE_LOW

    mid, half = (STATE_HIGH + STATE_LOW) / 2.0, (STATE_HIGH - STATE_LOW) / 2.0
    dim = config.state_dim
    if dim != len(mid):
        raise ValueError(f"the rynn state converter expects state_dim {len(mid)}, got {dim}")
    action = AffineConverter((0.0,) * config.action_dim, (1.0,) * config.action_dim)
    state = AffineConverter(tuple(float(v) for v in mid), tuple(float(1.0 / v) for v in half))
    return action, state


CONVERTERS = {"rynn": _rynn_converters}
WINDOW_DELTA_CLIP = 8.0  # state differences beyond this many steps' worth are clipped (an axis-angle wrap)


def _rynn_step_scale(config: RefinerConfig) -> tuple[float, ...]:
    """What one step of the rynn suite moves each state entry at most: POS_SCALE m, ROT_SCALE rad, and the fingers'
    half range (m): the state window's differences are read in these units."""
    from rynn.sim.env import POS_SCALE, ROT_SCALE, STATE_HIGH, STATE_LOW

    if config.state_dim != len(STATE_HIGH):
        raise ValueError(f"the rynn state window expects state_dim {len(STATE_HIGH)}, got {config.state_dim}")
    fingers = float((STATE_HIGH[6] - STATE_LOW[6]) / 2.0)
    return (POS_SCALE,) * 3 + (ROT_SCALE,) * 3 + (fingers, fingers)


STEP_SCALES = {"rynn": _rynn_step_scale}


def converters(config: RefinerConfig) -> tuple[AffineConverter, AffineConverter]:
    """(action converter, state converter) of `config.benchmark`."""
    if config.benchmark not in CONVERTERS:
        raise ValueError(f"unknown refiner benchmark {config.benchmark!r}; expected one of {sorted(CONVERTERS)}")
    return CONVERTERS[config.benchmark](config)


def mlp(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    """Linear - GELU - Linear."""
    return nn.Sequential(nn.Linear(d_in, d_hidden), nn.GELU(), nn.Linear(d_hidden, d_out))


def view_adapter(images: dict[str, Any], config: RefinerConfig, device: torch.device) -> torch.Tensor:
    """Select `config.views`, resize to image_size and normalise: uint8 (B, H, W, 3) each -> float (B, V, 3, S, S)."""
    out = []
    for view in config.views:
        if view not in images:
            raise KeyError(f"the refiner needs view {view!r}; got views {sorted(images)}")
        x = torch.as_tensor(np.asarray(images[view]), device=device)
        if x.ndim != 4 or x.shape[-1] != 3:
            raise ValueError(f"expected view {view!r} as (B, H, W, 3) images, got shape {tuple(x.shape)}")
        x = x.permute(0, 3, 1, 2).float() / 255.0  # (B, 3, H, W)
        if x.shape[-1] != config.image_size or x.shape[-2] != config.image_size:
            x = F.interpolate(x, size=(config.image_size, config.image_size), mode="bilinear", antialias=True,
                              align_corners=False)
        out.append((x - PIXEL_MEAN) / PIXEL_STD)
    return torch.stack(out, dim=1)  # (B, V, 3, S, S)


class BenchmarkAdapter(nn.Module):
    """The fixed converters plus the learned calibrations F^a = MLP_a(canonical action), F^s = MLP_s(canonical
    state)."""

    def __init__(self, config: RefinerConfig) -> None:
        super().__init__()
        self.config = config
        self.action_converter, self.state_converter = converters(config)
        d = config.hidden
        self.action_calibration = mlp(config.action_dim, d, d)
        self.state_calibration = mlp(config.state_dim, d, d)
        if config.state_window:
            step = torch.tensor(STEP_SCALES[config.benchmark](config), dtype=torch.float32)
            self.register_buffer("step_scale", step, persistent=False)

    def canonical_action(self, actions: torch.Tensor) -> torch.Tensor:
        """Native actions (..., A) -> canonical (..., A)."""
        return self.action_converter.to_canonical(actions)

    def native_action(self, actions: torch.Tensor) -> torch.Tensor:
        """Canonical actions (..., A) -> native (..., A), for execution."""
        return self.action_converter.to_native(actions)

    def window_delta(self, window_states: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """The window's native states (B, K, S) as differences from the current state (B, S), in steps' worth of
        each entry's largest per-step change (clipped to +-WINDOW_DELTA_CLIP)."""
        if window_states.ndim != 3 or window_states.shape[-1] != self.config.state_dim:
            raise ValueError(f"expected window states (B, K, {self.config.state_dim}), got shape "
                             f"{tuple(window_states.shape)}")
        delta = (window_states - state[:, None]) / self.step_scale
        return delta.clamp(-WINDOW_DELTA_CLIP, WINDOW_DELTA_CLIP)

    def forward(self, actions: torch.Tensor, state: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(F^a (B, K, D), F^s (B, D)) of native actions (B, K, A) and native states (B, S)."""
        if state.shape[-1] != self.config.state_dim:
            raise ValueError(f"expected states of dim {self.config.state_dim}, got shape {tuple(state.shape)}")
        f_a = self.action_calibration(self.canonical_action(actions))  # (B, K, D)
        f_s = self.state_calibration(self.state_converter.to_canonical(state))  # (B, D)
        return f_a, f_s
