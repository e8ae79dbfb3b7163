"""Visual meaning for image tokens: the VQ codebook vector of each code and its 2-D place in the code grid.

A plain token embedding starts every image code as a random vector of an arbitrary id, and the flattened grid
gives it only a 1-D position, so the backbone must learn from scratch what each code looks like and where it
is. With `codebook`, an image token's input embedding also holds a learned projection of its (frozen) VQ
codebook vector, so codes that look alike start alike; with `pos2d` it holds a row and a column embedding.
"""

from __future__ import annotations

import torch
from torch import nn

from rynn.model.config import ImageEmbedConfig


def image_grid_index(ids: torch.Tensor, pos: torch.Tensor, boi_id: int) -> torch.Tensor:
    """Index (B, T) of every token within the image that follows the latest `boi` (0 for the first code).

    Computed from positions, not sequence indices, so a KV-cached decoder that feeds a right-padded prompt and
    then its template gets the same indices as the training layout. Tokens before any boi get negative values.
    """
    boi_pos = torch.where(ids == boi_id, pos, torch.full_like(pos, -(1 << 30)))  # (B, T)
    return pos - torch.cummax(boi_pos, dim=1).values - 1  # (B, T)


class ImageEmbedding(nn.Module):
    """Adds the projected codebook vector and/or the 2-D position embedding to image tokens' embeddings."""

    def __init__(self, cfg: ImageEmbedConfig, d_model: int, init_std: float = 0.02) -> None:
        """init_std: the std of the backbone's token embeddings; each image term starts at that scale, with no
        bias (a bias shared by every image token would swamp their differences at init)."""
        super().__init__()
        self.cfg = cfg
        self.start, self.stop = cfg.image_range
        n = self.stop - self.start
        if cfg.codebook:
            self.register_buffer("codebook", torch.zeros(n, cfg.code_dim))  # (n, code_dim), set by set_codebook
            self.norm = nn.LayerNorm(cfg.code_dim)
            self.proj = nn.Linear(cfg.code_dim, d_model, bias=False)
            nn.init.normal_(self.proj.weight, std=init_std / cfg.code_dim ** 0.5)  # LN'd input: unit variance
        if cfg.pos2d:
            self.row = nn.Embedding(cfg.grid, d_model)
            self.col = nn.Embedding(cfg.grid, d_model)
            for e in (self.row, self.col):
                nn.init.normal_(e.weight, std=init_std)

    @torch.no_grad()
    def set_codebook(self, vectors: torch.Tensor) -> None:
        """Copy the VQ's code vectors (n, code_dim), in local code order."""
        if tuple(vectors.shape) != tuple(self.codebook.shape):
            raise ValueError(f"expected codebook vectors of shape {tuple(self.codebook.shape)}, "
                             f"got {tuple(vectors.shape)}")
        self.codebook.copy_(vectors.to(self.codebook.dtype))

    def forward(self, ids: torch.Tensor, embeds: torch.Tensor, grid_index: torch.Tensor) -> torch.Tensor:
        """ids (B, T), token embeddings (B, T, D), grid_index (B, T) -> embeddings with the image terms added."""
        is_img = (ids >= self.start) & (ids < self.stop)  # (B, T)
        extra = torch.zeros_like(embeds)
        if self.cfg.codebook:
            local = (ids - self.start).clamp(0, self.stop - self.start - 1)  # (B, T)
            extra = extra + self.proj(self.norm(self.codebook[local])).to(embeds.dtype)
        if self.cfg.pos2d:
            g = self.cfg.grid
            cell = grid_index.clamp(0, g * g - 1)  # (B, T)
            extra = extra + (self.row(cell // g) + self.col(cell % g)).to(embeds.dtype)
        return embeds + extra * is_img[..., None].to(embeds.dtype)  # (B, T, D)


def with_tokenizer_layout(config, tokenizers):
    """`config` (a RynnConfig) with its image_embed and value_embed layouts filled from a TokenizerSet."""
    vq, vocab = tokenizers.vq, tokenizers.vocab
    config = config.with_image_layout(vq.config.code_dim, vq.config.grid, vocab.range("image"), vocab.special("boi"))
    return config.with_value_layout(vocab.range("state"), vocab.range("action"))


@torch.no_grad()
def codebook_vectors(vq) -> torch.Tensor:
    """The code vectors (n_codes, code_dim) a VQTokenizer's decoder sees for codes 0..n-1."""
    codes = torch.arange(vq.codebook_size, device=vq.device)[None]  # (1, n)
    return vq.quantizer.get_output_from_indices(codes)[0].float().cpu()  # (n, code_dim)
