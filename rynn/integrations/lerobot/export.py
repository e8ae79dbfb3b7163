"""`export_for_lerobot(checkpoint)`: the files LeRobot needs to load a rynn checkpoint, written beside it.

A rynn checkpoint's config.json is rynn's own (RynnConfig of rynn.model), so LeRobot's files go into a subfolder,
`<checkpoint>/lerobot/` by default: config.json (the `rynn` policy config, pointing at the checkpoint with `..`, so
the two move together) and the policy_preprocessor / policy_postprocessor pipelines. No weights are copied. The
trainer writes them into every checkpoint it saves (`train.lerobot_files`, on by default); this command writes them
for a checkpoint saved without them, or with other options (`--mode discrete`). Then

    lerobot-eval --policy.path=<checkpoint>/lerobot --env.type=rynn --env.task=spatial \
        --env.discover_packages_path=rynn.integrations.lerobot --eval.n_episodes=...

Also: `python -m rynn.integrations.lerobot.export CHECKPOINT [--out DIR] [--mode discrete] [--device cpu]`.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

from rynn.constants import ACTION, ACTION_DIM, OBS_STATE, image_key

LEROBOT_DIR = "lerobot"


def export_for_lerobot(checkpoint: str | Path, out: str | Path | None = None, mode: str = "continuous",
                       device: str = "cpu", **policy_fields) -> Path:
    """Write LeRobot's config.json and processor files for the rynn checkpoint folder `checkpoint` into `out`
    (default `<checkpoint>/lerobot`); `mode` and `policy_fields` are fields of configuration_rynn.RynnConfig.
    Returns `out`. The checkpoint is loaded once, so a broken one fails here, naming what is wrong."""
    from rynn.loading import load_for_inference

    checkpoint = Path(checkpoint).resolve()
    out = Path(out) if out is not None else checkpoint / LEROBOT_DIR
    bundle = load_for_inference(checkpoint)  # raises ModelFolderError naming the file for a non-checkpoint
    state_dim = bundle.tokenizers.state_action.dim("state") if bundle.sample_config.use_state else None
    return write_lerobot_files(out, checkpoint, bundle.model.config.views, bundle.tokenizers.vq.config.image_size,
                               state_dim, mode, device, **policy_fields)


def write_lerobot_files(out: str | Path, checkpoint: str | Path, views: Sequence[str], image_size: int,
                        state_dim: int | None, mode: str = "continuous", device: str = "cpu",
                        **policy_fields) -> Path:
    """LeRobot's files for a checkpoint whose layout is known (`views` at `image_size` px, a `state_dim` state or
    None): config.json pointing at `checkpoint` by a path relative to `out`, and the processor pipelines. The
    trainer calls this at save time with `out` inside the checkpoint, so every checkpoint loads in LeRobot as is."""
    from lerobot.configs import FeatureType, PolicyFeature

    from rynn.integrations.lerobot.configuration_rynn import RynnConfig
    from rynn.integrations.lerobot.processor_rynn import make_rynn_pre_post_processors

    out = Path(out)
    inputs = {image_key(v): PolicyFeature(type=FeatureType.VISUAL, shape=(3, image_size, image_size)) for v in views}
    if state_dim is not None:
        inputs[OBS_STATE] = PolicyFeature(type=FeatureType.STATE, shape=(int(state_dim),))
    out.mkdir(parents=True, exist_ok=True)
    config = RynnConfig(checkpoint=os.path.relpath(Path(checkpoint).resolve(), out.resolve()), mode=mode,
                        device=device, input_features=inputs,
                        output_features={ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(ACTION_DIM,))},
                        **policy_fields)
    config._save_pretrained(out)
    preprocessor, postprocessor = make_rynn_pre_post_processors(config)
    preprocessor.save_pretrained(out)
    postprocessor.save_pretrained(out)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--out", default=None, help=f"default: CHECKPOINT/{LEROBOT_DIR}")
    parser.add_argument("--mode", default="continuous", choices=("continuous", "discrete"))
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    print(export_for_lerobot(args.checkpoint, args.out, args.mode, args.device))


if __name__ == "__main__":
    main()
