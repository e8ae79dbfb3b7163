"""One way to open a model folder for inference: the model, its tokenizers and the sample layout it reads.

`RynnPolicy`, `WorldModel` and the evaluation's checkpoint loader all go through `load_for_inference`, so a folder
is read the same way everywhere. The layout (whether the state is in the prompt, the instruction's token budget,
the render size per view) is in config.json's `layout` section, written when the run was set up. A training
checkpoint of an older rynn has no such section but does have the resolved recipe beside it (train_config.json),
whose data section is read instead, strictly. A folder with neither is refused: guessing would feed the model a
prompt it was never trained on.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import torch

from rynn.data.samples import SampleConfig
from rynn.runs import TRAIN_CONFIG_FILE
from rynn.model.config import LayoutConfig, RynnConfig
from rynn.model.pretrained import CONFIG_FILE, ModelFolderError, load_pretrained
from rynn.model.rynn_model import RynnModel
from rynn.tokenizers import TokenizerSet

LAYOUT_FIELDS = ("use_state", "max_text_tokens")  # what train_config.json's data section must hold


@dataclass
class InferenceBundle:
    """A model folder opened for inference."""

    model: RynnModel
    tokenizers: TokenizerSet
    sample_config: SampleConfig
    layout: LayoutConfig

    @property
    def image_size(self) -> int:
        """The render size (px) the model's views were trained on."""
        return self.layout.render_size


def load_for_inference(folder: str | Path, map_location: str | torch.device = "cpu") -> InferenceBundle:
    """Model, tokenizers and sample layout of a model folder; errors name the file and what is missing."""
    folder = Path(folder)
    model, tokenizers = load_pretrained(folder, map_location)
    if tokenizers is None:
        raise ModelFolderError(f"{folder} has no tokenizers/: inference needs the checkpoint's own tokenizers")
    layout = layout_of(folder, model.config, tokenizers.vq.config.image_size)
    cfg = model.config
    sample_config = SampleConfig(history=cfg.history, views=cfg.views, use_state=layout.use_state,
                                 chunk=cfg.chunk_size, max_text_tokens=layout.max_text_tokens)
    return InferenceBundle(model, tokenizers, sample_config, layout)


def layout_of(folder: Path, config: RynnConfig, vq_image_size: int) -> LayoutConfig:
    """config.json's layout, else (an older training checkpoint) train_config.json's; checked against the VQ."""
    layout = config.layout if config.layout is not None else _legacy_layout(folder, config, vq_image_size)
    wrong = {v: s for v, s in layout.image_size.items() if s != vq_image_size}
    if wrong or not layout.image_size:
        raise ModelFolderError(f"{folder / CONFIG_FILE}: layout.image_size {layout.image_size} does not match the "
                               f"{vq_image_size} px frames of its VQ tokenizer")
    return layout


def _legacy_layout(folder: Path, config: RynnConfig, vq_image_size: int) -> LayoutConfig:
    path = folder / TRAIN_CONFIG_FILE
    if not path.is_file():
        example = json.dumps({"layout": {"use_state": True, "max_text_tokens": 48,
                                         "image_size": dict.fromkeys(config.views, vq_image_size)}})
        raise ModelFolderError(
            f"{folder / CONFIG_FILE} has no 'layout' section (use_state, max_text_tokens, image_size) and there is "
            f"no {TRAIN_CONFIG_FILE} beside it to read them from: the folder was written by an older rynn. Add the "
            f"section to config.json with the values it was trained with, e.g. {example[1:-1]}")
    data = json.loads(path.read_text()).get("data")
    missing = [k for k in LAYOUT_FIELDS if not isinstance(data, dict) or k not in data]
    if missing:
        raise ModelFolderError(f"{path}: its data section lacks {missing}, so the sample layout is unknown")
    return LayoutConfig(bool(data["use_state"]), int(data["max_text_tokens"]),
                        {v: int(vq_image_size) for v in config.views})
