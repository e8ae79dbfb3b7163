"""Sample builders: the VLA and world-model token layouts of DESIGN.md, for training and for inference.

VLA: `bos vla <text> sep bos_state s1..s8 eos_state [boi <view,t-m> eoi]... sep -> [boa a1..a7 eoa] x K eos`
WM:  `bos wm <text> sep [boi <view,t> eoi]... boa a_t eoa sep -> [boi <view,t+1> eoi]... eos`

Images are ordered oldest frame first and, within a frame, in `SampleConfig.views` order. Every builder returns
global ids (from the Vocabulary), labels (IGNORE_INDEX where no loss) and segment ids (constants.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from rynn.constants import (
    IGNORE_INDEX, KIND_VLA, KIND_WM, SEG_ACTION, SEG_PROMPT, SEG_TARGET, VIEWS,
)
from rynn.tokenizers.tokenizer_set import TokenizerSet

Codes = np.ndarray  # local VQ code ids of one frame, (h, w)


@dataclass
class SampleConfig:
    """Layout of the samples: image history M, views, whether the state is given, chunk length K."""

    history: int = 2
    views: tuple[str, ...] = VIEWS
    use_state: bool = True
    chunk: int = 5
    max_text_tokens: int = 48

    def __post_init__(self) -> None:
        self.views = tuple(self.views)
        if self.history < 1 or self.chunk < 1:
            raise ValueError(f"history and chunk must be >= 1, got history={self.history}, chunk={self.chunk}")
        if not self.views or len(set(self.views)) != len(self.views):
            raise ValueError(f"views must be a non-empty tuple of distinct names, got {self.views}")
        if self.max_text_tokens < 1:
            raise ValueError(f"max_text_tokens must be >= 1, got {self.max_text_tokens}")


@dataclass
class Sample:
    """One training sample (all arrays 1-D over tokens unless noted)."""

    input_ids: np.ndarray  # (T,) int64 global ids
    labels: np.ndarray  # (T,) int64: the token where it carries loss, IGNORE_INDEX elsewhere
    segment_ids: np.ndarray  # (T,) int64
    kind: int  # KIND_VLA or KIND_WM
    actions: np.ndarray  # (K, A) float32 normalised chunk actions (zeros for WM)
    action_mask: np.ndarray  # (K,) bool: real chunk steps (all False for WM)


@dataclass
class VLAPrompt:
    """A VLA prompt followed by K chunk templates, ready for parallel decoding.

    `input_ids` holds placeholder action tokens at `action_positions` (K, A); the mask makes step j blind to
    steps < j, so pass d can predict dimension d of all K steps at once from the logits at positions - 1.
    """

    input_ids: np.ndarray  # (T,) global ids
    segment_ids: np.ndarray  # (T,)
    prompt_len: int  # tokens before the first boa (what the continuous head reads)
    action_positions: np.ndarray  # (K, A) int64 indices into input_ids


@dataclass
class WMPrompt:
    """A world-model prompt and the layout of its target: boi / eoi framing and where each view's codes go."""

    input_ids: np.ndarray  # (P,) prompt ids
    segment_ids: np.ndarray  # (P,)
    target_ids: np.ndarray  # (L,) target template: [boi <codes> eoi]... eos, codes as placeholders
    target_segment_ids: np.ndarray  # (L,)
    code_positions: np.ndarray  # (V, h*w) int64 indices into target_ids, views in config order


class _Seq:
    """Accumulates (ids, segment ids, labels) pieces and concatenates them once."""

    def __init__(self) -> None:
        self.ids: list[np.ndarray] = []
        self.segs: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        self.length = 0

    def add(self, ids, seg: int, loss: bool | np.ndarray = False) -> int:
        """Append ids with one segment id; `loss` (bool or per-token bool) puts them in the labels. Returns start."""
        ids = np.atleast_1d(np.asarray(ids, np.int64))
        start = self.length
        self.ids.append(ids)
        self.segs.append(np.full(len(ids), seg, np.int64))
        self.labels.append(np.where(np.broadcast_to(loss, ids.shape), ids, IGNORE_INDEX))
        self.length += len(ids)
        return start

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.concatenate(self.ids), np.concatenate(self.segs), np.concatenate(self.labels)


