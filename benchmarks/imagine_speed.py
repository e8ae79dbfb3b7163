"""World-model imagination speed: imagined frames per second with and without the KV cache, and their ratio.

Runs on a random-init checkpoint built here through the public APIs; greedy decoding, so both paths produce the
same frames (checked).

    python benchmarks/imagine_speed.py                   # default-size backbone, 2 views at 64 px (128 codes a step)
    python benchmarks/imagine_speed.py --device cuda --horizon 4
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from rynn import decoding as dec
from rynn.constants import DEFAULT_IMAGE_SIZE
from rynn.testing import add_benchmark_args, benchmark_spec, build_tiny_checkpoint, fake_observation, torch_threads
from rynn.world_model import WorldModel


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--horizon", type=int, default=2, help="imagined steps per run")
    return add_benchmark_args(p).parse_args()


def timed(wm: WorldModel, obs: dict, actions: np.ndarray, use_cache: bool) -> tuple[float, np.ndarray]:
    """Seconds for one imagine() call (after a one-step warm-up) and its frames."""
    wm.imagine(obs, actions[:1], use_cache=use_cache)
    if wm.device.type == "cuda":
        torch.cuda.synchronize()
    start = time.perf_counter()
    frames = wm.imagine(obs, actions, use_cache=use_cache)
    if wm.device.type == "cuda":
        torch.cuda.synchronize()
    return time.perf_counter() - start, frames


def main() -> None:
    args = parse_args()
    spec = benchmark_spec(args)
    device = torch.device(args.device) if args.device else dec.default_device()
    actions = np.random.default_rng(0).uniform(-1, 1, size=(args.horizon, 7)).astype(np.float32)
    obs = fake_observation(spec, image_size=DEFAULT_IMAGE_SIZE)
    with tempfile.TemporaryDirectory() as tmp, torch_threads(args.threads):
        wm = WorldModel.from_pretrained(build_tiny_checkpoint(Path(tmp) / "ckpt", spec), device=device)
        cached, frames_c = timed(wm, obs, actions, use_cache=True)
        codes = wm.last_passes // args.horizon
        uncached, frames_u = timed(wm, obs, actions, use_cache=False)
    same = np.array_equal(frames_c, frames_u)
    print(f"device {device} | threads {args.threads} | backbone {args.hidden}x{args.layers} | {len(spec.views)} views "
          f"at {args.image_size} px | {codes} codes per step | horizon {args.horizon}")
    v = len(spec.views)
    for label, sec in (("with KV cache:   ", cached), ("without KV cache:", uncached)):
        print(f"{label} {args.horizon * v / sec:8.3f} frames/s ({args.horizon / sec:.3f} steps/s of {v} views, "
              f"{sec / args.horizon:.2f} s per step)")
    print(f"KV cache speed-up: {uncached / cached:.1f}x; identical frames: {same}")


if __name__ == "__main__":
    main()
