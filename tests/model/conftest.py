"""Fixtures of the model tests: a small Vocabulary and a tiny model config (tests/conftest.py sets one thread)."""

from __future__ import annotations

import pytest
from synthetic_batches import A, K

from rynn.model.config import BackboneConfig, ContinuousHeadConfig, RynnConfig
from rynn.tokenizers.vocab import Vocabulary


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
