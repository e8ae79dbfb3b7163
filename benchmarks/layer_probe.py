"""Which backbone layer's prompt states hold the chunk's first action: a ridge probe per layer, per action axis.

    python benchmarks/layer_probe.py CHECKPOINT [--train 6000] [--held-out 1500]

The continuous head reads only the last layer's prompt states; the discrete head reads every layer's, through
attention at its action positions. If an axis (z: the descent and the lift) were held in a middle layer and lost
by the last, a head that reads the last layer could not follow it, whatever its loss. For each layer's output
(0: the input embeddings, N: the last layer), every prompt is pooled into its mean state and its last token's
state; a ridge regression (lambda 10, standardised features) is fit on `--train` evenly spaced policy samples of
the run's own training split and tested on `--held-out` of its held-out split (the checkpoint's
train_config.json names both, as rynn-refit-head reads them). Printed: R^2 and the mean absolute error of the
first chunk step's normalised action, per layer, for x, y, z, the yaw and the gripper.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

import numpy as np
import torch

AXES = {"x": 0, "y": 1, "z": 2, "yaw": 5, "gripper": 6}  # yaw: the wrist's turn (RESULTS section 29)
RIDGE = 10.0


def layer_features(model: torch.nn.Module, items: Sequence, collate, n: int,
                   batch_size: int = 64) -> tuple[list[np.ndarray], np.ndarray]:
    """Per layer output, the pooled prompt states (n, 2D) of n evenly spaced items, and their first actions (n, A)."""
    from rynn.constants import ACTIONS, INPUT_IDS, SEGMENT_IDS
    from rynn.model.rynn_model import prompt_prefix

    idx = np.linspace(0, len(items) - 1, n).round().astype(int)
    layers: list[list[np.ndarray]] | None = None
    actions = []
    for s in range(0, n, batch_size):
        batch = collate([items[i][0][items[i][1]] for i in idx[s:s + batch_size]])
        with torch.no_grad():
            out = model.backbone.get_decoder()(
                inputs_embeds=model.embed(batch[INPUT_IDS]), attention_mask=model.attention_mask(batch[SEGMENT_IDS]),
                use_cache=False, output_hidden_states=True)
        prompt, p = prompt_prefix(batch[SEGMENT_IDS])
        mask = prompt[:, :p].float()[..., None]  # (B, P, 1)
        last = prompt[:, :p].long().sum(1) - 1  # (B,) each prompt's last real token
        pooled = []
        for h in out.hidden_states:  # (B, T, D) per layer output
            h = h[:, :p].float()
            mean = (h * mask).sum(1) / mask.sum(1)
            pooled.append(torch.cat([mean, h[torch.arange(len(h)), last]], -1).numpy())
        layers = [[f] for f in pooled] if layers is None else [acc + [f] for acc, f in zip(layers, pooled)]
        actions.append(batch[ACTIONS][:, 0].float().numpy())
    return [np.concatenate(f) for f in layers], np.concatenate(actions)


def ridge_probe(train_x: np.ndarray, train_y: np.ndarray, test_x: np.ndarray,
                test_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R^2 (A,), mean absolute error (A,)) on the test rows of a ridge regression fit on the training rows."""
    mu, sd = train_x.mean(0), train_x.std(0) + 1e-6
    a = np.c_[(train_x - mu) / sd, np.ones(len(train_x))]
    c = np.c_[(test_x - mu) / sd, np.ones(len(test_x))]
    w = np.linalg.solve(a.T @ a + RIDGE * np.eye(a.shape[1]), a.T @ train_y)
    pred = c @ w
    var = test_y.var(0)
    r2 = 1 - ((pred - test_y) ** 2).mean(0) / np.where(var > 0, var, np.nan)
    return r2, np.abs(pred - test_y).mean(0)


def main(argv: list[str] | None = None) -> None:
    from accelerate import Accelerator

    from rynn.loading import load_for_inference
    from rynn.runs import TRAIN_CONFIG_FILE
    from rynn.training.data import build_training_data
    from rynn.training.head_refit import policy_items
    from rynn.training.recipe import load_recipe

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", help="a training checkpoint (with train_config.json) or a refit folder")
    parser.add_argument("--train", type=int, default=6000, help="training samples the probes fit on")
    parser.add_argument("--held-out", type=int, default=1500, help="held-out samples the probes are tested on")
    args = parser.parse_args(argv)
    if args.train < 2 or args.held_out < 2:
        parser.error(f"--train and --held-out must be >= 2, got {args.train}, {args.held_out}")
    torch.set_num_threads(1)
    model = load_for_inference(args.checkpoint).model.eval()
    recipe = load_recipe(f"{args.checkpoint}/{TRAIN_CONFIG_FILE}")
    data = build_training_data(recipe.data, model.config, recipe.train.seed, Accelerator(cpu=True))
    t0 = time.perf_counter()
    train_x, train_y = layer_features(model, policy_items(data.train), data.collate, args.train)
    test_x, test_y = layer_features(model, policy_items(data.held_out), data.collate, args.held_out)
    print(f"{args.checkpoint}: {args.train} training and {args.held_out} held-out prompts, extracted in "
          f"{time.perf_counter() - t0:.0f} s")
    names = list(AXES)
    print("| layer | " + " | ".join(f"R^2 {a}" for a in names) + " | " + " | ".join(f"MAE {a}" for a in names[:3])
          + " |\n|---|" + "---:|" * (len(names) + 3))
    for layer, (a, c) in enumerate(zip(train_x, test_x)):
        r2, mae = ridge_probe(a, train_y, c, test_y)
        print(f"| {layer} | " + " | ".join(f"{r2[AXES[n]]:.3f}" for n in names) + " | "
              + " | ".join(f"{mae[AXES[n]]:.3f}" for n in names[:3]) + " |")


if __name__ == "__main__":
    import sys

    if len(sys.argv) == 1:  # `make bench` runs every script bare: this one needs a trained checkpoint
        print("layer_probe: skipped (usage: python benchmarks/layer_probe.py CHECKPOINT)")
        sys.exit(0)
    main()
