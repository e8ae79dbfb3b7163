"""VQ quality on held-out episodes: PSNR, codebook usage and perplexity for each tokenizer config.

    python benchmarks/vq_quality.py --dataset DATASET_DIR [--configs tiny default paper] [key.path=value ...]

Each config trains on a seeded split of the episodes (vq_train.val_fraction) exactly as `rynn-tokenizer build`
does and is evaluated on the held-out episodes. Without --dataset a synthetic LeRobotDataset is written first.
Results are printed as a Markdown table and written as JSON to --out (default runs/bench/vq_quality.json).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from rynn.config import load_config
from rynn.data.synthetic import make_synthetic_dataset
from rynn.tokenizers.build import TokenizerBuildConfig, build_tokenizers

REPO = Path(__file__).resolve().parents[1]
TARGET_PSNR, TARGET_USAGE = 28.0, 0.5


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dataset", default=None, help="LeRobotDataset root (default: a synthetic one)")
    p.add_argument("--configs", nargs="+", default=["tiny"], help="names of tokenizers/*.yaml")
    p.add_argument("--work", default=None, help="folder for the trained tokenizers (default: a temp dir)")
    p.add_argument("--out", default=str(REPO / "runs" / "bench" / "vq_quality.json"))
    p.add_argument("overrides", nargs="*", help="overrides applied to every config, e.g. vq_train.steps=100")
    return p.parse_args()


def main() -> None:
    args = parse_args()
    work = Path(args.work or tempfile.mkdtemp(prefix="rynn_vq_quality_"))
    dataset = Path(args.dataset) if args.dataset else work / "synthetic"
    if not args.dataset and not dataset.exists():
        make_synthetic_dataset(dataset, num_episodes=20, episode_length=40, image_size=128)
    results = {}
    for name in args.configs:
        cfg = load_config(TokenizerBuildConfig, REPO / "tokenizers" / f"{name}.yaml", args.overrides)
        start = time.perf_counter()
        _, metrics = build_tokenizers(cfg, dataset, work / name)
        metrics["train_seconds"] = time.perf_counter() - start
        metrics["steps"] = cfg.vq_train.steps
        results[name] = metrics
    print(f"dataset: {dataset}")
    print("| config | codes | steps | train s | held-out PSNR dB | codes used | perplexity | target met |")
    print("|---|---|---|---|---|---|---|---|")
    for name, m in results.items():
        cfg = load_config(TokenizerBuildConfig, REPO / "tokenizers" / f"{name}.yaml", args.overrides).vq
        ok = m.get("val_psnr", 0) >= TARGET_PSNR and m.get("val_codebook_usage", 0) >= TARGET_USAGE
        print(f"| {name} | {cfg.grid}x{cfg.grid} of {cfg.codebook_size} | {m['steps']} | {m['train_seconds']:.0f} | "
              f"{m.get('val_psnr', float('nan')):.2f} | {m.get('val_codebook_usage', float('nan')):.1%} | "
              f"{m.get('val_perplexity', float('nan')):.1f} | {'yes' if ok else 'no'} |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"dataset": str(dataset), "results": results}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
