"""rynn-train-tokenizers build --config tokenizers/<name>.yaml --dataset DIR --out DIR [key.path=value ...]
rynn-train-tokenizers refit --tokenizers DIR --dataset DIR [--dataset DIR ...] --out DIR [--features NAME=KEY ...]

A dataset with other feature names: `features.agentview=observation.images.image` (build, a config override) or
`--features state=observation.joints` (refit)."""

from __future__ import annotations

import argparse

from rynn.cli._startup import run_cli
from rynn.config import load_config
from rynn.data.lerobot_io import parse_features
from rynn.data.tokenizer_build import TokenizerBuildConfig, build_tokenizers, refit_state_action, summarize


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rynn-train-tokenizers", description="Build rynn's tokenizers from a dataset.")
    sub = parser.add_subparsers(dest="command", required=True)
    build = sub.add_parser("build", help="train the VQ and text tokenizers, fit state/action stats, save the set")
    build.add_argument("--config", required=True, help="tokenizer config YAML (tokenizers/<name>.yaml)")
    build.add_argument("--dataset", required=True, help="LeRobotDataset root folder")
    build.add_argument("--out", required=True, help="output folder (vq/, text/, state_action/, vocab.json)")
    build.add_argument("--no-progress", action="store_true", help="hide progress bars")
    build.add_argument("overrides", nargs="*", help="config overrides, e.g. vq_train.steps=200")
    refit = sub.add_parser("refit", help="copy a tokenizer set (same VQ and text) with its state/action bins "
                                         "fitted again on the given datasets")
    refit.add_argument("--tokenizers", required=True, help="the tokenizer set to copy")
    refit.add_argument("--dataset", required=True, action="append",
                       help="LeRobotDataset root folder; repeat for every dataset a run trains on")
    refit.add_argument("--out", required=True, help="output folder of the refitted set")
    refit.add_argument("--features", nargs="+", default=None, metavar="NAME=KEY",
                       help="the datasets' state / action feature keys, e.g. state=observation.joints")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the rynn-train-tokenizers console script (errors: rynn.cli._startup.run_cli)."""
    return run_cli("rynn-train-tokenizers", _main, argv)


def _main(argv: list[str]) -> None:
    args = parse_args(argv)
    if args.command == "refit":
        tokenizers = refit_state_action(args.tokenizers, args.dataset, args.out, parse_features(args.features))
        print(f"wrote {args.out} (state {tokenizers.state_action.dim('state')}-d, bins fitted on "
              f"{len(args.dataset)} dataset(s), fingerprint {tokenizers.fingerprint()})")
        return
    cfg = load_config(TokenizerBuildConfig, args.config, args.overrides)
    tokenizers, metrics = build_tokenizers(cfg, args.dataset, args.out, progress=not args.no_progress)
    print(f"wrote {args.out} (vocab {len(tokenizers.vocab)} tokens, fingerprint {tokenizers.fingerprint()}): "
          f"{summarize(metrics)}")


if __name__ == "__main__":
    raise SystemExit(main())
