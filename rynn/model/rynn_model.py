"""RynnModel: one decoder-only backbone over the shared vocabulary, its LM head, and the continuous action head.

`forward(batch) -> (loss, logs)` computes the unified loss
    L = w_action * CE_action + w_img * CE_image + alpha * L1_continuous (+ z_loss * mean(logsumexp^2)),
where CE_action is over the labelled tokens of VLA samples, CE_image over those of world-model samples, and the L1
compares the continuous head's chunk with the true normalised actions.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn
from transformers import PretrainedConfig, PreTrainedModel

from rynn.constants import (
    ACTION_MASK, ACTIONS, IGNORE_INDEX, INPUT_IDS, KIND, KIND_VLA, LABELS, SEG_PROMPT, SEGMENT_IDS,
)
from rynn.model import backbone as bb
from rynn.model.config import RynnConfig
from rynn.model.continuous_head import ContinuousActionHead
from rynn.model.image_embed import ImageEmbedding, image_grid_index
from rynn.model.losses import check_batch, token_losses
from rynn.model.mask import build_attention_mask, build_block_mask
from rynn.model.value_embed import ValueEmbedding


def prompt_prefix(segment_ids: torch.Tensor) -> tuple[torch.Tensor, int]:
    """(prompt mask (B, T), length of the longest prompt prefix): what the continuous head reads."""
    prompt = segment_ids == SEG_PROMPT  # (B, T)
    positions = torch.arange(1, prompt.shape[1] + 1, device=prompt.device)  # (T,)
    return prompt, int((prompt * positions).max())


class RynnModel(nn.Module):
    """The unified VLA + world model. Build with `RynnModel(config)`; reload with `RynnModel.from_pretrained(dir)`."""

    def __init__(self, config: RynnConfig, hf_config: PretrainedConfig | None = None) -> None:
        """hf_config: the backbone's transformers config when rebuilding a saved model (weights loaded after)."""
        super().__init__()
        if config.vocab_size <= 0:
            raise ValueError("RynnConfig.vocab_size is 0: fill it from the Vocabulary (config.with_vocab(len(vocab)))")
        self.config = config
        self.backbone = _make_backbone(config, hf_config)
        self.backbone.config.use_cache = False
        if config.backbone.gradient_checkpointing:
            self.backbone.gradient_checkpointing_enable()
        d_model = self.backbone.config.hidden_size
        config.image_embed.check_filled()
        init_std = float(getattr(self.backbone.config, "initializer_range", 0.02))
        self.image_embed = (ImageEmbedding(config.image_embed, d_model, init_std) if config.image_embed.enabled
                            else None)
        self.value_embed = (ValueEmbedding(config.value_embed, d_model, init_std) if config.value_embed.enabled
                            else None)
        self.action_head = (
            ContinuousActionHead(config.head, d_model, config.chunk_size, config.action_dim)
            if config.head.enabled
            else None
        )
        # Lets FSDP auto-wrap the backbone's decoder blocks (only classes present: accelerate refuses absent ones).
        present = {type(m).__name__ for m in self.modules()}
        self._no_split_modules = sorted(set(getattr(self.backbone, "_no_split_modules", None) or []) & present)

    # ----- building blocks, also used by the policy and the world model -----

    def attention_mask(self, segment_ids: torch.Tensor):
        """The action-attention mask: a float additive (B, 1, T, T) in the dtype attention will compute in, or
        under flex_attention a BlockMask over the segment ids (no T x T tensor)."""
        if self.config.backbone.attn_implementation == "flex_attention":
            if segment_ids.device.type != "cuda":
                raise RuntimeError(
                    f"backbone.attn_implementation 'flex_attention' needs a CUDA device, got {segment_ids.device}: "
                    "transformers compiles the kernel, and torch's compiled CPU kernel aborts here; use 'sdpa' on CPU")
            return build_block_mask(segment_ids, self.config.action_attention)
        return build_attention_mask(segment_ids, self._compute_dtype(segment_ids.device),
                                    self.config.action_attention)

    def embed(self, ids: torch.Tensor, pos: torch.Tensor | None = None, past_ids: torch.Tensor | None = None,
              past_pos: torch.Tensor | None = None) -> torch.Tensor:
        """Input embeddings (B, q, D) of tokens ids (B, q) at positions pos (default 0..q-1); with a KV cache,
        past_ids/past_pos (B, L) are the tokens already fed (an image token's grid place can depend on them)."""
        emb = self.backbone.get_input_embeddings()(ids)  # (B, q, D)
        if self.value_embed is not None:
            emb = self.value_embed(ids, emb)
        if self.image_embed is None:
            return emb
        if pos is None:
            pos = torch.arange(ids.shape[1], device=ids.device).expand_as(ids)
        all_ids, all_pos = ids, pos
        if past_ids is not None and past_ids.shape[1]:
            all_ids, all_pos = torch.cat([past_ids, ids], dim=1), torch.cat([past_pos, pos], dim=1)
        grid = image_grid_index(all_ids, all_pos, self.config.image_embed.boi_id)[:, -ids.shape[1]:]  # (B, q)
        return self.image_embed(ids, emb, grid)

    @torch.no_grad()
    def set_codebook(self, vectors: torch.Tensor) -> None:
        """Give the image embedding the VQ's code vectors (n_codes, code_dim); a no-op without `codebook`."""
        if self.image_embed is not None and self.config.image_embed.codebook:
            self.image_embed.set_codebook(vectors)

    def hidden_states(self, input_ids: torch.Tensor, segment_ids: torch.Tensor) -> torch.Tensor:
        """Last-layer hidden states (B, T, D) of the backbone under the action-attention mask."""
        out = self.backbone.get_decoder()(
            inputs_embeds=self.embed(input_ids), attention_mask=self.attention_mask(segment_ids), use_cache=False
        )
        return out.last_hidden_state  # (B, T, D)

    def logits(self, hidden: torch.Tensor) -> torch.Tensor:
        """LM-head logits (..., V) of hidden states (..., D): the discrete head."""
        return self.backbone.get_output_embeddings()(hidden)

    def continuous_actions(self, hidden: torch.Tensor, segment_ids: torch.Tensor) -> torch.Tensor:
        """Continuous head: a normalised action chunk (B, K, A) from the hidden states of the prompt tokens."""
        if self.action_head is None:
            raise RuntimeError("this model has no continuous action head (config.head.enabled is False)")
        prompt, p = prompt_prefix(segment_ids)
        return self.action_head(hidden[:, :p], prompt[:, :p])  # (B, K, A)

    # ----- training -----

    def forward(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, float]]:
        """The unified loss of a collated batch (docs/CONTRACTS.md) and its separate terms as floats."""
        cfg = self.config
        check_batch(batch, cfg.vocab_size, cfg.chunk_size, cfg.action_dim)
        hidden = self.hidden_states(batch[INPUT_IDS], batch[SEGMENT_IDS])  # (B, T, D)
        terms = self._discrete_terms(hidden, batch)
        loss = cfg.loss.w_action * terms["action_ce"] + cfg.loss.w_img * terms["image_ce"]
        if cfg.loss.z_loss > 0:
            loss = loss + cfg.loss.z_loss * terms["z"]
        if self.action_head is not None:
            # The head runs on the policy samples only (on the first row when there are none, its L1 then a
            # zero that keeps every parameter in the graph, as DDP wants).
            rows = (batch[KIND] == KIND_VLA).nonzero().squeeze(1)  # (B_vla,)
            rows = rows if len(rows) else torch.zeros(1, dtype=torch.long, device=hidden.device)
            prompt, p = prompt_prefix(batch[SEGMENT_IDS][rows])
            step_mask = batch[ACTION_MASK][rows] & (batch[KIND][rows] == KIND_VLA)[:, None]  # (B_vla, K)
            head_loss, head_terms = self.action_head.loss(hidden[rows][:, :p], prompt[:, :p], batch[ACTIONS][rows],
                                                          step_mask)
            terms.update(head_terms)
            loss = loss + cfg.loss.alpha * head_loss
        names = ["acc/action_token" if k == "action_acc" else f"loss/{k}" for k in terms] + ["loss/total"]
        values = torch.stack([v.detach().float() for v in [*terms.values(), loss]]).tolist()  # one device sync
        return loss, dict(zip(names, values, strict=True))

    def _discrete_terms(self, hidden: torch.Tensor, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """CE terms at labelled positions only (logits are never built for the whole sequence)."""
        labels = batch[LABELS][:, 1:]  # (B, T-1): position t predicts token t+1
        selected = labels != IGNORE_INDEX  # (B, T-1)
        logits = self.logits(hidden[:, :-1][selected])  # (N, V)
        is_vla = (batch[KIND] == KIND_VLA)[:, None].expand_as(selected)[selected]  # (N,)
        return token_losses(logits, labels[selected], is_vla)

    def _compute_dtype(self, device: torch.device) -> torch.dtype:
        if torch.is_autocast_enabled(device.type):
            return torch.get_autocast_dtype(device.type)
        return self.backbone.get_input_embeddings().weight.dtype

    # ----- persistence (rynn/model/pretrained.py) -----

    def save_pretrained(self, folder: str | Path, tokenizers=None, state_dict: dict | None = None) -> Path:
        """Write config.json, backbone/config.json, model.safetensors (+ tokenizers/ and vocab.json)."""
        from rynn.model.pretrained import save_pretrained

        return save_pretrained(self, folder, tokenizers, state_dict)

    @classmethod
    def from_pretrained(cls, folder: str | Path) -> RynnModel:
        """Rebuild from a folder written by save_pretrained; refuses a vocabulary/tokenizer mismatch."""
        from rynn.model.pretrained import load_pretrained

        return load_pretrained(folder)[0]


def _make_backbone(config: RynnConfig, hf_config: PretrainedConfig | None) -> PreTrainedModel:
    """The backbone from a saved transformers config, a local pretrained folder, or the config's sizes."""
    attn = config.backbone.attn_implementation
    if hf_config is not None:
        return bb.build_backbone(hf_config, attn)
    if config.backbone.kind == "pretrained":
        return bb.load_pretrained_backbone(config.backbone.pretrained_path, config.vocab_size, attn)
    return bb.build_backbone(bb.backbone_hf_config(config.backbone, config.vocab_size), attn)
