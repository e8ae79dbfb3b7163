"""Image VQ tokenizer: a convolutional autoencoder whose bottleneck is vector-quantize-pytorch's VectorQuantize
(EMA codebook updates, k-means init, dead-code restart). `encode` gives (B, h, w) code ids, `decode` uint8 images.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from safetensors.torch import load_file, save_file
from torch import nn
from vector_quantize_pytorch import VectorQuantize

from rynn.config import from_dict, to_dict
from rynn.tokenizers.vq_modules import Decoder, Encoder

CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
ImageBatch = np.ndarray | torch.Tensor


@dataclass
class VQConfig:
    """Architecture of the VQ autoencoder. `channels` are the widths from full resolution down to the codes:
    log2(factor) + 1 entries."""

    image_size: int = 64
    factor: int = 8
    codebook_size: int = 512
    code_dim: int = 32
    channels: tuple[int, ...] = (32, 64, 64, 128)
    num_res_blocks: int = 1
    commitment_weight: float = 0.25
    ema_decay: float = 0.95
    kmeans_init: bool = True
    dead_code_threshold_ratio: float = 0.1  # codes used less than this ratio of the mean are restarted

    def __post_init__(self) -> None:
        self.channels = tuple(self.channels)
        if self.factor not in (8, 16):
            raise ValueError(f"factor must be 8 or 16, got {self.factor}")
        if self.image_size <= 0 or self.image_size % self.factor:
            raise ValueError(f"image_size must be a positive multiple of factor={self.factor}, got {self.image_size}")
        n_levels = int(math.log2(self.factor)) + 1
        if len(self.channels) != n_levels or min(self.channels) <= 0:
            raise ValueError(
                f"channels must have log2(factor)+1 = {n_levels} positive widths for factor {self.factor}, "
                f"got {self.channels}"
            )
        if not 2 <= self.codebook_size <= 65536:
            raise ValueError(f"codebook_size must be in [2, 65536] (codes are cached as uint16), got {self.codebook_size}")
        if not 0.0 <= self.dead_code_threshold_ratio < 1.0:
            raise ValueError(f"dead_code_threshold_ratio must be in [0, 1), got {self.dead_code_threshold_ratio}")
        if self.code_dim <= 0 or self.num_res_blocks < 0:
            raise ValueError(f"code_dim must be > 0 and num_res_blocks >= 0, got {self.code_dim}, {self.num_res_blocks}")

    @property
    def grid(self) -> int:
        """Codes per side: image_size // factor."""
        return self.image_size // self.factor


