"""Policy inference speed: continuous head vs discrete-sequential vs discrete-parallel decoding of one chunk.

All three run on the same random-init checkpoint (built here through the public APIs) and the same observations.
Reported: latency per chunk (median over repeats), actions/s, forward passes per chunk, and the ratios
(targets: continuous >= 10x discrete-sequential; discrete-parallel >= 3x discrete-sequential at K = 5).
discrete-sequential decodes one token per pass with the KV cache; discrete-uncached (one full-sequence forward
per token, no cache) is shown as well, timed over fewer repeats.

    python benchmarks/inference_speed.py                 # default-size backbone (256 x 4 layers), K = 5, CPU
    python benchmarks/inference_speed.py --device cuda --batch 8
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from rynn import decoding as dec
from rynn.constants import DEFAULT_IMAGE_SIZE
from rynn.policy import RynnPolicy
from rynn.testing import (
    TinySpec, add_benchmark_args, benchmark_spec, build_tiny_checkpoint, fake_observation, torch_threads,
)

VARIANTS = (("continuous", "continuous", None), ("discrete-sequential", "discrete", "sequential"),
            ("discrete-parallel", "discrete", "parallel"), ("discrete-uncached", "discrete", "uncached"))


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--chunk", type=int, default=5, help="K")
    p.add_argument("--batch", type=int, default=1, help="environments per call")
    p.add_argument("--repeats", type=int, default=10)
    return add_benchmark_args(p).parse_args()


def observation(spec: TinySpec, batch: int) -> dict:
    singles = [fake_observation(spec, image_size=DEFAULT_IMAGE_SIZE, seed=i) for i in range(batch)]
    if batch == 1:
        return singles[0]
    obs = {k: np.stack([o[k] for o in singles]) for k in (*spec.views, "state")}
    obs["task"] = [o["task"] for o in singles]
    return obs


def time_chunk(policy: RynnPolicy, obs: dict, repeats: int) -> tuple[float, int]:
    """Median seconds per predict_action_chunk call (after one warm-up) and forward passes per chunk."""
    times = []
    for i in range(repeats + 1):
        policy.reset()
        if policy.device.type == "cuda":
            torch.cuda.synchronize()
        start = time.perf_counter()
        policy.predict_action_chunk(obs)
        if policy.device.type == "cuda":
            torch.cuda.synchronize()
        if i:
            times.append(time.perf_counter() - start)
    return statistics.median(times), policy.last_decode_passes


def main() -> None:
    args = parse_args()
    spec = benchmark_spec(args, chunk_size=args.chunk)
    device = torch.device(args.device) if args.device else dec.default_device()
    obs = observation(spec, args.batch)
    with tempfile.TemporaryDirectory() as tmp, torch_threads(args.threads):
        folder = build_tiny_checkpoint(Path(tmp) / "ckpt", spec)
        results = {}
        for name, mode, decoding in VARIANTS:
            extra = {"decoding": decoding} if decoding else {}
            policy = RynnPolicy.from_pretrained(folder, mode=mode, device=device, **extra)
            repeats = max(1, args.repeats // 5) if decoding == "uncached" else args.repeats
            results[name] = time_chunk(policy, obs, repeats)
        prompts, template = policy.tokenize(obs)
        prompt_len = int(prompts.lengths.max()) + len(template.ids)
    print(f"device {device} | threads {args.threads} | K={args.chunk} | batch {args.batch} | backbone "
          f"{args.hidden}x{args.layers} | sequence {prompt_len} tokens (prompt + chunk)")
    print(f"{'variant':<22}{'ms/chunk':>10}{'actions/s':>12}{'passes':>8}")
    for name, (sec, passes) in results.items():
        print(f"{name:<22}{sec * 1e3:>10.2f}{args.batch * args.chunk / sec:>12.1f}{passes:>8}")
    seq, cont = results["discrete-sequential"][0], results["continuous"][0]
    per_pass = (seq - cont) / max(1, results["discrete-sequential"][1] - 1)
    print(f"breakdown: prompt prefill (+ head) ~{cont * 1e3:.1f} ms, "
          f"each further one-token pass ~{per_pass * 1e3:.2f} ms")
    print(f"continuous vs discrete-sequential: {seq / results['continuous'][0]:.1f}x (target >= 10x)")
    print(f"discrete-parallel vs discrete-sequential: {seq / results['discrete-parallel'][0]:.1f}x (target >= 3x)")
    unc = results["discrete-uncached"][0]
    print(f"against discrete-uncached: continuous {unc / cont:.1f}x, discrete-parallel "
          f"{unc / results['discrete-parallel'][0]:.1f}x, discrete-sequential (KV cache) {unc / seq:.1f}x")


if __name__ == "__main__":
    main()
