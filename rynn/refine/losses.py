"""The stage losses (seed Eqs. 5-6).

Stage 1 is smooth-L1 depth + BCE/Dice region. The seed's third term, a cosine alignment to a frozen DINOv2
teacher, is dropped: no teacher can be downloaded here, and the encoder is trained from scratch, so there are no
pretrained features to keep from degrading.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from rynn.refine.config import RefinerConfig
from rynn.refine.model import Refinement

DICE_EPS = 1.0


def depth_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Smooth-L1 between predicted and rendered depth (B, V, S, S), both in units of depth_max."""
    return F.smooth_l1_loss(pred, target)


def region_loss(logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """BCE + Dice of region heatmap logits vs per-patch coverage (B, Nq, V, g, g), over queries with a region
    (valid (B, Nq))."""
    w = valid[..., None, None, None]  # (B, Nq, 1, 1, 1)
    n = valid.sum().clamp(min=1.0)
    bce = (F.binary_cross_entropy_with_logits(logits, target, reduction="none") * w).mean(dim=(2, 3, 4)).sum() / n
    prob = torch.sigmoid(logits).flatten(2)  # (B, Nq, V*g*g)
    t = target.flatten(2)
    dice = 1 - (2 * (prob * t).sum(-1) + DICE_EPS) / (prob.sum(-1) + t.sum(-1) + DICE_EPS)  # (B, Nq)
    return bce + (dice * valid).sum() / n


def action_loss(refined: torch.Tensor, expert: torch.Tensor, config: RefinerConfig) -> torch.Tensor:
    """Dimension-weighted smooth-L1 (beta: config.action_beta) between refined and expert chunks (B, K, A)."""
    w = refined.new_tensor(config.dim_weights)
    loss = F.smooth_l1_loss(refined, expert, reduction="none", beta=config.action_beta)
    return (loss * w).sum(-1).mean() / w.sum()


def stage2_loss(out: Refinement, expert: torch.Tensor, config: RefinerConfig) -> tuple[torch.Tensor, dict]:
    """Eq. 6: action + lambda_gate * mean |gamma| + lambda_smooth * mean ||dA_t+1 - dA_t||^2; and the parts."""
    act = action_loss(out.refined, expert, config)
    gate = out.gate.abs().mean()
    smooth = (out.residual[:, 1:] - out.residual[:, :-1]).pow(2).sum(-1).mean() if out.residual.shape[1] > 1 \
        else out.residual.new_zeros(())
    total = act + config.lambda_gate * gate + config.lambda_smooth * smooth
    return total, {"action": act.item(), "gate": gate.item(), "smooth": smooth.item()}
