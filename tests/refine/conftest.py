"""Shared tiny refiner inputs."""

import numpy as np
import pytest
import torch

from rynn.refine.adapter import view_adapter
from rynn.refine.config import RefinerConfig
from rynn.refine.encoder import encode_text


@pytest.fixture
def tiny_config():
    return RefinerConfig(chunk_size=4, hidden=32, heads=2, image_size=32, patch=8, text_len=32, region_queries=2)


def make_inputs(config, batch=2, scale=1.0, seed=0):
    """(views, byte ids, nominal chunks, states) for `config`; `scale` multiplies the nominal actions."""
    rng = np.random.default_rng(seed)
    views = {v: rng.integers(0, 256, (batch, 48, 48, 3), dtype=np.uint8) for v in config.views}
    images = view_adapter(views, config, torch.device("cpu"))
    text = torch.as_tensor(encode_text(["put the red block on the plate"] * batch, config.text_len))
    nominal = torch.as_tensor(rng.uniform(-1, 1, (batch, config.chunk_size, config.action_dim)) * scale,
                              dtype=torch.float32)
    state = torch.as_tensor(rng.normal(0, 1, (batch, config.state_dim)), dtype=torch.float32)
    return images, text, nominal, state