class SampleBuilder:
    """Builds VLA and world-model samples (and inference prompts) from text, raw state/actions and VQ codes."""

    def __init__(self, tokenizers: TokenizerSet, config: SampleConfig | None = None):
        # Only the small parts are kept (not the VQ weights), so that datasets holding a builder pickle cheaply.
        self.vocab = tokenizers.vocab
        self.text = tokenizers.text
        self.state_action = tokenizers.state_action
        self.tokenizer_fingerprint = tokenizers.fingerprint()
        self.config = config or SampleConfig()
        self.grid = tokenizers.vq.config.grid
        self.action_dim = tokenizers.state_action.dim("action")
        self._text_cache: dict[str, np.ndarray] = {}
        self._sp = {name: self.vocab.special(name) for name in self.vocab.specials}

    # ---- pieces -------------------------------------------------------------------------------------------
    def text_ids(self, text: str) -> np.ndarray:
        """Global ids of a task string (cached); raises TextTooLongError beyond max_text_tokens (or the text
        tokenizer's own max_tokens, whichever is smaller)."""
        if text not in self._text_cache:
            limit = min(self.config.max_text_tokens, self.text.config.max_tokens)
            local = self.text.encode(text, max_tokens=limit)
            self._text_cache[text] = np.asarray(self.vocab.to_global("text", np.asarray(local, np.int64)))
        return self._text_cache[text]

    def image_ids(self, codes: Codes) -> np.ndarray:
        """Global ids of one frame's codes (h, w), row-major."""
        codes = np.asarray(codes)
        if codes.shape != (self.grid, self.grid):
            raise ValueError(f"expected image codes of shape ({self.grid}, {self.grid}), got {codes.shape}")
        return self.vocab.to_global("image", codes.reshape(-1).astype(np.int64))  # (h*w,)

    def _add_header(self, seq: _Seq, marker: str, text: str) -> None:
        seq.add([self._sp["bos"], self._sp[marker]], SEG_PROMPT)
        seq.add(self.text_ids(text), SEG_PROMPT)
        seq.add(self._sp["sep"], SEG_PROMPT)

    def _add_frames(self, seq: _Seq, frames: list[Mapping[str, Codes]], seg: int, loss: bool) -> list[int]:
        """Append [boi codes eoi] per frame and view; returns the start index of each view's codes."""
        starts = []
        for frame in frames:
            for view in self.config.views:
                if view not in frame:
                    raise KeyError(f"missing image codes for view {view!r}; have {sorted(frame)}")
                seq.add(self._sp["boi"], seg)
                starts.append(seq.add(self.image_ids(frame[view]), seg, loss))
                seq.add(self._sp["eoi"], seg)
        return starts

    def _history_frames(self, images: Mapping[str, np.ndarray]) -> list[dict[str, Codes]]:
        """{view: (M, h, w)} -> M frames, oldest first."""
        m = self.config.history
        for view in self.config.views:
            shape = np.shape(images.get(view))
            if view in images and shape != (m, self.grid, self.grid):
                raise ValueError(f"expected {view} codes of shape ({m}, {self.grid}, {self.grid}), got {shape}")
        return [{v: images[v][i] for v in images} for i in range(m)]

    def _vla_prompt(self, text: str, state: np.ndarray | None, images: Mapping[str, np.ndarray]) -> _Seq:
        seq = _Seq()
        self._add_header(seq, "vla", text)
        if self.config.use_state:
            if state is None:
                raise ValueError("SampleConfig.use_state is True but no state was given")
            bins = self.state_action.encode("state", np.asarray(state))
            seq.add(self._sp["bos_state"], SEG_PROMPT)
            seq.add(self.vocab.to_global("state", bins), SEG_PROMPT)
            seq.add(self._sp["eos_state"], SEG_PROMPT)
        self._add_frames(seq, self._history_frames(images), SEG_PROMPT, loss=False)
        seq.add(self._sp["sep"], SEG_PROMPT)
        return seq

    def _add_action(self, seq: _Seq, bins: np.ndarray, seg: int, loss: bool) -> int:
        """Append `boa a1..aA eoa`; returns the index of a1."""
        seq.add(self._sp["boa"], seg)
        start = seq.add(self.vocab.to_global("action", bins), seg, loss)
        seq.add(self._sp["eoa"], seg)
        return start

    # ---- training samples ---------------------------------------------------------------------------------
    def vla(self, text: str, state: np.ndarray | None, images: Mapping[str, np.ndarray], actions: np.ndarray,
            action_mask: np.ndarray | None = None) -> Sample:
        """VLA sample. images: {view: (M, h, w) codes, oldest first}; actions: raw (K, A); action_mask: (K,) bool."""
        k, a = self.config.chunk, self.action_dim
        actions = np.asarray(actions, np.float32)
        if actions.shape != (k, a):
            raise ValueError(f"expected a chunk of actions of shape ({k}, {a}), got {actions.shape}")
        mask = np.ones(k, bool) if action_mask is None else np.asarray(action_mask, bool)
        if mask.shape != (k,):
            raise ValueError(f"expected action_mask of shape ({k},), got {mask.shape}")
        seq = self._vla_prompt(text, state, images)
        norm = self.state_action.normalize("action", actions)  # (K, A)
        bins = self.state_action.bins_from_normalized(norm)
        for j in range(k):
            self._add_action(seq, bins[j], SEG_ACTION + j, loss=bool(mask[j]))
        seq.add(self._sp["eos"], SEG_TARGET)
        ids, segs, labels = seq.arrays()
        return Sample(ids, labels, segs, KIND_VLA, norm, mask)

    def world_model(self, text: str, images: Mapping[str, Codes], action: np.ndarray,
                    next_images: Mapping[str, Codes]) -> Sample:
        """World-model sample: frame t's codes {view: (h, w)} and raw action a_t (A,) -> frame t+1's codes."""
        seq = self._wm_prompt(text, images, action)
        self._add_frames(seq, [next_images], SEG_TARGET, loss=True)
        seq.add(self._sp["eos"], SEG_TARGET)
        ids, segs, labels = seq.arrays()
        k, a = self.config.chunk, self.action_dim
        return Sample(ids, labels, segs, KIND_WM, np.zeros((k, a), np.float32), np.zeros(k, bool))

    def _wm_prompt(self, text: str, images: Mapping[str, Codes], action: np.ndarray) -> _Seq:
        action = np.asarray(action, np.float32)
        if action.shape != (self.action_dim,):
            raise ValueError(f"expected one action of shape ({self.action_dim},), got {action.shape}")
        seq = _Seq()
        self._add_header(seq, "wm", text)
        self._add_frames(seq, [images], SEG_PROMPT, loss=False)
        self._add_action(seq, self.state_action.encode("action", action), SEG_PROMPT, loss=False)
        seq.add(self._sp["sep"], SEG_PROMPT)
        return seq

    # ---- inference ----------------------------------------------------------------------------------------
    def vla_prompt(self, text: str, state: np.ndarray | None, images: Mapping[str, np.ndarray]) -> VLAPrompt:
        """The VLA prompt plus K chunk templates (placeholder actions) for parallel decoding; no eos."""
        seq = self._vla_prompt(text, state, images)
        prompt_len = seq.length
        placeholder = np.full(self.action_dim, self.state_action.n_bins // 2, np.int64)
        starts = [self._add_action(seq, placeholder, SEG_ACTION + j, loss=False) for j in range(self.config.chunk)]
        ids, segs, _ = seq.arrays()
        positions = np.asarray(starts, np.int64)[:, None] + np.arange(self.action_dim)  # (K, A)
        return VLAPrompt(ids, segs, prompt_len, positions)

    def wm_prompt(self, text: str, images: Mapping[str, Codes], action: np.ndarray) -> WMPrompt:
        """The world-model prompt for frame t's codes and raw action a_t, with the target's layout."""
        ids, segs, _ = self._wm_prompt(text, images, action).arrays()
        blank = {v: np.zeros((self.grid, self.grid), np.int64) for v in self.config.views}
        target = _Seq()
        starts = self._add_frames(target, [blank], SEG_TARGET, loss=False)
        target.add(self._sp["eos"], SEG_TARGET)
        t_ids, t_segs, _ = target.arrays()
        positions = np.asarray(starts, np.int64)[:, None] + np.arange(self.grid * self.grid)  # (V, h*w)
        return WMPrompt(ids, segs, t_ids, t_segs, positions)

    def actions_from_ids(self, global_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Predicted global action ids (K, A) -> (raw actions (K, A), normalised bin centres (K, A))."""
        bins = np.asarray(self.vocab.to_local("action", np.asarray(global_ids, np.int64)))
        norm = self.state_action.normalized_from_bins(bins)
        return self.state_action.unnormalize("action", norm), norm

    def codes_from_ids(self, global_ids: np.ndarray) -> np.ndarray:
        """Predicted global image ids (V, h*w) -> local codes (V, h, w)."""
        local = np.asarray(self.vocab.to_local("image", np.asarray(global_ids, np.int64)))
        return local.reshape(-1, self.grid, self.grid)  # (V, h, w)


def history_indices(t: int, episode_start: int, history: int) -> np.ndarray:
    """Frame indices t-M+1..t (oldest first), clamped at the episode start (the first frame repeats)."""
    return np.maximum(np.arange(t - history + 1, t + 1), episode_start)


def chunk_indices(t: int, episode_end: int, chunk: int) -> tuple[np.ndarray, np.ndarray]:
    """Action indices t..t+K-1 clamped to the episode's last frame (`episode_end` exclusive), and which are real."""
    idx = np.arange(t, t + chunk)
    return np.minimum(idx, episode_end - 1), idx < episode_end
