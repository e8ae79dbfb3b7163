"""VQ training: a few steps lower the reconstruction error; evaluation metrics are well formed."""

import numpy as np
import pytest

from rynn.tokenizers.vq import VQConfig
from rynn.data.tokenizer_build import load_frames
from rynn.tokenizers.vq_train import VQTrainConfig, evaluate_vq, train_vq

SMALL = VQConfig(image_size=32, factor=8, codebook_size=32, code_dim=8, channels=(8, 16, 16, 16))


@pytest.fixture(scope="module")
def frames(synthetic_source):
    return load_frames(synthetic_source, np.arange(synthetic_source.num_frames), 32, 1000, seed=0)


def test_load_frames_takes_every_view_and_subsamples(synthetic_source, frames):
    assert frames.shape == (2 * synthetic_source.num_frames, 32, 32, 3) and frames.dtype == np.uint8
    few = load_frames(synthetic_source, np.arange(synthetic_source.num_frames), 32, 10, seed=0)
    assert few.shape[0] == 10


def test_training_improves_psnr_and_uses_the_codebook(frames):
    short = evaluate_vq(train_vq(SMALL, VQTrainConfig(steps=2, batch_size=8, warmup_steps=1), frames, False), frames)
    longer = evaluate_vq(train_vq(SMALL, VQTrainConfig(steps=30, batch_size=8, warmup_steps=3, lr=3e-3), frames,
                                  False), frames)
    assert longer["psnr"] > short["psnr"] + 1.0, (short, longer)
    assert 0 < longer["codebook_usage"] <= 1 and 1 <= longer["perplexity"] <= 32


def test_discriminator_option_runs(frames):
    vq = train_vq(SMALL, VQTrainConfig(steps=3, batch_size=4, warmup_steps=1, use_discriminator=True, disc_start=1),
                  frames, progress=False)
    assert vq.encode(frames[:2]).shape == (2, 4, 4)


def test_bad_train_inputs():
    with pytest.raises(ValueError, match=r"expected frames \(N, 32, 32, 3\)"):
        train_vq(SMALL, VQTrainConfig(steps=1), np.zeros((4, 64, 64, 3), np.uint8), progress=False)
    with pytest.raises(ValueError, match="recon_loss must be"):
        VQTrainConfig(recon_loss="lpips")


def test_foreground_weight_moves_the_loss_onto_the_objects():
    """A 3-px block on a table frame: with fg_weight the same error costs more on the block than on the table."""
    import torch

    from rynn.tokenizers.vq_train import foreground_mask, recon_loss

    x = torch.zeros(1, 3, 16, 16)
    x[:, 0], x[:, 1], x[:, 2] = 0.2, 0.0, -0.3  # brown table
    x[:, :, 5:8, 5:8] = torch.tensor([0.9, -0.8, -0.8])[:, None, None]  # red block
    mask = foreground_mask(x, 0.2)
    assert mask.sum() == 9 and mask[0, 0, 5:8, 5:8].all()
    on_block, on_table = x.clone(), x.clone()
    on_block[:, :, 6, 6] += 0.5
    on_table[:, :, 12, 12] += 0.5
    plain = recon_loss(on_block, x, "l1"), recon_loss(on_table, x, "l1")
    assert torch.isclose(plain[0], plain[1])
    weighted = recon_loss(on_block, x, "l1", fg_weight=4.0), recon_loss(on_table, x, "l1", fg_weight=4.0)
    assert weighted[0] > 3 * weighted[1]
    assert torch.isclose(recon_loss(on_table, x, "l1+l2", fg_weight=0.0),
                         torch.nn.functional.l1_loss(on_table, x) + torch.nn.functional.mse_loss(on_table, x))
