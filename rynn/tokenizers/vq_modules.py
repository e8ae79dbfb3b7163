"""Convolutional building blocks of the VQ autoencoder: encoder, decoder and an optional patch discriminator."""

from __future__ import annotations

import math

import torch
from torch import nn


def _norm(channels: int) -> nn.GroupNorm:
    return nn.GroupNorm(math.gcd(8, channels), channels)


class ResBlock(nn.Module):
    """Pre-norm residual block: (GroupNorm, SiLU, conv3x3) x 2 plus a 1x1 skip when the width changes."""

    def __init__(self, c_in: int, c_out: int):
        super().__init__()
        self.body = nn.Sequential(
            _norm(c_in), nn.SiLU(), nn.Conv2d(c_in, c_out, 3, padding=1),
            _norm(c_out), nn.SiLU(), nn.Conv2d(c_out, c_out, 3, padding=1),
        )
        self.skip = nn.Identity() if c_in == c_out else nn.Conv2d(c_in, c_out, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.skip(x) + self.body(x)


class Encoder(nn.Module):
    """(B, 3, H, W) in [-1, 1] -> (B, code_dim, H/f, W/f), with one stride-2 conv per entry of channels[1:]."""

    def __init__(self, channels: tuple[int, ...], code_dim: int, num_res_blocks: int):
        super().__init__()
        layers: list[nn.Module] = [nn.Conv2d(3, channels[0], 3, padding=1)]
        for c_in, c_out in zip(channels[:-1], channels[1:], strict=True):
            layers += [ResBlock(c_in, c_in) for _ in range(num_res_blocks)]
            layers.append(nn.Conv2d(c_in, c_out, 4, stride=2, padding=1))
        layers += [ResBlock(channels[-1], channels[-1]) for _ in range(num_res_blocks)]
        layers += [_norm(channels[-1]), nn.SiLU(), nn.Conv2d(channels[-1], code_dim, 1)]
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class Decoder(nn.Module):
    """(B, code_dim, h, w) -> (B, 3, h*f, w*f), mirroring the encoder with nearest upsampling + conv."""

    def __init__(self, channels: tuple[int, ...], code_dim: int, num_res_blocks: int):
        super().__init__()
        rev = tuple(reversed(channels))
        layers: list[nn.Module] = [nn.Conv2d(code_dim, rev[0], 3, padding=1)]
        layers += [ResBlock(rev[0], rev[0]) for _ in range(num_res_blocks)]
        for c_in, c_out in zip(rev[:-1], rev[1:], strict=True):
            layers += [nn.Upsample(scale_factor=2, mode="nearest"), nn.Conv2d(c_in, c_out, 3, padding=1)]
            layers += [ResBlock(c_out, c_out) for _ in range(num_res_blocks)]
        layers += [_norm(rev[-1]), nn.SiLU(), nn.Conv2d(rev[-1], 3, 3, padding=1)]
        self.net = nn.Sequential(*layers)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.net(z)


class PatchDiscriminator(nn.Module):
    """PatchGAN discriminator: (B, 3, H, W) -> (B, 1, H/8, W/8) real/fake logits (used only in training)."""

    def __init__(self, width: int = 64, layers: int = 3):
        super().__init__()
        mods: list[nn.Module] = [nn.Conv2d(3, width, 4, stride=2, padding=1), nn.LeakyReLU(0.2)]
        c = width
        for _ in range(layers - 1):
            mods += [nn.Conv2d(c, c * 2, 4, stride=2, padding=1), _norm(c * 2), nn.LeakyReLU(0.2)]
            c *= 2
        mods.append(nn.Conv2d(c, 1, 3, padding=1))
        self.net = nn.Sequential(*mods)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)
