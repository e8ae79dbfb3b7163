"""Fixtures of the model tests: one torch thread, a small Vocabulary and a tiny model config."""

from __future__ import annotations

import pytest
import torch
from synthetic_batches import A, K

from rynn.model.config import BackboneConfig, ContinuousHeadConfig, RynnConfig
from rynn.tokenizers.vocab import Vocabulary


@pytest.fixture(autouse=True)
def one_thread():
    """Tiny models run fastest on one thread; on a shared 2-core machine two threads mostly wait for each other."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


@pytest.fixture
def vocab() -> Vocabulary:
    return Vocabulary(sizes={"text": 40, "image": 32, "state": 16, "action": 16})


@pytest.fixture
def tiny_config(vocab: Vocabulary) -> RynnConfig:
    return RynnConfig(
        vocab_size=len(vocab),
        chunk_size=K,
        action_dim=A,
        history=1,
        views=("agentview",),
        backbone=BackboneConfig(hidden_size=64, num_layers=2, num_heads=4, intermediate_size=128),
        head=ContinuousHeadConfig(hidden_size=32, num_layers=1, num_heads=4),
    )
