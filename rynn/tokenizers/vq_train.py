"""Training and evaluation of the VQ tokenizer on frames of a LeRobotDataset (progress bar, seeded).

Loss: L1 and/or L2 reconstruction + the quantizer's commitment loss (the codebook itself follows EMA updates,
k-means init and dead-code restart inside vector-quantize-pytorch), plus an optional hinge patch-GAN term.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torchmetrics.functional.image import peak_signal_noise_ratio
from tqdm.auto import tqdm

from rynn.tokenizers.vq import VQConfig, VQTokenizer, to_float
from rynn.tokenizers.vq_modules import PatchDiscriminator


@dataclass
class VQTrainConfig:
    """Optimisation of the VQ autoencoder."""

    steps: int = 1500
    batch_size: int = 32
    lr: float = 1e-3
    warmup_steps: int = 50
    recon_loss: str = "l1"  # "l1", "l2" or "l1+l2"
    fg_weight: float = 0.0  # extra loss weight on foreground pixels (those far from the frame's median colour)
    fg_threshold: float = 0.2  # colour distance (images in [-1, 1]) past which a pixel counts as foreground
    use_discriminator: bool = False
    disc_weight: float = 0.1
    disc_start: int = 1000
    max_frames: int = 20000  # frames (all views together) loaded for training
    val_fraction: float = 0.1  # episodes held out to report PSNR / codebook usage
    seed: int = 0
    device: str = "auto"  # "auto" picks CUDA when available
    threads: int = 0  # torch CPU threads; 0 keeps torch's default

    def __post_init__(self) -> None:
        if self.recon_loss not in ("l1", "l2", "l1+l2"):
            raise ValueError(f"recon_loss must be 'l1', 'l2' or 'l1+l2', got {self.recon_loss!r}")
        if self.steps < 1 or self.batch_size < 1 or self.lr <= 0:
            raise ValueError(f"steps, batch_size and lr must be positive, got {self.steps}, {self.batch_size}, {self.lr}")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ValueError(f"val_fraction must be in [0, 1), got {self.val_fraction}")
        if self.fg_weight < 0 or self.fg_threshold <= 0:
            raise ValueError(f"fg_weight must be >= 0 and fg_threshold > 0, got {self.fg_weight}, {self.fg_threshold}")


def resolve_device(name: str) -> torch.device:
    return torch.device(("cuda" if torch.cuda.is_available() else "cpu") if name == "auto" else name)


def foreground_mask(x: torch.Tensor, threshold: float) -> torch.Tensor:
    """(B, 1, H, W) float: 1 where a pixel's colour is farther than `threshold` from its frame's median colour.

    The table fills most of every frame, so its colour is the median; the objects, which are a few pixels of a
    64-px frame and what the policy must see, are far from it. No segmentation is needed, so any dataset works.
    """
    median = x.flatten(2).median(dim=2).values[:, :, None, None]  # (B, 3, 1, 1)
    return ((x - median).norm(dim=1, keepdim=True) > threshold).float()  # (B, 1, H, W)


def recon_loss(x_hat: torch.Tensor, x: torch.Tensor, kind: str, fg_weight: float = 0.0,
               fg_threshold: float = 0.2) -> torch.Tensor:
    """L1 and/or L2 reconstruction loss; with fg_weight, foreground pixels weigh 1 + fg_weight (mean-normalised)."""
    w = 1.0 + fg_weight * foreground_mask(x, fg_threshold) if fg_weight > 0 else torch.ones_like(x[:, :1])
    w = w / w.mean()  # (B, 1, H, W): the loss keeps its scale, only where it looks moves
    loss = x.new_zeros(())
    if "l1" in kind:
        loss = loss + (w * (x_hat - x).abs()).mean()
    if "l2" in kind:
        loss = loss + (w * (x_hat - x) ** 2).mean()
    return loss


def _lr_lambda(cfg: VQTrainConfig):
    def f(step: int) -> float:
        if step < cfg.warmup_steps:
            return (step + 1) / cfg.warmup_steps
        progress = (step - cfg.warmup_steps) / max(1, cfg.steps - cfg.warmup_steps)
        return 0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(1.0, progress)))

    return f


def train_vq(vq_config: VQConfig, cfg: VQTrainConfig, frames: np.ndarray, progress: bool = True) -> VQTokenizer:
    """Train a VQ tokenizer on uint8 frames (N, H, W, 3) already at vq_config.image_size; returns it in eval mode."""
    if frames.ndim != 4 or frames.shape[1:] != (vq_config.image_size, vq_config.image_size, 3):
        raise ValueError(f"expected frames (N, {vq_config.image_size}, {vq_config.image_size}, 3), got {frames.shape}")
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    device = resolve_device(cfg.device)
    vq = VQTokenizer(vq_config).to(device).train()
    opt = torch.optim.AdamW(vq.parameters(), lr=cfg.lr, betas=(0.9, 0.99), weight_decay=0.0)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, _lr_lambda(cfg))
    disc, d_opt = None, None
    if cfg.use_discriminator:
        disc = PatchDiscriminator().to(device)
        d_opt = torch.optim.AdamW(disc.parameters(), lr=cfg.lr, betas=(0.5, 0.9))
    data = torch.from_numpy(frames)
    gen = torch.Generator().manual_seed(cfg.seed)
    bar = tqdm(range(cfg.steps), desc="training VQ", disable=not progress)
    for step in bar:
        x = to_float(data[torch.randint(0, len(data), (cfg.batch_size,), generator=gen)], device)
        x_hat, _, vq_loss = vq(x)
        rec = recon_loss(x_hat, x, cfg.recon_loss, cfg.fg_weight, cfg.fg_threshold)
        loss = rec + vq_loss
        use_gan = disc is not None and step >= cfg.disc_start
        if use_gan:
            loss = loss - cfg.disc_weight * disc(x_hat).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        if use_gan:
            d_loss = F.relu(1 - disc(x)).mean() + F.relu(1 + disc(x_hat.detach())).mean()
            d_opt.zero_grad(set_to_none=True)
            d_loss.backward()
            d_opt.step()
        if step % 25 == 0:
            bar.set_postfix(recon=f"{rec.item():.4f}", vq=f"{vq_loss.item():.4f}")
    return vq.eval()


@torch.no_grad()
def evaluate_vq(vq: VQTokenizer, frames: np.ndarray, batch_size: int = 64) -> dict[str, float]:
    """PSNR (dB, mean over frames), fraction of codebook entries used, code perplexity, encode+decode frames/s."""
    if len(frames) == 0:
        raise ValueError("no frames to evaluate the VQ tokenizer on")
    start = time.perf_counter()
    codes = vq.encode(frames, batch_size=batch_size)  # (N, h, w)
    recon = vq.decode(codes, batch_size=batch_size)  # (N, H, W, 3)
    elapsed = time.perf_counter() - start
    psnr = peak_signal_noise_ratio(
        torch.from_numpy(recon).permute(0, 3, 1, 2).float(), torch.from_numpy(frames).permute(0, 3, 1, 2).float(),
        data_range=255.0, reduction="elementwise_mean", dim=(1, 2, 3),
    )
    counts = torch.bincount(codes.reshape(-1), minlength=vq.codebook_size).double()
    p = counts / counts.sum()
    entropy = -(p[p > 0] * p[p > 0].log()).sum()
    return {
        "psnr": float(psnr),
        "codebook_usage": float((counts > 0).double().mean()),
        "perplexity": float(entropy.exp()),
        "frames": int(len(frames)),
        "frames_per_s": float(len(frames) / elapsed),
    }
