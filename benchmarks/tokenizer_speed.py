"""Tokenizer speed: VQ encode / decode frames/s (batch 64) and action-mask build time against the loop reference.

(Named tokenizer_speed.py, not tokenizers.py: a benchmarks/tokenizers.py would shadow Hugging Face's `tokenizers`
for every script run as `python benchmarks/<name>.py`.)

    python benchmarks/tokenizer_speed.py [--configs tiny default] [--tokenizers DIR] [--threads N]

Speed does not depend on training, so untrained VQs of each config are timed unless --tokenizers is given.
The loop reference (tests/model/test_mask.py) is timed on --loop-rows of the 32 rows and scaled to 32.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import time
from pathlib import Path

import numpy as np
import torch

from rynn.config import load_config
from rynn.constants import SEG_ACTION, SEG_PAD, SEG_PROMPT, SEG_TARGET
from rynn.model.mask import build_attention_mask
from rynn.data.tokenizer_build import TokenizerBuildConfig
from rynn.tokenizers.tokenizer_set import TokenizerSet
from rynn.tokenizers.vq import VQTokenizer

REPO = Path(__file__).resolve().parents[1]


def time_vq(vq: VQTokenizer, batch: int = 64, repeats: int = 3) -> tuple[float, float]:
    """(encode frames/s, decode frames/s) at one batch of `batch` random frames (best of `repeats`)."""
    s = vq.config.image_size
    frames = np.random.default_rng(0).integers(0, 256, (batch, s, s, 3), dtype=np.uint8)
    codes = vq.encode(frames)
    enc = min(_timed(lambda: vq.encode(frames, batch_size=batch)) for _ in range(repeats))
    dec = min(_timed(lambda: vq.decode(codes, batch_size=batch)) for _ in range(repeats))
    return batch / enc, batch / dec


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def mask_layout(b: int = 32, t: int = 1024, chunk: int = 5, seed: int = 0) -> torch.Tensor:
    """Segment ids of a realistic batch: prompts, a K-step chunk of 9 tokens each, eos, right padding."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(b):
        n_prompt = int(rng.integers(t // 2, t - chunk * 9 - 1))
        row = [SEG_PROMPT] * n_prompt + sum(([SEG_ACTION + j] * 9 for j in range(chunk)), []) + [SEG_TARGET]
        rows.append(row + [SEG_PAD] * (t - len(row)))
    return torch.tensor(rows)


def time_mask(loop_rows: int) -> dict[str, float]:
    spec = importlib.util.spec_from_file_location("mask_reference", REPO / "tests" / "model" / "test_mask.py")
    ref = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ref)
    seg = mask_layout()
    build_attention_mask(seg)  # warm up
    fast = min(_timed(lambda: build_attention_mask(seg)) for _ in range(5))
    loop = _timed(lambda: ref.reference_allowed(seg[:loop_rows])) * seg.shape[0] / loop_rows
    return {"vectorised_s": fast, "loop_s_scaled": loop, "ratio": loop / fast}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--configs", nargs="+", default=["tiny", "default"], help="names of tokenizers/*.yaml")
    p.add_argument("--tokenizers", default=None, help="time a built tokenizer folder instead")
    p.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    p.add_argument("--loop-rows", type=int, default=2, help="rows of the batch the loop reference runs on")
    args = p.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"torch threads: {torch.get_num_threads()}, device: cpu")
    vqs = {}
    if args.tokenizers:
        vqs[args.tokenizers] = TokenizerSet.load(args.tokenizers).vq
    for name in [] if args.tokenizers else args.configs:
        cfg = load_config(TokenizerBuildConfig, REPO / "tokenizers" / f"{name}.yaml").vq
        vqs[name] = VQTokenizer(dataclasses.replace(cfg, kmeans_init=False)).eval()
    print("| VQ | image | codes | encode frames/s | decode frames/s |\n|---|---|---|---|---|")
    with torch.inference_mode():
        for name, vq in vqs.items():
            enc, dec = time_vq(vq)
            c = vq.config
            print(f"| {name} | {c.image_size} px | {c.grid}x{c.grid} | {enc:.1f} | {dec:.1f} |")
    m = time_mask(args.loop_rows)
    print(f"mask 32 x 1024: vectorised {m['vectorised_s'] * 1e3:.1f} ms, loop reference {m['loop_s_scaled']:.1f} s "
          f"(scaled from {args.loop_rows} rows), ratio {m['ratio']:.0f}x")


if __name__ == "__main__":
    main()
