"""VQ quality on held-out episodes: PSNR, codebook usage and perplexity for each tokenizer config.

    python benchmarks/vq_quality.py --dataset DATASET_DIR [--configs tiny default paper] [key.path=value ...]
    python benchmarks/vq_quality.py --tokenizers TOKENIZER_DIR [--suite spatial] [--first-init-state 40]

The second form scores a trained tokenizer set on frames rendered from the suite (the expert's episodes from
held-out init states, every 4th step): PSNR over the whole frame and over the task objects alone, masked with
the env's segmentation render. A 3-px block is a few pixels of a 64-px frame; the whole-frame PSNR hides it.

Each config trains on a seeded split of the episodes (vq_train.val_fraction) exactly as `rynn-train-tokenizers build`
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
from rynn.data.tokenizer_build import TokenizerBuildConfig, build_tokenizers

REPO = Path(__file__).resolve().parents[1]
TARGET_PSNR, TARGET_USAGE = 28.0, 0.5
TARGET_OBJECT_PSNR = 25.0  # dB on the task objects of held-out frames (issue "a policy that succeeds")


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dataset", default=None, help="LeRobotDataset root (default: a synthetic one)")
    p.add_argument("--configs", nargs="+", default=["tiny"], help="names of tokenizers/*.yaml")
    p.add_argument("--work", default=None, help="folder for the trained tokenizers (default: a temp dir)")
    p.add_argument("--out", default=str(REPO / "runs" / "bench" / "vq_quality.json"))
    p.add_argument("--tokenizers", default=None, help="score this trained tokenizer set on suite frames instead")
    p.add_argument("--suite", default="spatial")
    p.add_argument("--first-init-state", type=int, default=40, help="held-out init states start here")
    p.add_argument("--episodes", type=int, default=2, help="expert episodes per task")
    p.add_argument("overrides", nargs="*", help="overrides applied to every config, e.g. vq_train.steps=100")
    return p.parse_args()


def suite_frames(suite: str, image_size: int, first: int, episodes: int):
    """{view: (N, H, W, 3) uint8} and {view: (N, H, W) bool task-object masks} from expert episodes."""
    import numpy as np

    import rynn.sim as rs
    from rynn.constants import VIEWS
    from rynn.sim.experts import make_expert

    frames = {v: [] for v in VIEWS}
    masks = {v: [] for v in VIEWS}
    for task in range(len(rs.load_suite(suite).tasks)):
        env = rs.make_env(suite, task, image_size=image_size, segmentation=True)
        n_entities = len(env.unwrapped.entity_names)
        for init in range(first, first + episodes):
            obs, _ = env.reset(seed=0, options={"init_state": init})
            expert, done, t = make_expert(env), False, 0
            while not done:
                if t % 4 == 0:
                    for v in VIEWS:
                        seg = obs[f"{v}_segmentation"]
                        frames[v].append(obs[v])
                        masks[v].append((seg >= 1) & (seg <= n_entities))
                obs, _, term, trunc, _ = env.step(expert.select_action(obs))
                done, t = term or trunc, t + 1
        env.close()
    return {v: np.stack(f) for v, f in frames.items()}, {v: np.stack(m) for v, m in masks.items()}


def masked_psnr(a, b, mask) -> float:
    """PSNR (dB) of uint8 images a vs b over the pixels where mask (N, H, W) holds."""
    import numpy as np

    err = (a.astype(np.float64) - b.astype(np.float64)) ** 2  # (N, H, W, 3)
    mse = err[mask].mean()
    return float(10 * np.log10(255.0 ** 2 / max(mse, 1e-12)))


def score_tokenizers(args: argparse.Namespace) -> None:
    import numpy as np

    from rynn.tokenizers import TokenizerSet

    tok = TokenizerSet.load(args.tokenizers)
    size = tok.vq.config.image_size
    frames, masks = suite_frames(args.suite, size, args.first_init_state, args.episodes)
    print(f"tokenizers: {args.tokenizers} ({size} px); {args.suite} init states {args.first_init_state}.."
          f"{args.first_init_state + args.episodes - 1}, every 4th expert step")
    print("| view | frames | PSNR dB (frame) | PSNR dB (task objects) | object pixels per frame | target >= 25 dB |")
    print("|---|---|---|---|---|---|")
    results = {}
    for v, x in frames.items():
        rec = tok.vq.decode(tok.vq.encode(x))
        full = masked_psnr(x, rec, np.ones(x.shape[:3], bool))
        obj = masked_psnr(x, rec, masks[v])
        results[v] = {"frames": len(x), "psnr": full, "object_psnr": obj, "object_px": float(masks[v].sum(axis=(1, 2)).mean())}
        print(f"| {v} | {len(x)} | {full:.2f} | {obj:.2f} | {results[v]['object_px']:.1f} | "
              f"{'yes' if obj >= TARGET_OBJECT_PSNR else 'no'} |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"tokenizers": args.tokenizers, "suite": args.suite, "results": results}, indent=2) + "\n")
    print(f"wrote {out}")


def main() -> None:
    args = parse_args()
    if args.tokenizers:
        score_tokenizers(args)
        return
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
