"""Incremental decoding with a KV cache under rynn's segment-id masks, and modality-restricted sampling.

A `CachedDecoder` feeds tokens to the backbone a few at a time with explicit positions and segment ids. For the q new
query rows it builds a float additive 4-D mask (B, 1, q, past + q) against every cached key with the same rules as
`rynn.model.mask.build_allowed` (causal by position, action step j blind to steps < j, pads never attended), so the
cache may hold keys in any order: parallel action decoding appends the K steps' tokens dimension by dimension.

Three ways to decode a VLA action chunk (all greedy by default, all give the same tokens):
- `decode_actions_parallel`: the mask makes step j independent of steps < j, so dimension d of all K steps is
  predicted in one pass: A passes for a chunk instead of about A * K;
- `decode_actions_sequential`: plain autoregressive decoding with the cache, one token per pass;
- `decode_actions_uncached`: the reference, a full-sequence forward (the training mask) for every token.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np
import torch
from transformers import DynamicCache, StaticCache

from rynn.constants import SEG_ACTION, SEG_PAD
from rynn.data.samples import VLAPrompt
from rynn.model.rynn_model import RynnModel
from rynn.tokenizers.vocab import Vocabulary


def default_device() -> torch.device:
    """The first CUDA device when there is one, else the CPU (resolved at call time, never at import)."""
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def compute_dtype(model: RynnModel, device: torch.device) -> torch.dtype:
    """The dtype attention computes in: the autocast dtype when autocast is on, else the weights' dtype."""
    if torch.is_autocast_enabled(device.type):
        return torch.get_autocast_dtype(device.type)
    return model.backbone.get_input_embeddings().weight.dtype


def query_mask(
    q_pos: torch.Tensor, q_seg: torch.Tensor, q_index: torch.Tensor,
    k_pos: torch.Tensor, k_seg: torch.Tensor, dtype: torch.dtype, action_attention: bool = True,
) -> torch.Tensor:
    """Float additive mask (B, 1, q, L) of q new queries against L keys (cached ones first, then the new ones).

    q_pos/q_seg/q_index (B, q): positions, segment ids and cache indices of the queries; k_pos/k_seg (B, L): the keys'.
    Same rules as the training mask: causal in position, action step j blind to steps < j, pad keys blocked, and a
    pad query attends only to itself. `action_attention=False` drops the action rule (the mask ablation).
    """
    qp, qs, qi = q_pos[:, :, None], q_seg[:, :, None], q_index[:, :, None]  # (B, q, 1)
    kp, ks = k_pos[:, None, :], k_seg[:, None, :]  # (B, 1, L)
    allowed = (kp <= qp) & (ks != SEG_PAD)  # (B, q, L)
    if action_attention:
        allowed = allowed & ~((qs >= SEG_ACTION) & (ks >= SEG_ACTION) & (ks < qs))  # action step j blind to < j
    k_index = torch.arange(k_pos.shape[1], device=k_pos.device)[None, None, :]  # (1, 1, L)
    allowed = torch.where(qs == SEG_PAD, k_index == qi, allowed)  # (B, q, L)
    mask = torch.zeros(allowed.shape, dtype=dtype, device=allowed.device)
    mask.masked_fill_(~allowed, torch.finfo(dtype).min)
    return mask[:, None]  # (B, 1, q, L)


