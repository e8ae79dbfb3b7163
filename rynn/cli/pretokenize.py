"""rynn-pretokenize --dataset DIR --tokenizers DIR --out DIR: encode every frame of every view once (uint16 cache)."""

from __future__ import annotations

import argparse

from rynn.cli._startup import run_cli
from rynn.constants import VIEWS
from rynn.data.cache import build_cache
from rynn.data.lerobot_io import LeRobotSource, parse_features
from rynn.data.tokenizer_build import BUILD_CONFIG_FILE
from rynn.tokenizers.tokenizer_set import TokenizerSet


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rynn-pretokenize", description="Pretokenize a dataset's frames.")
    parser.add_argument("--dataset", required=True, help="LeRobotDataset root folder")
    parser.add_argument("--tokenizers", required=True, help="tokenizer folder from rynn-train-tokenizers build")
    parser.add_argument("--out", required=True, help="cache folder")
    parser.add_argument("--views", nargs="+", default=None, help="views to cache (default: the tokenizers' views)")
    parser.add_argument("--features", nargs="+", default=None, metavar="NAME=KEY",
                        help="dataset feature of each view (the recipe's data.features), e.g. "
                             "agentview=observation.images.image (default: the tokenizers' build config, else "
                             "observation.images.<view>)")
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--device", default="cpu", help="device of the VQ encoder, e.g. cpu or cuda")
    parser.add_argument("--overwrite", action="store_true", help="replace a cache built with other tokenizers")
    parser.add_argument("--shifts", type=int, default=0,
                        help="augmentation: also cache this many shifted encodings of every frame (data.shifts)")
    parser.add_argument("--shift-px", type=int, default=4, help="largest shift of a shifted encoding (px)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the shifts (the recipe's train.seed)")
    parser.add_argument("--no-progress", action="store_true")
    return parser.parse_args(argv)


def _build_config(tokenizer_dir: str) -> dict:
    import json
    from pathlib import Path

    path = Path(tokenizer_dir) / BUILD_CONFIG_FILE
    return json.loads(path.read_text()) if path.is_file() else {}


def _default_views(tokenizer_dir: str) -> tuple[str, ...] | None:
    views = _build_config(tokenizer_dir).get("views")
    return tuple(views) if views else None


def main(argv: list[str] | None = None) -> int:
    """Entry point of the rynn-pretokenize console script (errors: rynn.cli._startup.run_cli)."""
    return run_cli("rynn-pretokenize", _main, argv)


def _main(argv: list[str]) -> None:
    args = parse_args(argv)
    tokenizers = TokenizerSet.load(args.tokenizers, device=args.device)
    views = tuple(args.views) if args.views else _default_views(args.tokenizers)
    if args.features:
        features = parse_features(args.features)
    else:  # the tokenizers' mapping, for the views cached here
        built = _build_config(args.tokenizers).get("features") or {}
        features = {k: v for k, v in built.items() if k in (*(views or VIEWS), "state", "action")}
    source = LeRobotSource(args.dataset, **({"views": views} if views else {}), features=features)
    cache = build_cache(source, tokenizers, args.out, batch_size=args.batch_size, overwrite=args.overwrite,
                        progress=not args.no_progress, shifts=args.shifts, shift_px=args.shift_px, seed=args.seed)
    print(f"cache {cache.dir}: {cache.num_frames} frames x {len(cache.views)} views, {cache.grid}x{cache.grid} codes, "
          f"tokenizers {cache.fingerprint}")


if __name__ == "__main__":
    raise SystemExit(main())
