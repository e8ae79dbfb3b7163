"""WorldModel: a trained RynnModel imagining the next frames of every view, open loop, from its own predictions.

Step t builds the world-model prompt `bos wm <text> sep [boi <view,t> eoi]... boa a_t eoa sep` from frame t's VQ
codes (the observation's at t = 0, the model's own prediction after that) and generates frame t+1's codes for every
view with the KV cache (one token per pass; `boi`/`eoi` framing is forced, codes are sampled inside the image id
range). Decoding is greedy at temperature 0, and deterministic for a given seed otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rynn import decoding as dec
from rynn.constants import ACTION_DIM
from rynn.data.samples import SampleBuilder, SampleConfig
from rynn.loading import load_for_inference
from rynn.model.rynn_model import RynnModel
from rynn.observation import ObservationError, parse_observation
from rynn.tokenizers import TokenizerSet


class WorldModel:
    """A RynnModel plus its tokenizers used as a world model; see the module docstring."""

    def __init__(self, model: RynnModel, tokenizers: TokenizerSet, sample_config: SampleConfig,
                 device: str | torch.device | None = None) -> None:
        self.device = torch.device(device) if device is not None else dec.default_device()
        self.model = model.to(self.device).eval()
        self.tok = tokenizers
        self.tok.vq.to(self.device).eval()
        self.builder = SampleBuilder(tokenizers, sample_config)
        self.views = tuple(sample_config.views)
        self.last_passes = 0

    @classmethod
    def from_pretrained(cls, folder: str | Path, device: str | torch.device | None = None) -> WorldModel:
        """Load a checkpoint folder (model, tokenizers and sample layout)."""
        b = load_for_inference(folder)
        return cls(b.model, b.tokenizers, b.sample_config, device)

    @property
    def image_size(self) -> int:
        """Side of the frames the world model sees and imagines (the VQ tokenizer's image size)."""
        return self.tok.vq.config.image_size

    def encode(self, images: dict[str, np.ndarray]) -> np.ndarray:
        """uint8 images {view: (N, H, W, 3)} of any size -> VQ codes (N, V, h, w) in the model's view order."""
        codes = [self.tok.vq.encode(self.tok.vq.resize(images[v])).numpy() for v in self.views]  # V x (N, h, w)
        return np.stack(codes, axis=1)  # (N, V, h, w)

    def decode(self, codes: np.ndarray) -> np.ndarray:
        """VQ codes (N, V, h, w) -> uint8 frames (N, V, H, W, 3)."""
        n, v = codes.shape[:2]
        frames = self.tok.vq.decode(codes.reshape(n * v, *codes.shape[2:]))  # (N*V, H, W, 3)
        return frames.reshape(n, v, *frames.shape[1:])

    def imagine(self, observation: dict[str, Any], actions: np.ndarray, views: Sequence[str] | None = None,
                temperature: float = 0.0, top_k: int | None = None, seed: int | None = None,
                use_cache: bool = True) -> np.ndarray:
        """Imagined frames uint8 (H, V, h, w, 3) after each of the H raw actions (H, 7), for `views` (default all)."""
        views = self._check_views(views)
        obs = parse_observation(observation, self.views, state_dim=None)
        if obs.batched:
            raise ObservationError(f"imagine takes one observation, got a batch of {obs.batch_size}")
        codes = self.imagine_codes(self.encode(obs.images)[0], obs.tasks[0], actions, temperature, top_k, seed,
                                   use_cache)  # (H, V, h, w)
        frames = self.decode(codes)  # (H, V, h, w, 3)
        return frames[:, [self.views.index(v) for v in views]]

    @torch.no_grad()
    def imagine_codes(self, codes: np.ndarray, task: str, actions: np.ndarray, temperature: float = 0.0,
                      top_k: int | None = None, seed: int | None = None, use_cache: bool = True) -> np.ndarray:
        """From frame codes (V, h, w), predict codes (H, V, h, w) after each action, feeding predictions back."""
        actions = np.asarray(actions, np.float32)
        if actions.ndim != 2 or actions.shape[1] != ACTION_DIM or len(actions) == 0:
            raise ValueError(f"expected actions of shape (H, {ACTION_DIM}) with H >= 1, got {actions.shape}")
        if not np.all(np.isfinite(actions)):
            raise ValueError("expected finite actions, got NaN or inf")
        sampler = dec.Sampler(self.tok.vocab.range("image"), temperature, top_k, self._generator(seed))
        frames, current, self.last_passes = [], np.asarray(codes), 0
        for action in actions:
            current = self._step(current, task, action, sampler, use_cache)  # (V, h, w)
            frames.append(current)
        return np.stack(frames)  # (H, V, h, w)

    def _step(self, codes: np.ndarray, task: str, action: np.ndarray, sampler: dec.Sampler,
              use_cache: bool) -> np.ndarray:
        """Codes (V, h, w) of frame t and action a_t -> predicted codes (V, h, w) of frame t+1."""
        wm = self.builder.wm_prompt(task, {v: codes[i] for i, v in enumerate(self.views)}, action)
        prompts = dec.pad_prompts([(wm.input_ids, wm.segment_ids)], self.tok.vocab.special("pad"), self.device)
        fill = torch.zeros(len(wm.target_ids), dtype=torch.bool)
        fill[torch.from_numpy(wm.code_positions.reshape(-1))] = True
        template = dec.Template(torch.from_numpy(wm.target_ids).to(self.device),
                                torch.from_numpy(wm.target_segment_ids).to(self.device), fill.to(self.device))
        filled, passes = dec.generate_template(self.model, prompts, template, sampler, use_cache)  # (1, T)
        self.last_passes += passes
        ids = filled[0].cpu().numpy()[wm.code_positions]  # (V, h*w)
        return self.builder.codes_from_ids(ids)  # (V, h, w)

    def _generator(self, seed: int | None) -> torch.Generator | None:
        if seed is None:
            return None
        return torch.Generator(device=self.device).manual_seed(int(seed))

    def _check_views(self, views: Sequence[str] | None) -> tuple[str, ...]:
        views = self.views if views is None else tuple(views)
        unknown = [v for v in views if v not in self.views]
        if unknown or not views:
            raise ValueError(f"unknown views {unknown or list(views)}; this world model imagines {list(self.views)}")
        return views