class VQTokenizer(nn.Module):
    """The VQ autoencoder plus the tokenizer API (encode / decode / save / load / resize)."""

    def __init__(self, config: VQConfig):
        super().__init__()
        self.config = config
        self.encoder = Encoder(config.channels, config.code_dim, config.num_res_blocks)
        self.decoder = Decoder(config.channels, config.code_dim, config.num_res_blocks)
        self.quantizer = VectorQuantize(
            dim=config.code_dim,
            codebook_size=config.codebook_size,
            decay=config.ema_decay,
            commitment_weight=config.commitment_weight,
            kmeans_init=config.kmeans_init,
            kmeans_iters=10,
            dead_code_threshold_ratio=config.dead_code_threshold_ratio,
        )

    @property
    def codebook_size(self) -> int:
        return self.config.codebook_size

    @property
    def device(self) -> torch.device:
        return next(self.parameters()).device

    # ---- training-time forward ----------------------------------------------------------------------------
    def quantize(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Float images (B, 3, H, W) in [-1, 1] -> (quantised latents (B, D, h, w), codes (B, h, w), vq loss)."""
        if not self.training and not bool(self.quantizer._codebook.initted):
            raise RuntimeError(
                "the VQ codebook is not initialised yet (kmeans_init=True initialises it on the first training "
                "batch); train the tokenizer first, or build it with kmeans_init=False"
            )
        z = self.encoder(x)  # (B, D, h, w)
        b, d, h, w = z.shape
        flat = z.permute(0, 2, 3, 1).reshape(b, h * w, d)  # (B, h*w, D)
        q, codes, loss = self.quantizer(flat)
        q = q.reshape(b, h, w, d).permute(0, 3, 1, 2)  # (B, D, h, w)
        return q, codes.reshape(b, h, w), loss.sum()

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Float images in [-1, 1] -> (reconstruction, codes, vq loss)."""
        q, codes, loss = self.quantize(x)
        return self.decoder(q), codes, loss

    def decode_latents_from_codes(self, codes: torch.Tensor) -> torch.Tensor:
        """Codes (B, h, w) -> float reconstruction (B, 3, H, W) in about [-1, 1]."""
        b, h, w = codes.shape
        q = self.quantizer.get_output_from_indices(codes.reshape(b, h * w))  # (B, h*w, D)
        q = q.reshape(b, h, w, -1).permute(0, 3, 1, 2)  # (B, D, h, w)
        return self.decoder(q)

    # ---- tokenizer API ------------------------------------------------------------------------------------
    @torch.no_grad()
    def encode(self, images: ImageBatch, batch_size: int = 64) -> torch.Tensor:
        """uint8 images (B, H, W, 3) or (H, W, 3) at image_size -> code ids (B, h, w) long (B = 1 if unbatched)."""
        x = self.check_images(images)
        was_training = self.training
        self.eval()
        out = [self.quantize(to_float(x[i : i + batch_size], self.device))[1] for i in range(0, len(x), batch_size)]
        self.train(was_training)
        return torch.cat(out).long().cpu()

    @torch.no_grad()
    def decode(self, codes: torch.Tensor | np.ndarray, batch_size: int = 64) -> np.ndarray:
        """Code ids (B, h, w) or (h, w) -> uint8 images (B, H, W, 3)."""
        codes = self.check_codes(codes)
        was_training = self.training
        self.eval()
        out = [
            to_uint8(self.decode_latents_from_codes(codes[i : i + batch_size].to(self.device)))
            for i in range(0, len(codes), batch_size)
        ]
        self.train(was_training)
        return np.concatenate(out)

    def resize(self, images: ImageBatch) -> np.ndarray:
        """uint8 images (B, H', W', 3) or (H', W', 3) of any size -> uint8 (B, image_size, image_size, 3)."""
        return resize_images(images, self.config.image_size)

    def check_images(self, images: ImageBatch) -> torch.Tensor:
        """Validate uint8 (B, H, W, 3) / (H, W, 3) images at image_size; returns a (B, H, W, 3) uint8 tensor."""
        arr = images if isinstance(images, torch.Tensor) else torch.from_numpy(np.ascontiguousarray(images))
        s = self.config.image_size
        if arr.ndim == 3:
            arr = arr[None]
        if arr.ndim != 4 or tuple(arr.shape[1:]) != (s, s, 3) or arr.dtype != torch.uint8:
            raise ValueError(
                f"expected uint8 images of shape (B, {s}, {s}, 3) or ({s}, {s}, 3), got "
                f"{tuple(images.shape)} {images.dtype} (resize with VQTokenizer.resize first)"
            )
        return arr

    def check_codes(self, codes: torch.Tensor | np.ndarray) -> torch.Tensor:
        """Validate code ids (B, h, w) / (h, w) in [0, codebook_size); returns a (B, h, w) long tensor."""
        c = torch.as_tensor(np.asarray(codes) if not isinstance(codes, torch.Tensor) else codes).long()
        g = self.config.grid
        if c.ndim == 2:
            c = c[None]
        if c.ndim != 3 or tuple(c.shape[1:]) != (g, g):
            raise ValueError(f"expected codes of shape (B, {g}, {g}) or ({g}, {g}), got {tuple(codes.shape)}")
        if c.numel() and (int(c.min()) < 0 or int(c.max()) >= self.codebook_size):
            raise ValueError(
                f"codes must lie in [0, {self.codebook_size}), got values in [{int(c.min())}, {int(c.max())}]"
            )
        return c

    # ---- persistence --------------------------------------------------------------------------------------
    def save(self, directory: str | Path) -> None:
        """Write config.json and model.safetensors."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        (d / CONFIG_FILE).write_text(json.dumps(to_dict(self.config), indent=2) + "\n")
        state = {k: v.detach().cpu().contiguous() for k, v in self.state_dict().items()}
        save_file(state, str(d / WEIGHTS_FILE))

    @classmethod
    def load(cls, directory: str | Path, device: str | torch.device = "cpu") -> VQTokenizer:
        d = Path(directory)
        for name in (CONFIG_FILE, WEIGHTS_FILE):
            if not (d / name).is_file():
                raise FileNotFoundError(f"VQ tokenizer file missing: {d / name}")
        model = cls(from_dict(VQConfig, json.loads((d / CONFIG_FILE).read_text())))
        try:
            model.load_state_dict(load_file(str(d / WEIGHTS_FILE)))
        except RuntimeError as err:
            raise ValueError(f"{d / WEIGHTS_FILE} does not match {d / CONFIG_FILE}: {err}") from None
        return model.to(device).eval()


def to_float(images: torch.Tensor, device: torch.device | str = "cpu") -> torch.Tensor:
    """uint8 (B, H, W, 3) -> float (B, 3, H, W) in [-1, 1]."""
    return images.to(device).permute(0, 3, 1, 2).float().div(127.5).sub(1.0)  # (B, 3, H, W)


def to_uint8(x: torch.Tensor) -> np.ndarray:
    """Float (B, 3, H, W) in [-1, 1] -> uint8 (B, H, W, 3)."""
    return ((x.clamp(-1, 1) + 1.0) * 127.5).round().to(torch.uint8).permute(0, 2, 3, 1).cpu().numpy()


def resize_images(images: ImageBatch, size: int) -> np.ndarray:
    """uint8 (B, H, W, 3) or (H, W, 3) -> uint8 (B, size, size, 3): area averaging down, bilinear up."""
    arr = torch.as_tensor(np.asarray(images))
    if arr.ndim == 3:
        arr = arr[None]
    if arr.ndim != 4 or arr.shape[-1] != 3 or arr.dtype != torch.uint8:
        raise ValueError(f"expected uint8 images of shape (B, H, W, 3), got {tuple(arr.shape)} {arr.dtype}")
    if arr.shape[1] == size and arr.shape[2] == size:
        return arr.numpy()
    x = arr.permute(0, 3, 1, 2).float()  # (B, 3, H, W)
    mode = "area" if arr.shape[1] >= size else "bilinear"
    x = F.interpolate(x, size=(size, size), mode=mode)
    return x.round().clamp(0, 255).to(torch.uint8).permute(0, 2, 3, 1).numpy()  # (B, size, size, 3)
