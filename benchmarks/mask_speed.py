"""Action-attention mask build time, side by side in one run: rynn's mask against two other algorithms.

    python -m benchmarks.mask_speed [--batch 32] [--seq-len 1024] [--repeats 7] [--threads 1]

- `rynn`: rynn.model.mask (one copy of the cached causal pattern, the action block patched, pad rows replaced).
- `chunk loop`: the algorithm of RynnVLA-002's mask builder as its description reads, re-written here (no code is
  copied): per sample, a causal T x T mask, then for every action chunk the columns of all earlier chunks cleared
  in its rows, then the pad rows and columns.
- `six passes`: rynn's previous vectorised build (about six full B x T x T boolean passes, then a float fill).
- `flex BlockMask`: rynn.model.mask.build_block_mask, the rule as a FlexAttention mask_mod over the segment ids
  (what `backbone.attn_implementation: flex_attention` uses on GPU): its memory is the block table, no T x T.
  On CPU torch evaluates the mask_mod eagerly, block by block, so its build time here says nothing of a GPU's.
All three give the same boolean pattern (checked here before timing; the mask_mod too, with create_mask). The layout is a realistic right-padded
batch (benchmarks/tokenizer_speed.py's mask_layout: prompts of T/2..T tokens, a 5-step chunk of 9 tokens each,
eos). Prints the best of --repeats for the bool and the float32 mask, and the ratios.
"""

from __future__ import annotations

import argparse
import time

import torch

from benchmarks.tokenizer_speed import mask_layout
from rynn.constants import SEG_ACTION, SEG_PAD
from rynn.model.mask import build_allowed, build_attention_mask, build_block_mask, segment_mask_mod


def chunk_loop(segment_ids: torch.Tensor) -> torch.Tensor:
    """Per sample: causal, then each action chunk blind to the earlier chunks' columns, then padding."""
    b, t = segment_ids.shape
    out = torch.empty(b, t, t, dtype=torch.bool)
    for n in range(b):
        seg = segment_ids[n]
        mask = torch.ones(t, t, dtype=torch.bool).tril()
        steps = sorted({int(s) for s in seg.tolist() if s >= SEG_ACTION})
        spans = {s: (seg == s).nonzero().squeeze(1) for s in steps}
        for i, step in enumerate(steps):
            rows = spans[step]
            for earlier in steps[:i]:
                mask[rows[:, None], spans[earlier][None, :]] = False
        pad = seg == SEG_PAD
        mask[:, pad] = False
        mask[pad] = False
        mask[pad, pad.nonzero().squeeze(1)] = True
        out[n] = mask
    return out


def six_passes(segment_ids: torch.Tensor) -> torch.Tensor:
    """rynn's previous build: causal & key pads & the action rule over the whole B x T x T, then the pad rows."""
    t = segment_ids.shape[1]
    seg_q, seg_k = segment_ids[:, :, None], segment_ids[:, None, :]
    allowed = torch.ones(t, t, dtype=torch.bool).tril() & (seg_k != SEG_PAD)
    allowed = allowed & ~((seg_k >= SEG_ACTION) & (seg_k < seg_q))
    return torch.where(seg_q == SEG_PAD, torch.eye(t, dtype=torch.bool), allowed)


def six_passes_float(segment_ids: torch.Tensor) -> torch.Tensor:
    allowed = six_passes(segment_ids)
    mask = torch.zeros(allowed.shape, dtype=torch.float32)
    return mask.masked_fill_(~allowed, torch.finfo(torch.float32).min)[:, None]


def block_mask_bytes(block) -> int:
    """Bytes of every tensor a BlockMask holds (its block tables; the mask_mod reads the segment ids)."""
    return sum(t.numel() * t.element_size() for t in vars(block).values() if isinstance(t, torch.Tensor))


def best_of(fn, seg: torch.Tensor, repeats: int) -> float:
    fn(seg)  # warm-up (and the cached patterns of rynn's build)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(seg)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--seq-len", type=int, default=1024)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    seg = mask_layout(args.batch, args.seq_len)
    ref = build_allowed(seg)
    assert torch.equal(ref, chunk_loop(seg)) and torch.equal(ref, six_passes(seg)), "the algorithms disagree"
    from torch.nn.attention.flex_attention import create_mask

    flex = create_mask(segment_mask_mod(seg), args.batch, 1, args.seq_len, args.seq_len, device="cpu")[:, 0]
    assert torch.equal(ref, flex), "the flex mask_mod disagrees"
    del flex
    rows = {
        "rynn (bool)": best_of(build_allowed, seg, args.repeats),
        "chunk loop (bool)": best_of(chunk_loop, seg, args.repeats),
        "six passes (bool)": best_of(six_passes, seg, args.repeats),
        "rynn (float32)": best_of(build_attention_mask, seg, args.repeats),
        "six passes (float32)": best_of(six_passes_float, seg, args.repeats),
        "flex BlockMask": best_of(build_block_mask, seg, args.repeats),
    }
    mb = args.batch * args.seq_len ** 2 * 4 / 2 ** 20
    print(f"B = {args.batch}, T = {args.seq_len}, threads {torch.get_num_threads()}; the float mask holds {mb:.0f} MiB")
    block_mb = block_mask_bytes(build_block_mask(seg)) / 2 ** 20
    print(f"the flex BlockMask holds {block_mb:.2f} MiB ({mb / block_mb:.0f}x less than the float mask)")
    for name, s in rows.items():
        print(f"{name:22s} {s * 1e3:8.1f} ms")
    print(f"rynn vs chunk loop (bool): {rows['chunk loop (bool)'] / rows['rynn (bool)']:.1f}x faster")
    print(f"rynn vs six passes (bool): {rows['six passes (bool)'] / rows['rynn (bool)']:.1f}x faster; "
          f"(float32): {rows['six passes (float32)'] / rows['rynn (float32)']:.1f}x faster")


if __name__ == "__main__":
    main()
