"""The action-attention mask, built vectorised from per-token segment ids (see DESIGN.md).

Rules: causal; a token of action step j (segment SEG_ACTION + j) never attends to tokens of action steps < j;
padding is never attended, and a pad query attends only to itself so its softmax row stays finite.
With `action_attention=False` (the ablation of RynnVLA-002's mask) the action rule is dropped: plain causal + pads.
"""

from __future__ import annotations

import torch

from rynn.constants import SEG_ACTION, SEG_PAD


def build_allowed(segment_ids: torch.Tensor, action_attention: bool = True) -> torch.Tensor:
    """Bool (B, T, T): allowed[b, q, k] says whether query q may attend key k."""
    if segment_ids.ndim != 2:
        raise ValueError(f"expected segment_ids of shape (B, T), got {tuple(segment_ids.shape)}")
    t = segment_ids.shape[1]
    seg_q = segment_ids[:, :, None]  # (B, T, 1)
    seg_k = segment_ids[:, None, :]  # (B, 1, T)
    causal = torch.ones(t, t, dtype=torch.bool, device=segment_ids.device).tril()  # (T, T)
    allowed = causal & (seg_k != SEG_PAD)  # (B, T, T)
    if action_attention:
        earlier_step = (seg_k >= SEG_ACTION) & (seg_k < seg_q)  # (B, T, T); seg_q > seg_k >= SEG_ACTION: later step
        allowed = allowed & ~earlier_step
    eye = torch.eye(t, dtype=torch.bool, device=segment_ids.device)  # (T, T)
    return torch.where(seg_q == SEG_PAD, eye, allowed)  # (B, T, T)


def build_attention_mask(segment_ids: torch.Tensor, dtype: torch.dtype = torch.float32,
                         action_attention: bool = True) -> torch.Tensor:
    """Float additive mask (B, 1, T, T): 0 where allowed, the dtype's minimum where blocked."""
    allowed = build_allowed(segment_ids, action_attention)
    mask = torch.zeros(allowed.shape, dtype=dtype, device=segment_ids.device)
    mask.masked_fill_(~allowed, torch.finfo(dtype).min)
    return mask[:, None]  # (B, 1, T, T)
