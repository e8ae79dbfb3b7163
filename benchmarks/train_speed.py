"""Training speed of a recipe's model: tokens/s, model FLOP/s as a fraction of the measured matmul peak, memory.

    python -m benchmarks.train_speed [--recipe recipes/tiny-cpu.yaml] [--seq-len 400] [--steps 5] [--threads N]
                                     [key=value ...]

The batch is synthetic (random ids in the recipe's layout: half VLA samples with a K-step chunk, half world-model
samples with a one-frame target), so the figure does not depend on a recorded dataset. The matmul peak is the best
of square fp32 (or the autocast dtype's) matmuls timed in the same process, before and after the steps.
Model FLOPs count the matrix multiplies of one training step (forward + backward = 3x forward):
decoder linears 6 * P * tokens, attention 12 * L * T * d * tokens, LM head 6 * d * V * labelled tokens and the
continuous head's linears; norms, softmax and the optimizer are overhead, not FLOPs.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import torch
from accelerate import Accelerator

from rynn.constants import IGNORE_INDEX, KIND_VLA, KIND_WM, SEG_ACTION, SEG_PROMPT, SEG_TARGET
from rynn.model.rynn_model import RynnModel
from rynn.training.loop import build_optimizer
from rynn.training.recipe import load_recipe

# Vocabulary of the tiny tokenizer set: 12 specials + 512 text + 512 image + 256 state + 256 action bins.
DEFAULT_VOCAB = 12 + 512 + 512 + 256 + 256
# The tiny tokenizers' image layout (tokenizers/tiny.yaml) for a recipe with image_embed on: 32-D codes on an 8x8
# grid, image ids after the specials and the text, boi = special 4.
TINY_IMAGE_LAYOUT = {"code_dim": 32, "grid": 8, "image_range": (12 + 512, 12 + 1024), "boi_id": 4}


def synthetic_batch(vocab: int, b: int, t: int, k: int, a: int, gen: torch.Generator) -> dict[str, torch.Tensor]:
    """Random ids in the VLA / WM layout: rows alternate VLA (chunk of K steps at the end) and WM (target half)."""
    seg = torch.full((b, t), SEG_PROMPT, dtype=torch.long)
    labels = torch.full((b, t), IGNORE_INDEX, dtype=torch.long)
    ids = torch.randint(0, vocab, (b, t), generator=gen)
    kind = torch.tensor([KIND_VLA if i % 2 == 0 else KIND_WM for i in range(b)])
    chunk = k * (a + 2)  # boa a1..aA eoa per step
    for i in range(b):
        if kind[i] == KIND_VLA:
            start = t - chunk - 1
            steps = torch.arange(chunk) // (a + 2)  # (chunk,)
            seg[i, start : t - 1] = SEG_ACTION + steps
            seg[i, t - 1] = SEG_TARGET
        else:
            start = t // 2
            seg[i, start:] = SEG_TARGET
        labels[i, start:] = ids[i, start:]
    return {
        "input_ids": ids,
        "labels": labels,
        "segment_ids": seg,
        "kind": kind,
        "actions": torch.rand(b, k, a, generator=gen) * 2 - 1,
        "action_mask": (kind == KIND_VLA)[:, None].expand(b, k).clone(),
    }


def matmul_peak(device: torch.device, dtype: torch.dtype, n: int = 1024, reps: int = 8) -> float:
    """Best FLOP/s of an n x n matmul on `device` (several timed repetitions, best of 3 rounds)."""
    x = torch.randn(n, n, device=device, dtype=dtype)
    y = torch.randn(n, n, device=device, dtype=dtype)
    best = 0.0
    for _ in range(4):
        _sync(device)
        t0 = time.perf_counter()
        for _ in range(reps):
            x @ y
        _sync(device)
        best = max(best, 2 * n**3 * reps / (time.perf_counter() - t0))
    return best


def step_flops(model: RynnModel, batch: dict[str, torch.Tensor]) -> float:
    """Matmul FLOPs of one forward + backward pass on `batch` (see the module docstring)."""
    hf = model.backbone.config
    d, n_layers, vocab = hf.hidden_size, hf.num_hidden_layers, hf.vocab_size
    b, t = batch["input_ids"].shape
    decoder = model.backbone.get_decoder()
    linear = sum(m.weight.numel() for m in decoder.modules() if isinstance(m, torch.nn.Linear))
    fwd = 2 * linear * b * t + 4 * n_layers * b * t * t * d
    labelled = int((batch["labels"][:, 1:] != IGNORE_INDEX).sum())
    fwd += 2 * d * vocab * labelled
    if model.action_head is not None:
        head = model.action_head
        p = int((batch["segment_ids"] == SEG_PROMPT).sum(1).max())
        tokens = b * (p + head.queries.shape[0])
        head_linear = sum(m.weight.numel() for m in head.encoder.modules() if isinstance(m, torch.nn.Linear))
        fwd += 2 * head_linear * tokens + 2 * head.proj.weight.numel() * b * p
    return 3.0 * fwd


def peak_memory_mb(device: torch.device) -> float:
    if device.type == "cuda":
        return torch.cuda.max_memory_allocated(device) / 2**20
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--recipe", default=str(Path(__file__).resolve().parents[1] / "recipes" / "tiny-cpu.yaml"))
    p.add_argument("--seq-len", type=int, default=400)
    p.add_argument("--vocab", type=int, default=DEFAULT_VOCAB, help="vocabulary size (the tokenizers decide it)")
    p.add_argument("--steps", type=int, default=5, help="timed steps (after 2 warm-up steps)")
    p.add_argument("--threads", type=int, default=None, help="torch intra-op threads (default: torch's choice)")
    p.add_argument("overrides", nargs="*", help="recipe overrides, e.g. train.batch_size=8")
    args = p.parse_args()

    recipe = load_recipe(args.recipe, args.overrides)
    if args.threads:
        torch.set_num_threads(args.threads)
    precision = recipe.train.mixed_precision
    acc = Accelerator(**({} if precision is None else {"mixed_precision": precision}))
    torch.manual_seed(0)
    config = recipe.model.with_vocab(args.vocab)
    if config.image_embed.enabled:
        config = config.with_image_layout(**TINY_IMAGE_LAYOUT)
    model = RynnModel(config)
    model, opt = acc.prepare(model, build_optimizer(model, recipe.train))
    cfg = recipe.model
    batch = synthetic_batch(args.vocab, recipe.train.batch_size, args.seq_len, cfg.chunk_size, cfg.action_dim,
                            torch.Generator().manual_seed(0))
    batch = {k: v.to(acc.device) for k, v in batch.items()}
    flops = step_flops(acc.unwrap_model(model), batch)

    dtype = {"bf16": torch.bfloat16, "fp16": torch.float16}.get(acc.mixed_precision, torch.float32)
    peak_before = matmul_peak(acc.device, dtype)
    times = []
    for i in range(args.steps + 2):
        _sync(acc.device)
        t0 = time.perf_counter()
        loss, _ = model(batch)
        acc.backward(loss)
        opt.step()
        opt.zero_grad(set_to_none=True)
        _sync(acc.device)
        if i >= 2:
            times.append(time.perf_counter() - t0)
    step_s = sorted(times)[len(times) // 2]  # median
    peak = max(peak_before, matmul_peak(acc.device, dtype))  # the higher of before/after: a conservative ratio
    tokens = batch["input_ids"].numel()
    n_params = sum(q.numel() for q in acc.unwrap_model(model).parameters())
    print(f"recipe            {args.recipe}  ({n_params / 1e6:.2f}M params, device {acc.device}, "
          f"threads {torch.get_num_threads()}, precision {acc.mixed_precision})")
    print(f"batch             {recipe.train.batch_size} x {args.seq_len} tokens")
    print(f"step time         {step_s:.3f} s (median of {len(times)})")
    print(f"tokens/s          {tokens / step_s:,.0f}")
    print(f"model FLOP/s      {flops / step_s / 1e9:,.1f} GFLOP/s ({flops / 1e9:.1f} GFLOP per step)")
    print(f"matmul peak       {peak / 1e9:,.1f} GFLOP/s ({dtype}, 1024^3)")
    print(f"utilisation       {100 * flops / step_s / peak:.1f}% of the matmul peak")
    print(f"peak memory       {peak_memory_mb(acc.device):,.0f} MiB")


if __name__ == "__main__":
    main()
