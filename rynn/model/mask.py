"""The action-attention mask, built from per-token segment ids (see DESIGN.md).

Rules: causal; a token of action step j (segment SEG_ACTION + j) never attends to tokens of action steps < j;
padding is never attended, and a pad query attends only to itself so its softmax row stays finite.
With `action_attention=False` (the ablation of RynnVLA-002's mask) the action rule is dropped: plain causal + pads.

The mask is built in one pass over B x T x T: a copy of the cached causal pattern. The action rule only touches
the block spanned by the batch's action tokens (a chunk at the end of each VLA sample), so it is patched there;
right padding (what the collator and the policy produce) only changes the pad rows, which become the identity.
Padding elsewhere in a row takes one more full pass. Bool and float masks are built the same way, so the float
mask costs no bool intermediate (benchmarks/mask_speed.py).

With FlexAttention (`backbone.attn_implementation: flex_attention`, for GPUs) no T x T tensor exists at all: the
rule is `segment_mask_mod`, a function of (batch, head, query, key) indices that reads the (B, T) segment ids,
and `build_block_mask` turns it into a BlockMask, which stores only which 128 x 128 blocks are empty, full or
partial (B x T/128 x T/128 entries).
"""

from __future__ import annotations

from functools import lru_cache

import torch

from rynn.constants import SEG_ACTION, SEG_PAD


def _blocked(dtype: torch.dtype) -> bool | float:
    return False if dtype == torch.bool else torch.finfo(dtype).min


@lru_cache(maxsize=8)
def _causal(t: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """(T, T) lower-triangular pattern: allowed (True / 0) on and below the diagonal, blocked above. Never mutated."""
    allowed = torch.ones(t, t, dtype=torch.bool, device=device).tril()
    if dtype == torch.bool:
        return allowed
    return torch.zeros(t, t, dtype=dtype, device=device).masked_fill_(~allowed, _blocked(dtype))


@lru_cache(maxsize=8)
def _identity(t: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """(T, T) pattern of a pad query: allowed on the diagonal only. Never mutated."""
    eye = torch.eye(t, dtype=torch.bool, device=device)
    if dtype == torch.bool:
        return eye
    return torch.zeros(t, t, dtype=dtype, device=device).masked_fill_(~eye, _blocked(dtype))


def _build(segment_ids: torch.Tensor, action_attention: bool, dtype: torch.dtype) -> torch.Tensor:
    """(B, T, T) in `dtype`: True / 0 where query q may attend key k, False / the dtype's minimum elsewhere."""
    if segment_ids.ndim != 2:
        raise ValueError(f"expected segment_ids of shape (B, T), got {tuple(segment_ids.shape)}")
    b, t = segment_ids.shape
    device, blocked = segment_ids.device, _blocked(dtype)
    out = _causal(t, dtype, device).expand(b, t, t).clone()  # (B, T, T)
    if action_attention:
        cols = (segment_ids >= SEG_ACTION).any(dim=0).nonzero()  # positions holding an action token in some row
        if len(cols):
            lo, hi = int(cols[0]), int(cols[-1]) + 1
            seg = segment_ids[:, lo:hi]  # (B, S): every query of a later step and key of an earlier one is here
            earlier_step = (seg[:, None, :] >= SEG_ACTION) & (seg[:, None, :] < seg[:, :, None])  # (B, S, S)
            out[:, lo:hi, lo:hi].masked_fill_(earlier_step, blocked)
    pad = segment_ids == SEG_PAD  # (B, T)
    if not pad.any():
        return out
    n_real = (~pad).sum(dim=1)  # (B,)
    right_padded = torch.equal(pad, torch.arange(t, device=device) >= n_real[:, None])
    identity = _identity(t, dtype, device)
    if right_padded:  # causality already hides the pad keys from every real query: only pad rows change
        for row in pad.any(dim=1).nonzero().squeeze(1).tolist():
            n = int(n_real[row])
            out[row, n:] = identity[n:]
        return out
    out.masked_fill_(pad[:, None, :], blocked)  # pad keys before real queries
    return torch.where(pad[:, :, None], identity, out)  # (B, T, T)


def segment_mask_mod(segment_ids: torch.Tensor, action_attention: bool = True):
    """The rule as a FlexAttention mask_mod over the (B, T) segment ids: True where query q of row b may attend key k.

    Exactly `build_allowed(segment_ids)[b, q, k]` (tested), whatever the padding, evaluated index by index.
    """
    def mask_mod(b, h, q, k):
        seg_q, seg_k = segment_ids[b, q], segment_ids[b, k]
        allowed = (k <= q) & (seg_k != SEG_PAD)
        if action_attention:
            allowed = allowed & ~((seg_k >= SEG_ACTION) & (seg_k < seg_q))
        return torch.where(seg_q == SEG_PAD, q == k, allowed)

    return mask_mod


def build_block_mask(segment_ids: torch.Tensor, action_attention: bool = True):
    """A FlexAttention BlockMask (B, 1, T, T) of the rule; no T x T tensor is materialised."""
    from torch.nn.attention.flex_attention import create_block_mask

    if segment_ids.ndim != 2:
        raise ValueError(f"expected segment_ids of shape (B, T), got {tuple(segment_ids.shape)}")
    b, t = segment_ids.shape
    return create_block_mask(segment_mask_mod(segment_ids, action_attention), b, None, t, t,
                             device=segment_ids.device)


def build_allowed(segment_ids: torch.Tensor, action_attention: bool = True) -> torch.Tensor:
    """Bool (B, T, T): allowed[b, q, k] says whether query q may attend key k."""
    return _build(segment_ids, action_attention, torch.bool)


def build_attention_mask(segment_ids: torch.Tensor, dtype: torch.dtype = torch.float32,
                         action_attention: bool = True) -> torch.Tensor:
    """Float additive mask (B, 1, T, T): 0 where allowed, the dtype's minimum where blocked."""
    return _build(segment_ids, action_attention, dtype)[:, None]  # (B, 1, T, T)
