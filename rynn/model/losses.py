"""Loss terms of the unified objective and the checks a batch must pass before it reaches them."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from rynn.constants import ACTION_MASK, ACTIONS, BATCH_KEYS, INPUT_IDS, LABELS, SEGMENT_IDS


class BadBatchError(ValueError):
    """A collated batch breaks the contract in docs/CONTRACTS.md (missing key, wrong shape, NaN, bad id)."""


def masked_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of `values` where `mask` is True; 0 (still attached to the graph) where nothing is selected."""
    mask = mask.to(values.dtype)
    return (values * mask).sum() / mask.sum().clamp(min=1.0)


def token_losses(logits: torch.Tensor, targets: torch.Tensor, is_action: torch.Tensor) -> dict[str, torch.Tensor]:
    """Cross-entropy split into action tokens (VLA samples) and image tokens (world-model samples).

    logits (N, V) at the N labelled positions, targets (N,), is_action (N,) bool: the position belongs to a VLA
    sample. Also returns the z-loss term mean(logsumexp^2) and the action-token accuracy.
    """
    logits = logits.float()
    ce = F.cross_entropy(logits, targets, reduction="none")  # (N,)
    hit = (logits.argmax(dim=-1) == targets).float()  # (N,)
    return {
        "action_ce": masked_mean(ce, is_action),
        "image_ce": masked_mean(ce, ~is_action),
        "z": torch.logsumexp(logits, dim=-1).pow(2).mean() if logits.numel() else logits.sum(),
        "action_acc": masked_mean(hit, is_action).detach(),
    }


def l1_loss(pred: torch.Tensor, target: torch.Tensor, step_mask: torch.Tensor) -> torch.Tensor:
    """Mean absolute error over the real chunk steps: pred, target (B, K, A), step_mask (B, K) bool."""
    per_step = (pred.float() - target.float()).abs().mean(dim=-1)  # (B, K)
    return masked_mean(per_step, step_mask)


def check_batch(batch: dict[str, torch.Tensor], vocab_size: int, chunk_size: int, action_dim: int) -> None:
    """Raise BadBatchError naming the first way `batch` breaks the collated-batch contract."""
    missing = [k for k in BATCH_KEYS if k not in batch]
    if missing:
        raise BadBatchError(f"batch is missing key(s) {missing}; has {sorted(batch)}")
    ids = batch[INPUT_IDS]
    b, t = ids.shape
    for key in (LABELS, SEGMENT_IDS):
        if tuple(batch[key].shape) != (b, t):
            raise BadBatchError(f"batch[{key!r}] has shape {tuple(batch[key].shape)}, expected {(b, t)}")
    if tuple(batch[ACTIONS].shape) != (b, chunk_size, action_dim):
        raise BadBatchError(
            f"batch[{ACTIONS!r}] has shape {tuple(batch[ACTIONS].shape)}, expected {(b, chunk_size, action_dim)} "
            "(batch, chunk_size K, action_dim)"
        )
    if tuple(batch[ACTION_MASK].shape) != (b, chunk_size):
        shape = tuple(batch[ACTION_MASK].shape)
        raise BadBatchError(f"batch[{ACTION_MASK!r}] has shape {shape}, expected {(b, chunk_size)}")
    lo, hi = int(ids.min()), int(ids.max())
    if lo < 0 or hi >= vocab_size:
        raise BadBatchError(f"input_ids must lie in [0, {vocab_size}) (the model's vocabulary), got [{lo}, {hi}]")
    if not torch.isfinite(batch[ACTIONS]).all():
        bad = (~torch.isfinite(batch[ACTIONS])).nonzero()[0].tolist()
        raise BadBatchError(f"batch[{ACTIONS!r}] holds NaN/inf, first at (sample, step, dim) = {tuple(bad)}")
