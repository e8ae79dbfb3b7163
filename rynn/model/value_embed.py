"""Value meaning for state and action tokens: Fourier features of the value each bin stands for.

The 256 bins of a state or action dimension are 256 unrelated ids to the token embedding, so the policy learns
each value separately and cannot interpolate between the values its demos visited. With `value_embed.enabled`, a
bin token's input embedding also holds a learned projection of [v, sin(k pi v), cos(k pi v)] (k = 1..F) of its
bin centre v in [-1, 1], one projection for state bins and one for action bins. Tokens tell dimensions apart by
their position, as before.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from rynn.model.config import ValueEmbedConfig


def value_features(local: torch.Tensor, n_bins: int, frequencies: int) -> torch.Tensor:
    """Features (..., 1 + 2F) of local bin ids (...): the bin centre v in [-1, 1] and its sines and cosines."""
    v = -1.0 + (local.float() + 0.5) * (2.0 / n_bins)  # (...,) the centre, as StateActionTokenizer decodes it
    k = torch.arange(1, frequencies + 1, device=local.device, dtype=torch.float32) * math.pi  # (F,)
    angles = v[..., None] * k  # (..., F)
    return torch.cat([v[..., None], angles.sin(), angles.cos()], dim=-1)  # (..., 1 + 2F)


class ValueEmbedding(nn.Module):
    """Adds a projection of the bin value's features to the embeddings of state and action tokens."""

    def __init__(self, cfg: ValueEmbedConfig, d_model: int, init_std: float = 0.02) -> None:
        """init_std: the std of the backbone's token embeddings; each value term starts at that scale."""
        super().__init__()
        cfg.check_filled()
        self.cfg = cfg
        n_features = 1 + 2 * cfg.frequencies
        self.proj = nn.ModuleDict({kind: nn.Linear(n_features, d_model, bias=False) for kind in ("state", "action")})
        for layer in self.proj.values():  # features have about unit scale: the term starts at the embeddings' scale
            nn.init.normal_(layer.weight, std=init_std / n_features ** 0.5)

    def forward(self, ids: torch.Tensor, embeds: torch.Tensor) -> torch.Tensor:
        """ids (B, T), token embeddings (B, T, D) -> embeddings with the value terms of bin tokens added."""
        out = embeds
        for kind, (start, stop) in (("state", self.cfg.state_range), ("action", self.cfg.action_range)):
            inside = (ids >= start) & (ids < stop)  # (B, T)
            local = (ids - start).clamp(0, stop - start - 1)  # (B, T)
            term = self.proj[kind](value_features(local, stop - start, self.cfg.frequencies)).to(embeds.dtype)
            out = out + term * inside[..., None].to(embeds.dtype)  # (B, T, D)
        return out
