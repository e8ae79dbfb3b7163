"""The continuous action head: regresses a K-step chunk of normalised actions from the prompt's hidden states.

K x A learnable queries (one per chunk step and action dimension) join the projected last-layer hidden states of
the prompt in a small bidirectional transformer; the A query outputs of each step are concatenated and an MLP maps
them to that step's A action values (as in RynnVLA-002's action transformer).

With `binned_dims`, the MLP's hidden layer also feeds a classifier over `n_bins` uniform bins of [-1, 1] for each
of those dimensions: they train by cross-entropy and come out as the argmax bin's centre, as the discrete head's
bins do; the other dimensions regress as before (`loss`).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from rynn.model.config import ContinuousHeadConfig
from rynn.model.losses import l1_loss, masked_mean


def sinusoidal_positions(n: int, dim: int, device: torch.device, dtype: torch.dtype) -> torch.Tensor:
    """Fixed sine/cosine encodings (n, dim) of positions 0..n-1, so the head can tell prompt tokens apart."""
    pos = torch.arange(n, device=device, dtype=torch.float32)[:, None]  # (n, 1)
    freq = torch.exp(torch.arange(0, dim, 2, device=device, dtype=torch.float32) * (-math.log(10000.0) / dim))
    angles = pos * freq  # (n, dim / 2)
    return torch.cat([angles.sin(), angles.cos()], dim=-1)[:, :dim].to(dtype)  # (n, dim)


class ContinuousActionHead(nn.Module):
    """Prompt hidden states (B, P, D_backbone) + key-padding mask (B, P) -> actions (B, K, A)."""

    def __init__(self, cfg: ContinuousHeadConfig, backbone_dim: int, chunk_size: int, action_dim: int) -> None:
        super().__init__()
        d = cfg.hidden_size
        self.chunk_size, self.action_dim = chunk_size, action_dim
        self.binned, self.n_bins, self.bin_weight = tuple(cfg.binned_dims), cfg.n_bins, cfg.bin_weight
        if any(dim >= action_dim for dim in self.binned):
            raise ValueError(f"head.binned_dims {self.binned} must be action dimensions in [0, {action_dim})")
        self.regressed = tuple(dim for dim in range(action_dim) if dim not in self.binned)
        self.proj = nn.Linear(backbone_dim, d)
        self.queries = nn.Parameter(torch.randn(chunk_size * action_dim, d) * 0.02)  # (K*A, d)
        layer = nn.TransformerEncoderLayer(
            d_model=d,
            nhead=cfg.num_heads,
            dim_feedforward=d * cfg.mlp_ratio,
            dropout=cfg.dropout,
            activation="gelu",
            batch_first=True,
            norm_first=True,
        )
        self.encoder = nn.TransformerEncoder(layer, cfg.num_layers, norm=nn.LayerNorm(d), enable_nested_tensor=False)
        self.mlp = nn.Sequential(
            nn.LayerNorm(action_dim * d),
            nn.Linear(action_dim * d, d),
            nn.GELU(),
            nn.Linear(d, action_dim),
        )
        # (a separate layer, so a regression head's weights load into a binned one: rynn-refit-head --binned-dims)
        self.bin_logits = nn.Linear(d, len(self.binned) * self.n_bins) if self.binned else None

    def forward(self, prompt_hidden: torch.Tensor, prompt_mask: torch.Tensor) -> torch.Tensor:
        """prompt_hidden (B, P, D), prompt_mask (B, P) bool True on real prompt tokens -> actions (B, K, A)."""
        values, logits = self.values_and_logits(prompt_hidden, prompt_mask)
        if logits is None:
            return values
        centres = -1.0 + (logits.argmax(dim=-1).to(values.dtype) + 0.5) * (2.0 / self.n_bins)  # (B, K, n)
        index = torch.tensor(self.binned, device=values.device)
        return values.index_copy(-1, index, centres)  # (B, K, A)

    def loss(self, prompt_hidden: torch.Tensor, prompt_mask: torch.Tensor, target: torch.Tensor,
             step_mask: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The head's loss over the real chunk steps (step_mask (B, K)) against normalised targets (B, K, A): the L1
        of the regressed dimensions, plus bin_weight x the cross-entropy of the binned ones; and its terms."""
        values, logits = self.values_and_logits(prompt_hidden, prompt_mask)
        rows = list(self.regressed)
        terms = {"action_l1": l1_loss(values[..., rows], target[..., rows], step_mask)}
        if logits is None:
            return terms["action_l1"], terms
        binned = target[..., list(self.binned)].float()  # (B, K, n) in [-1, 1]
        bins = ((binned.clamp(-1, 1) + 1.0) / (2.0 / self.n_bins)).floor().clamp(0, self.n_bins - 1).long()
        ce = F.cross_entropy(logits.flatten(0, 2).float(), bins.flatten(), reduction="none").view(bins.shape)
        terms["action_bin_ce"] = masked_mean(ce.mean(dim=-1), step_mask)
        return terms["action_l1"] + self.bin_weight * terms["action_bin_ce"], terms

    def values_and_logits(self, prompt_hidden: torch.Tensor,
                          prompt_mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Regressed actions (B, K, A) and, with binned dimensions, their bin logits (B, K, n, n_bins)."""
        b, p, _ = prompt_hidden.shape
        q = self.queries.shape[0]
        x = self.proj(prompt_hidden.to(self.proj.weight.dtype))  # (B, P, d)
        x = x + sinusoidal_positions(p, x.shape[-1], x.device, x.dtype)  # (B, P, d)
        x = torch.cat([x, self.queries.unsqueeze(0).expand(b, -1, -1)], dim=1)  # (B, P + K*A, d)
        keep = torch.cat([prompt_mask, prompt_mask.new_ones(b, q)], dim=1)  # (B, P + K*A)
        x = self.encoder(x, src_key_padding_mask=~keep)  # (B, P + K*A, d)
        out = x[:, p:].reshape(b, self.chunk_size, -1)  # (B, K, A*d)
        h = self.mlp[:-1](out)  # (B, K, d)
        values = self.mlp[-1](h)  # (B, K, A)
        if self.bin_logits is None:
            return values, None
        return values, self.bin_logits(h).view(b, self.chunk_size, len(self.binned), self.n_bins)
