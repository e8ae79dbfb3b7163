"""`rynn-imagine`: replay an expert episode in the simulator and in the world model's imagination, and compare.

Writes strip.png (true | VQ reconstruction | imagined, per view), imagine.mp4 and metrics.json (PSNR/SSIM per
horizon for the imagined frames, the VQ reconstruction ceiling and the copy-the-last-frame baseline).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from rynn.cli._startup import run_cli, start
from rynn.constants import DEFAULT_IMAGE_SIZE


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface of rynn-imagine."""
    p = argparse.ArgumentParser(prog="rynn-imagine", description=__doc__)
    p.add_argument("--checkpoint", required=True, help="a RynnModel folder (e.g. runs/tiny/checkpoints/last)")
    p.add_argument("--suite", default="spatial")
    p.add_argument("--task", type=int, default=0)
    p.add_argument("--init-state", type=int, default=0)
    p.add_argument("--horizon", type=int, default=10, help="steps to imagine (fewer if the expert finishes first)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--image-size", type=int, default=DEFAULT_IMAGE_SIZE, help="simulator render size")
    p.add_argument("--temperature", type=float, default=0.0, help="0 = greedy")
    p.add_argument("--top-k", type=int, default=None)
    p.add_argument("--seed", type=int, default=0, help="env reset seed and sampling seed")
    p.add_argument("--device", default=None, help="torch device (default: cuda if available, else cpu)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the rynn-imagine console script (errors: rynn.cli._startup.run_cli)."""
    return run_cli("rynn-imagine", _main, argv)


def _main(argv: list[str]) -> int:
    start(log=False)  # before anything imports mujoco
    args = build_parser().parse_args(argv)
    if args.horizon < 1:
        print(f"rynn-imagine: error: expected --horizon >= 1, got {args.horizon}", file=sys.stderr)
        return 2
    from rynn.eval.imagination import METRICS_JSON, expert_episode, run_imagination
    from rynn.world_model import WorldModel

    wm = WorldModel.from_pretrained(args.checkpoint, device=args.device)
    episode = expert_episode(args.suite, args.task, args.init_state, args.horizon, args.image_size, args.seed)
    metrics = run_imagination(wm, episode, Path(args.out), args.temperature, args.top_k, args.seed)
    im, ceil, base = (metrics[k]["mean"]["psnr"][-1] for k in ("imagined", "vq_recon", "copy_last_frame"))
    print(f"horizon {metrics['horizon']}: PSNR imagined {im}, VQ ceiling {ceil}, copy-last-frame {base} (dB)")
    print(f"wrote {Path(args.out) / METRICS_JSON}, strip.png and imagine.mp4 to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
