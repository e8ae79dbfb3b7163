"""RynnConfig: validation names the bad value; JSON round trip; unknown keys are refused."""

from __future__ import annotations

import pytest

from rynn.config import ConfigError, save_json
from rynn.model.config import BackboneConfig, ContinuousHeadConfig, LossConfig, RynnConfig


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: BackboneConfig(kind="gpt9"), "gpt9"),
        (lambda: BackboneConfig(hidden_size=100, num_heads=3), "divisible"),
        (lambda: BackboneConfig(kind="pretrained"), "pretrained_path"),
        (lambda: BackboneConfig(attn_implementation="magic"), "magic"),
        (lambda: ContinuousHeadConfig(hidden_size=30, num_heads=4), "divisible"),
        (lambda: LossConfig(alpha=-1.0), "alpha"),
        (lambda: RynnConfig(chunk_size=0), "chunk_size"),
        (lambda: RynnConfig(views=("agentview", "agentview")), "distinct"),
    ],
)
def test_invalid_values_are_named(build, message):
    with pytest.raises(ConfigError, match=message):
        build()


def test_json_round_trip(tmp_path):
    cfg = RynnConfig(vocab_size=123, chunk_size=10, views=("wrist",), loss=LossConfig(z_loss=1e-4))
    save_json(cfg, tmp_path / "config.json")
    assert RynnConfig.from_json(tmp_path / "config.json") == cfg


def test_unknown_keys_are_refused():
    with pytest.raises(ConfigError, match="num_layerz"):
        RynnConfig.from_dict({"backbone": {"num_layerz": 3}})


def test_model_refuses_an_unfilled_vocabulary():
    from rynn.model.rynn_model import RynnModel

    with pytest.raises(ValueError, match="vocab_size"):
        RynnModel(RynnConfig())
