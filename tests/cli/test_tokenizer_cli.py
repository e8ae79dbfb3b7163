"""rynn-train-tokenizers build and rynn-pretokenize end to end on the synthetic dataset (a few VQ steps)."""

import json
from pathlib import Path

import numpy as np
import pytest

from fixtures.rynn_data import synthetic_dataset  # noqa: F401
from rynn.cli import pretokenize as tokenize_cli
from rynn.cli import train_tokenizers as tokenizer_cli
from rynn.config import ConfigError
from rynn.data.cache import CacheMismatchError, TokenCache
from rynn.tokenizers import TokenizerSet

REPO_TOKENIZERS = Path(__file__).resolve().parents[2] / "tokenizers"
FAST = ["vq.image_size=32", "vq.channels=[8,8,8,8]", "vq.code_dim=8", "vq.codebook_size=32",
        "vq_train.steps=3", "vq_train.batch_size=4", "vq_train.warmup_steps=1", "vq_train.val_fraction=0.25",
        "vq_train.max_frames=64"]


@pytest.fixture(scope="module")
def built(synthetic_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "tok"
    tokenizer_cli.main(["build", "--config", str(REPO_TOKENIZERS / "tiny.yaml"), "--dataset", str(synthetic_dataset),
                        "--out", str(out), "--no-progress", *FAST])
    return out


def test_build_writes_a_loadable_set_with_metrics(built):
    assert {p.name for p in built.iterdir()} >= {"vq", "text", "state_action", "vocab.json", "metrics.json"}
    tok = TokenizerSet.load(built)
    assert tok.vq.config.image_size == 32 and tok.vq.codebook_size == 32
    metrics = json.loads((built / "metrics.json").read_text())
    assert metrics["val_episodes"] == 1 and metrics["train_episodes"] == 3
    assert 0 < metrics["val_codebook_usage"] <= 1 and metrics["val_psnr"] > 5
    assert metrics["fingerprint"] == tok.fingerprint()


def test_tokenize_builds_and_then_refuses_other_tokenizers(built, synthetic_dataset, tmp_path, capsys):
    out = tmp_path / "cache"
    tokenize_cli.main(["--dataset", str(synthetic_dataset), "--tokenizers", str(built), "--out", str(out),
                       "--no-progress", "--batch-size", "8"])
    assert "48 frames x 2 views, 4x4 codes" in capsys.readouterr().out
    tok = TokenizerSet.load(built)
    cache = TokenCache.open(out, tok)
    assert cache.codes("agentview", np.arange(48)).max() < 32
    other = tmp_path / "other"
    tokenizer_cli.main(["build", "--config", str(REPO_TOKENIZERS / "tiny.yaml"), "--dataset", str(synthetic_dataset),
                        "--out", str(other), "--no-progress", *FAST, "vq_train.seed=1"])
    capsys.readouterr()
    assert tokenize_cli.main(["--dataset", str(synthetic_dataset), "--tokenizers", str(other), "--out", str(out),
                              "--no-progress"]) == 2
    assert "built with tokenizers" in capsys.readouterr().err  # one line (tests/reliability), exit 2
    with pytest.raises(CacheMismatchError, match="built with tokenizers"):  # the traceback with --debug
        tokenize_cli.main(["--dataset", str(synthetic_dataset), "--tokenizers", str(other), "--out", str(out),
                           "--no-progress", "--debug"])


def test_unknown_config_keys_are_refused(synthetic_dataset, tmp_path):
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['stepz'\] in vq_train"):
        tokenizer_cli.main(["build", "--config", str(REPO_TOKENIZERS / "tiny.yaml"), "--dataset",
                            str(synthetic_dataset), "--out", str(tmp_path / "x"), "vq_train.stepz=3", "--debug"])


@pytest.mark.parametrize("name", ["tiny", "default", "paper"])
def test_shipped_configs_load_and_have_the_documented_shapes(name):
    from rynn.config import load_config
    from rynn.data.tokenizer_build import TokenizerBuildConfig

    cfg = load_config(TokenizerBuildConfig, REPO_TOKENIZERS / f"{name}.yaml")
    expected = {"tiny": (64, 8, 8), "default": (128, 16, 8), "paper": (256, 16, 16)}[name]
    assert (cfg.vq.image_size, cfg.vq.factor, cfg.vq.grid) == expected
    if name == "paper":
        assert cfg.vq.codebook_size == 8192


def test_refit_keeps_the_vq_and_text_and_fits_the_bins_on_every_dataset(built, synthetic_dataset, tmp_path, capsys):
    from rynn.data.lerobot_io import LeRobotSource
    from rynn.data.synthetic import make_synthetic_dataset
    from rynn.tokenizers import StateActionTokenizer

    other = tmp_path / "other"
    make_synthetic_dataset(other, num_episodes=2, episode_length=12, image_size=32, seed=5)
    out = tmp_path / "refit"
    assert tokenizer_cli.main(["refit", "--tokenizers", str(built), "--dataset", str(synthetic_dataset),
                               "--dataset", str(other), "--out", str(out)]) == 0
    assert "bins fitted on 2 dataset(s)" in capsys.readouterr().out
    base, refit = TokenizerSet.load(built), TokenizerSet.load(out)
    assert refit.vocab.to_dict() == base.vocab.to_dict()  # the same ids: only the bins' ranges move
    for (k, v), (k2, v2) in zip(base.vq.state_dict().items(), refit.vq.state_dict().items(), strict=True):
        assert k == k2 and torch_equal(v, v2)
    assert refit.text.encode("pick up the red block") == base.text.encode("pick up the red block")
    sources = [LeRobotSource(d, need_images=False) for d in (synthetic_dataset, other)]
    want = StateActionTokenizer.fit(np.concatenate([s.states for s in sources]),
                                    np.concatenate([s.actions for s in sources]), base.state_action.config)
    for kind in ("state", "action"):
        np.testing.assert_array_equal(refit.state_action.stats[kind].low, want.stats[kind].low)
        np.testing.assert_array_equal(refit.state_action.stats[kind].high, want.stats[kind].high)
    assert not np.array_equal(refit.state_action.stats["state"].low, base.state_action.stats["state"].low)
    assert refit.fingerprint() != base.fingerprint()
    assert tokenizer_cli.main(["refit", "--tokenizers", str(built), "--dataset", str(other), "--out",
                               str(built)]) == 2
    assert "is the source tokenizer set" in capsys.readouterr().err


def torch_equal(a, b) -> bool:
    import torch

    return bool(torch.equal(a, b))