class CachedDecoder:
    """Feeds tokens to a RynnModel's backbone with a KV cache, tracking every cached key's position and segment.

    With `capacity` (the number of keys the decoding will ever hold, known for a chunk or image template) the
    cache is preallocated: a transformers StaticCache and fixed (B, capacity) id/position/segment buffers, written
    in place, so a pass copies nothing that grows (a DynamicCache concatenates every layer's keys and values on
    every pass). Unwritten slots are pad keys, which the mask blocks. `plan(pos, seg)` announces the layout of
    every slot in feed order; the mask of every slot is then built once, and a pass takes its rows (the keys not
    yet written blocked), instead of building its mask from the keys.
    Without `capacity` the cache grows (a DynamicCache), for callers that do not know their length.
    """

    def __init__(self, model: RynnModel, batch_size: int, device: torch.device, capacity: int | None = None) -> None:
        self.model, self.device, self.batch_size, self.capacity = model, device, batch_size, capacity
        self.decoder = model.backbone.get_decoder()
        # transformers 5.x names the argument `cache`; 4.x `past_key_values`.
        params = inspect.signature(self.decoder.forward).parameters
        self._cache_kw = "cache" if "cache" in params else "past_key_values"
        n = capacity or 0
        if capacity is None:
            self.cache = DynamicCache(config=model.backbone.config)
        else:
            if capacity < 1:
                raise ValueError(f"CachedDecoder capacity must be >= 1 keys, got {capacity}")
            self.cache = StaticCache(config=model.backbone.config, max_cache_len=capacity)
        self.k_ids = torch.zeros(batch_size, n, dtype=torch.long, device=device)  # (B, L) or (B, capacity)
        self.k_pos = torch.zeros(batch_size, n, dtype=torch.long, device=device)
        self.k_seg = torch.full((batch_size, n), SEG_PAD, dtype=torch.long, device=device)
        self._length = 0
        self._planned: torch.Tensor | None = None  # (B, 1, capacity, capacity) float mask of the announced layout
        self.passes = 0

    @property
    def length(self) -> int:
        """Number of cached keys."""
        return self._length

    def plan(self, pos: torch.Tensor, seg: torch.Tensor) -> None:
        """Announce the positions and segment ids (B, capacity) of every slot, in the order they will be fed."""
        if self.capacity is None or pos.shape != (self.batch_size, self.capacity) or pos.shape != seg.shape:
            raise ValueError(f"plan() needs a preallocated decoder and (B, capacity) = "
                             f"{(self.batch_size, self.capacity)} positions and segments, got {tuple(pos.shape)}")
        index = torch.arange(self.capacity, device=self.device).expand_as(pos)
        self._planned = query_mask(pos, seg, index, pos, seg, compute_dtype(self.model, self.device),
                                   self.model.config.action_attention)  # (B, 1, C, C)

    def _mask(self, pos: torch.Tensor, seg: torch.Tensor, q_index: torch.Tensor, end: int) -> torch.Tensor:
        """The (B, 1, q, L) float mask of the new queries against the keys (the capacity when preallocated)."""
        k_pos, k_seg = (self.k_pos, self.k_seg) if self.capacity else (self.k_pos[:, :end], self.k_seg[:, :end])
        if self._planned is None:
            return query_mask(pos, seg, q_index, k_pos, k_seg, compute_dtype(self.model, self.device),
                              self.model.config.action_attention)
        rows = self._planned[:, :, self._length:end].clone()  # (B, 1, q, C)
        rows[..., end:] = torch.finfo(rows.dtype).min  # slots not yet written
        return rows

    def step(self, ids: torch.Tensor, pos: torch.Tensor, seg: torch.Tensor) -> torch.Tensor:
        """Run q new tokens ids/pos/seg (B, q) through the backbone; returns their last hidden states (B, q, D)."""
        b, q = ids.shape
        start, end = self._length, self._length + q
        if self.capacity is not None and end > self.capacity:
            raise ValueError(f"CachedDecoder holds {self.capacity} keys; feeding {q} more after {start} overflows it")
        q_index = torch.arange(start, end, device=self.device)  # (q,) cache slots of the new tokens
        embeds = self.model.embed(ids, pos, self.k_ids[:, :start], self.k_pos[:, :start])  # (B, q, D)
        if self.capacity is None:
            self.k_ids = torch.cat([self.k_ids, ids], dim=1)  # (B, L + q)
            self.k_pos = torch.cat([self.k_pos, pos], dim=1)
            self.k_seg = torch.cat([self.k_seg, seg], dim=1)
        else:
            self.k_ids[:, start:end], self.k_pos[:, start:end], self.k_seg[:, start:end] = ids, pos, seg
        mask = self._mask(pos, seg, q_index.expand(b, q), end)
        extra = {} if self.capacity is None else {"cache_position": q_index}
        out = self.decoder(inputs_embeds=embeds, attention_mask=mask, position_ids=pos, use_cache=True,
                           **{self._cache_kw: self.cache}, **extra)
        self._length, self.passes = end, self.passes + 1
        return out.last_hidden_state  # (B, q, D)


# ----- sampling -----------------------------------------------------------------------------------------------


