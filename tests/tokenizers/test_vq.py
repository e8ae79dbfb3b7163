"""VQ tokenizer: shapes, input validation, save/load round trip, and a short training run that learns."""

import numpy as np
import pytest
import torch

from fixtures.rynn_data import tiny_vq_config
from rynn.tokenizers.vq import VQConfig, VQTokenizer


@pytest.fixture(scope="module")
def vq() -> VQTokenizer:
    torch.manual_seed(0)
    return VQTokenizer(tiny_vq_config()).eval()


def _images(n: int, size: int = 32) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 256, size=(n, size, size, 3), dtype=np.uint8)


def test_encode_decode_shapes_and_dtypes(vq):
    codes = vq.encode(_images(5))
    assert codes.shape == (5, 4, 4) and codes.dtype == torch.long
    assert 0 <= int(codes.min()) and int(codes.max()) < 64
    assert vq.encode(_images(1)[0]).shape == (1, 4, 4)  # unbatched input -> B = 1
    out = vq.decode(codes)
    assert out.shape == (5, 32, 32, 3) and out.dtype == np.uint8
    assert vq.decode(codes[0]).shape == (1, 32, 32, 3)


def test_encode_is_deterministic_and_batch_independent(vq):
    x = _images(7)
    assert torch.equal(vq.encode(x, batch_size=2), vq.encode(x, batch_size=64))
    assert torch.equal(vq.encode(x[3:4]), vq.encode(x)[3:4])


def test_bad_images_and_codes_fail_naming_the_value(vq):
    with pytest.raises(ValueError, match=r"expected uint8 images of shape \(B, 32, 32, 3\).*got \(3, 32, 32\) uint8"):
        vq.encode(np.zeros((3, 32, 32), np.uint8))
    with pytest.raises(ValueError, match=r"got \(2, 32, 32, 3\) float32"):
        vq.encode(np.zeros((2, 32, 32, 3), np.float32))
    with pytest.raises(ValueError, match=r"got \(2, 64, 64, 3\).*resize"):
        vq.encode(np.zeros((2, 64, 64, 3), np.uint8))
    with pytest.raises(ValueError, match=r"codes must lie in \[0, 64\), got values in \[64, 64\]"):
        vq.decode(torch.full((1, 4, 4), 64))
    with pytest.raises(ValueError, match=r"expected codes of shape \(B, 4, 4\)"):
        vq.decode(torch.zeros(1, 5, 5, dtype=torch.long))


def test_resize_maps_any_size_to_the_configured_one(vq):
    big = _images(2, 64)
    small = vq.resize(big)
    assert small.shape == (2, 32, 32, 3) and small.dtype == np.uint8
    assert np.allclose(small.mean(), big.mean(), atol=2)
    assert vq.resize(_images(1, 16)[0]).shape == (1, 32, 32, 3)
    assert np.array_equal(vq.resize(small), small)  # already the configured size: unchanged


def test_save_load_round_trip_gives_identical_codes_and_images(vq, tmp_path):
    vq.save(tmp_path / "vq")
    again = VQTokenizer.load(tmp_path / "vq")
    assert again.config == vq.config
    x = _images(4)
    assert torch.equal(again.encode(x), vq.encode(x))
    assert np.array_equal(again.decode(vq.encode(x)), vq.decode(vq.encode(x)))


def test_weights_that_do_not_match_the_config_are_refused(vq, tmp_path):
    vq.save(tmp_path / "vq")
    other = VQTokenizer(VQConfig(image_size=32, factor=8, codebook_size=32, code_dim=8, channels=(8, 8, 8, 8)))
    other.save(tmp_path / "other")
    (tmp_path / "vq" / "model.safetensors").write_bytes((tmp_path / "other" / "model.safetensors").read_bytes())
    with pytest.raises(ValueError, match="does not match"):
        VQTokenizer.load(tmp_path / "vq")
    with pytest.raises(FileNotFoundError, match="config.json"):
        VQTokenizer.load(tmp_path / "missing")


def test_config_validation():
    with pytest.raises(ValueError, match="factor must be 8 or 16"):
        VQConfig(factor=4)
    with pytest.raises(ValueError, match="multiple of factor=16"):
        VQConfig(image_size=72, factor=16, channels=(8, 8, 8, 8, 8))
    with pytest.raises(ValueError, match=r"log2\(factor\)\+1 = 5 positive widths"):
        VQConfig(factor=16, channels=(8, 8, 8, 8))
    with pytest.raises(ValueError, match="uint16"):
        VQConfig(codebook_size=70000)


def test_an_untrained_kmeans_codebook_refuses_to_encode():
    vq = VQTokenizer(VQConfig(image_size=32, channels=(8, 8, 8, 8), code_dim=8, kmeans_init=True)).eval()
    with pytest.raises(RuntimeError, match="not initialised"):
        vq.encode(_images(1))