def sample_from_range(
    logits: torch.Tensor, id_range: tuple[int, int], temperature: float = 0.0, top_k: int | None = None,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Global ids (...,) drawn from logits (..., V) restricted to [start, stop): greedy when temperature <= 0."""
    start, stop = id_range
    sub = logits[..., start:stop].float()  # (..., n)
    if temperature <= 0:
        return sub.argmax(dim=-1) + start
    sub = sub / temperature
    if top_k is not None and 0 < top_k < sub.shape[-1]:
        kth = sub.topk(top_k, dim=-1).values[..., -1:]  # (..., 1)
        sub = sub.masked_fill(sub < kth, float("-inf"))
    probs = sub.softmax(dim=-1).reshape(-1, sub.shape[-1])  # (N, n)
    picked = torch.multinomial(probs, 1, generator=generator)[:, 0]  # (N,)
    return picked.reshape(sub.shape[:-1]) + start


@dataclass
class Sampler:
    """How predicted tokens are chosen inside a modality's id range."""

    id_range: tuple[int, int]
    temperature: float = 0.0
    top_k: int | None = None
    generator: torch.Generator | None = None

    def __call__(self, logits: torch.Tensor) -> torch.Tensor:
        return sample_from_range(logits, self.id_range, self.temperature, self.top_k, self.generator)


# ----- batched prompts and templates --------------------------------------------------------------------------


@dataclass
class PromptBatch:
    """Right-padded prompts (B, P) with their positions and segment ids, and each prompt's real length."""

    ids: torch.Tensor  # (B, P)
    seg: torch.Tensor  # (B, P)
    pos: torch.Tensor  # (B, P)
    lengths: torch.Tensor  # (B,)


def pad_prompts(prompts: list[tuple[np.ndarray, np.ndarray]], pad_id: int, device: torch.device) -> PromptBatch:
    """[(ids (P_b,), segment ids (P_b,))] -> a right-padded PromptBatch on `device`."""
    b, p = len(prompts), max(len(ids) for ids, _ in prompts)
    ids = torch.full((b, p), pad_id, dtype=torch.long)
    seg = torch.full((b, p), SEG_PAD, dtype=torch.long)
    for i, (pid, pseg) in enumerate(prompts):
        ids[i, : len(pid)] = torch.from_numpy(np.asarray(pid, np.int64))
        seg[i, : len(pseg)] = torch.from_numpy(np.asarray(pseg, np.int64))
    pos = torch.arange(p).expand(b, p).clone()  # (B, P): pads keep their index (never attended)
    lengths = torch.tensor([len(pid) for pid, _ in prompts])
    return PromptBatch(ids.to(device), seg.to(device), pos.to(device), lengths.to(device))


@dataclass
class Template:
    """Tokens that follow every prompt of a batch: ids/seg (T,) and which of them are to be predicted."""

    ids: torch.Tensor  # (T,) forced tokens, placeholders where `fill`
    seg: torch.Tensor  # (T,)
    fill: torch.Tensor  # (T,) bool


def vla_batch(prompts: list[VLAPrompt], pad_id: int, device: torch.device) -> tuple[PromptBatch, Template]:
    """Split VLA prompts (from SampleBuilder.vla_prompt) into padded prompts and their shared chunk template."""
    first = prompts[0]
    t_ids = torch.from_numpy(first.input_ids[first.prompt_len :].astype(np.int64))  # (T,)
    t_seg = torch.from_numpy(first.segment_ids[first.prompt_len :].astype(np.int64))  # (T,)
    fill = torch.zeros(len(t_ids), dtype=torch.bool)
    fill[torch.from_numpy(first.action_positions.reshape(-1) - first.prompt_len)] = True
    for p in prompts[1:]:
        if not np.array_equal(p.segment_ids[p.prompt_len :], first.segment_ids[first.prompt_len :]):
            raise ValueError("all VLA prompts of a batch must share one chunk template (same K and action dim)")
    batch = pad_prompts([(p.input_ids[: p.prompt_len], p.segment_ids[: p.prompt_len]) for p in prompts], pad_id, device)
    return batch, Template(t_ids.to(device), t_seg.to(device), fill.to(device))


# ----- generation over a template -----------------------------------------------------------------------------


def generate_template(
    model: RynnModel, prompts: PromptBatch, template: Template, sampler: Sampler, use_cache: bool = True
) -> tuple[torch.Tensor, int]:
    """Fill the template's `fill` slots autoregressively after every prompt, one predicted token per pass.

    Returns the filled template ids (B, T) and the number of forward passes. With `use_cache=False` every token
    re-runs the whole sequence so far through a fresh decoder (no KV cache; the slow baseline of the benchmarks).
    """
    b, t = prompts.ids.shape[0], template.ids.shape[0]
    device = prompts.ids.device
    out = template.ids.expand(b, t).clone()  # (B, T)
    t_pos = prompts.lengths[:, None] + torch.arange(t, device=device)  # (B, T)
    t_seg = template.seg.expand(b, t)  # (B, T)
    slots = torch.nonzero(template.fill).flatten().tolist()
    if slots and slots[0] == 0:
        raise ValueError("a template may not start with a slot to fill (its first token must be forced)")
    all_ids, all_pos, all_seg = (torch.cat(x, dim=1) for x in ((prompts.ids, out), (prompts.pos, t_pos),
                                                                 (prompts.seg, t_seg)))
    p, fed, passes = prompts.ids.shape[1], 0, 0
    dec = CachedDecoder(model, b, device, capacity=p + slots[-1] if slots else None)
    if slots:  # every token before the last slot is fed, in sequence order
        dec.plan(all_pos[:, : p + slots[-1]], all_seg[:, : p + slots[-1]])
    for slot in slots:
        stop = p + slot  # feed every token before the slot
        if not use_cache:
            dec, fed = CachedDecoder(model, b, device), 0
        hidden = dec.step(all_ids[:, fed:stop], all_pos[:, fed:stop], all_seg[:, fed:stop])  # (B, q, D)
        fed, passes = stop, passes + 1
        token = sampler(model.logits(hidden[:, -1]))  # (B,)
        all_ids[:, stop] = token
    return all_ids[:, p:], passes


def decode_actions_parallel(
    model: RynnModel, prompts: PromptBatch, template: Template, sampler: Sampler
) -> tuple[torch.Tensor, int]:
    """Greedy/sampled action ids (B, K, A) of a chunk template in A passes (dimension d of all K steps at once).

    Pass 0 feeds the prompt and every step's `boa`; pass d feeds dimension d of every step. The cache holds the
    steps interleaved, which the position- and segment-based mask makes equivalent to the training layout.
    """
    if not model.config.action_attention:
        raise ValueError("parallel decoding needs the action-attention mask, but this model was trained without it "
                         "(config.action_attention is False): use decoding='sequential'")
    b, t = prompts.ids.shape[0], template.ids.shape[0]
    device = prompts.ids.device
    slots = torch.nonzero(template.fill).flatten()  # (K*A,)
    k = int(template.seg[slots].unique().numel())
    grid = slots.reshape(k, -1)  # (K, A) template indices of every action token
    t_pos = prompts.lengths[:, None] + torch.arange(t, device=device)  # (B, T)
    t_seg = template.seg.expand(b, t)  # (B, T)
    first = grid[:, 0] - 1  # (K,) the tokens right before each step's first action (boa)
    fed = torch.cat([first[None], grid[:, :-1].T]).flatten()  # (K * A,) template slots in feed order
    dec = CachedDecoder(model, b, device, capacity=prompts.ids.shape[1] + len(fed))
    dec.plan(torch.cat([prompts.pos, t_pos[:, fed]], dim=1), torch.cat([prompts.seg, t_seg[:, fed]], dim=1))
    ids = torch.cat([prompts.ids, template.ids[first].expand(b, k)], dim=1)  # (B, P + K)
    pos = torch.cat([prompts.pos, t_pos[:, first]], dim=1)
    seg = torch.cat([prompts.seg, t_seg[:, first]], dim=1)
    hidden = dec.step(ids, pos, seg)[:, -k:]  # (B, K, D)
    tokens = []
    for d in range(grid.shape[1]):
        token = sampler(model.logits(hidden))  # (B, K)
        tokens.append(token)
        if d + 1 < grid.shape[1]:
            hidden = dec.step(token, t_pos[:, grid[:, d]], t_seg[:, grid[:, d]])  # (B, K, D)
    return torch.stack(tokens, dim=-1), dec.passes  # (B, K, A)


def decode_actions_sequential(
    model: RynnModel, prompts: PromptBatch, template: Template, sampler: Sampler, use_cache: bool = True
) -> tuple[torch.Tensor, int]:
    """Action ids (B, K, A) decoded one token per pass (with the KV cache, or uncached as the reference)."""
    filled, passes = generate_template(model, prompts, template, sampler, use_cache)  # (B, T)
    slots = torch.nonzero(template.fill).flatten()
    k = int(template.seg[slots].unique().numel())
    return filled[:, slots].reshape(filled.shape[0], k, -1), passes  # (B, K, A)


def decode_actions_uncached(
    model: RynnModel, prompts: PromptBatch, template: Template, sampler: Sampler
) -> tuple[torch.Tensor, int]:
    """The reference: every action token from `RynnModel.hidden_states` (the training forward and mask) over the
    whole sequence so far, one sample at a time, no cache. Returns ids (B, K, A) and the number of passes."""
    slots = torch.nonzero(template.fill).flatten().tolist()
    k = int(template.seg[template.fill].unique().numel())
    rows, passes = [], 0
    for b in range(prompts.ids.shape[0]):
        n = int(prompts.lengths[b])
        ids = torch.cat([prompts.ids[b, :n], template.ids])[None]  # (1, n + T)
        seg = torch.cat([prompts.seg[b, :n], template.seg])[None]  # (1, n + T)
        for slot in slots:
            hidden = model.hidden_states(ids[:, : n + slot], seg[:, : n + slot])  # (1, n + slot, D)
            ids[0, n + slot] = sampler(model.logits(hidden[:, -1]))[0]
            passes += 1
        rows.append(ids[0, n:][slots].reshape(k, -1))
    return torch.stack(rows), passes  # (B, K, A)


def action_sampler(vocab: Vocabulary, temperature: float = 0.0, top_k: int | None = None,
                   generator: torch.Generator | None = None) -> Sampler:
    """A sampler restricted to the action bins."""
    return Sampler(vocab.range("action"), temperature, top_k, generator)
