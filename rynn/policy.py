"""RynnPolicy: a trained RynnModel acting in the suite (reset / select_action / predict_action_chunk).

The policy keeps the last M frames of every view (VQ-encoded with the checkpoint's own tokenizer, each frame once),
builds the VLA prompt with the checkpoint's own SampleBuilder layout, predicts a K-step chunk with the continuous
head (one forward pass), the discrete head (KV cache, all K steps in parallel: A passes) or both (`hybrid`: some
dimensions from each), in a mode per instruction where `task_modes` gives one. It un-normalises the chunk with the
checkpoint's own statistics and serves it from an action queue: the whole chunk open loop, or the first
`n_action_steps` actions before re-planning. Observations may carry a leading batch dimension (several envs).
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rynn import decoding as dec
from rynn.constants import GRIPPER, GRIPPER_CLOSED, GRIPPER_OPEN, parse_action_dims
from rynn.data.samples import SampleBuilder, SampleConfig, VLAPrompt
from rynn.loading import load_for_inference
from rynn.model.rynn_model import RynnModel
from rynn.observation import Observation, ObservationError, parse_observation
from rynn.tokenizers import TokenizerSet

MODES = ("continuous", "discrete", "hybrid")
HYBRID_DISCRETE_DIMS = (2, GRIPPER)  # z (the descent and the lift) and the gripper: docs/RESULTS.md section 20
DECODINGS = ("auto", "parallel", "sequential", "uncached")


@dataclass
class PolicyConfig:
    """How the policy acts.

    mode: `continuous` (the regression head), `discrete` (the LM head over action bins) or `hybrid` (both heads
        on the same prompt: the dimensions in `discrete_dims` from the discrete head, the rest from the continuous).
    discrete_dims: of `hybrid`, the action dimensions taken from the discrete head (a list or "2,6"); default z
        and the gripper, which a regression head follows less closely (docs/RESULTS.md section 19).
    task_modes: a mode per instruction ({instruction: mode}, or the path of a JSON file holding one, as
        `rynn-pick-heads` writes); an instruction it does not list uses `mode`. The heads of one backbone solve
        different tasks (docs/RESULTS.md section 23), so a choice made on other episodes can take each task's best.
        A value may also be a mapping, {"mode": mode, option: value, ...}, of this config's other options
        (`TASK_OPTIONS`) for that instruction's episodes, such as `temporal_ensemble` for the regression head
        alone (docs/RESULTS.md section 31).
    n_action_steps: actions executed from each chunk before re-planning; None executes the whole chunk open loop.
    decoding: discrete decoding, `parallel` (A passes per chunk, KV cache), `sequential` (K * A one-token passes with
        the KV cache) or `uncached` (K * A full-sequence forwards, the reference); the last two are for comparison.
        `auto` is parallel for a model trained with the action-attention mask and sequential for one without.
    temperature / top_k: discrete sampling inside the action bins (temperature 0 is greedy).
    binarize_gripper: snap the gripper action (the last dimension) to -1 (open) or +1 (closed) at 0, as LIBERO
        policies do. The suite's experts only ever command -1 or +1, and the env closes the fingers linearly in
        between, so a regression head's hedged 0.2 would half-close them.
    exact_zero: decode the action bin that holds 0 as exactly 0 (in the discrete head and in the continuous head's
        binned dimensions), not as the bin's centre. The experts hold most motion dimensions at exactly 0, and the
        centre misses it by up to half a bin on every step: on goal, 0.0024 rad of yaw a step, which the env
        composes onto its target, so the wrist turns about 0.7 rad over a 300-step episode (docs/RESULTS.md
        section 29).
    temporal_ensemble: ACT's temporal ensembling (Zhao et al. 2023, Algorithm 2; LeRobot's ACTTemporalEnsembler):
        a fresh chunk every step, and the executed action the weighted mean of every chunk's prediction for this
        step, weights exp(-coeff * i) with i = 0 the oldest (ACT uses 0.01). None (default) executes chunks as
        `n_action_steps` says. It re-plans every step, so `n_action_steps` must be unset or 1.
    """

    mode: str = "continuous"
    discrete_dims: tuple[int, ...] | str = HYBRID_DISCRETE_DIMS
    task_modes: Mapping[str, str | Mapping[str, Any]] | str | Path | None = None
    n_action_steps: int | None = None
    decoding: str = "auto"
    temperature: float = 0.0
    top_k: int | None = None
    binarize_gripper: bool = False
    exact_zero: bool = False
    temporal_ensemble: float | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"policy mode must be one of {MODES}, got {self.mode!r}")
        self.discrete_dims = parse_action_dims(self.discrete_dims, "discrete_dims")
        self.task_modes = read_task_modes(self.task_modes)
        if self.decoding not in DECODINGS:
            raise ValueError(f"policy decoding must be one of {DECODINGS}, got {self.decoding!r}")
        if self.n_action_steps is not None and self.n_action_steps < 1:
            raise ValueError(f"n_action_steps must be >= 1 or None (whole chunk), got {self.n_action_steps}")
        if self.temporal_ensemble is not None and (self.n_action_steps or 1) != 1:
            raise ValueError(f"temporal_ensemble re-plans every step, so n_action_steps must be unset or 1, got "
                             f"{self.n_action_steps}")
        if self.temperature < 0:
            raise ValueError(f"temperature must be >= 0, got {self.temperature}")
        if self.top_k is not None and self.top_k < 1:
            raise ValueError(f"top_k must be >= 1 or None, got {self.top_k}")

        for instruction in self.task_modes or {}:
            try:
                self.for_task(instruction)  # every instruction's options are checked as this config's are
            except ValueError as err:
                raise ValueError(f"task_modes[{instruction!r}]: {err}") from None

    @property
    def modes(self) -> set[str]:
        """Every mode this policy may act in."""
        return {self.mode, *(self.mode_of(t) for t in self.task_modes or {})}

    def mode_of(self, instruction: str) -> str:
        """The mode an instruction is acted on in."""
        return self.for_task(instruction).mode

    def for_task(self, instruction: str | None) -> PolicyConfig:
        """The config an instruction's episodes act under: this one, with its `task_modes` entry applied (None: an
        instruction it does not list)."""
        entry = (self.task_modes or {}).get(instruction, self.mode) if instruction is not None else self.mode
        options = {"mode": entry} if isinstance(entry, str) else dict(entry)
        return replace(self, task_modes=None, **options)  # not cached: the config stays a plain, mutable record

    def for_tasks(self, instructions: Sequence[str]) -> PolicyConfig:
        """The config a batch of environments acts under; they may differ in their mode alone (each row's own)."""
        first, *rest = (self.for_task(t) for t in dict.fromkeys(instructions))
        for other in rest:
            if replace(other, mode=first.mode) != first:
                raise ObservationError(f"the environments of one batch must share their policy options besides the "
                                       f"mode; got {first} and {other} (task_modes)")
        return first


TASK_MODES_KEY = "task_modes"  # a file's {instruction: mode} sits under this key (rynn.eval.pick_heads writes more)
TASK_OPTIONS = tuple(f.name for f in fields(PolicyConfig) if f.name != "task_modes")  # a task_modes entry may set


def read_task_modes(value: Mapping[str, Any] | str | Path | None) -> dict[str, str | dict[str, Any]] | None:
    """{instruction: mode or {"mode": mode, option: value}} from a mapping or a JSON file (the mapping itself, or
    one under "task_modes")."""
    if value is None:
        return None
    if isinstance(value, (str, Path)):
        path = Path(value)
        try:
            value = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise ValueError(f"task_modes: cannot read {str(path)!r} as a JSON file of {{instruction: mode}}: "
                             f"{err}") from None
        if isinstance(value, dict) and TASK_MODES_KEY in value:
            value = value[TASK_MODES_KEY]
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ValueError(f"task_modes must map instructions (str) to modes, got {value!r}")
    out: dict[str, str | dict[str, Any]] = {}
    for instruction, entry in value.items():
        if isinstance(entry, Mapping):
            unknown = sorted(set(entry) - set(TASK_OPTIONS))
            if unknown or "mode" not in entry:
                raise ValueError(f"task_modes[{instruction!r}]: a mapping needs a 'mode' and may set only "
                                 f"{TASK_OPTIONS}; got {dict(entry)!r}")
            entry = dict(entry)
        if (entry["mode"] if isinstance(entry, dict) else entry) not in MODES:
            raise ValueError(f"task_modes: every mode must be one of {MODES}, got {instruction!r}: {entry!r}")
        out[instruction] = entry
    return out


class FrameHistory:
    """The last M frames of every view per environment, oldest first (the first frame repeats at an episode start).

    Frames are stored raw and VQ-encoded lazily, once, when a prediction needs them: with K > M most frames of an
    open-loop chunk are never encoded at all.
    """

    def __init__(self, history: int, encode: Callable[[np.ndarray], np.ndarray]) -> None:
        self.history, self.encode = history, encode  # encode: uint8 (N, H, W, 3) -> codes (N, h, w)
        self.frames: deque[dict[str, np.ndarray]] = deque(maxlen=history)  # view -> (B, H, W, 3) images
        self.codes: deque[dict[str, np.ndarray] | None] = deque(maxlen=history)  # view -> (B, h, w) codes

    def push(self, images: dict[str, np.ndarray]) -> None:
        self.frames.append(images)
        self.codes.append(None)

    def stacked(self, views: Sequence[str]) -> dict[str, np.ndarray]:
        """{view: codes (B, M, h, w)}, padded at the front with the oldest frame; encodes what is missing at once."""
        missing = [i for i, c in enumerate(self.codes) if c is None]
        if missing:
            raw = np.concatenate([self.frames[i][v] for i in missing for v in views])  # (n*V*B, H, W, 3)
            flat = self.encode(raw)  # (n*V*B, h, w)
            codes = flat.reshape(len(missing), len(views), -1, *flat.shape[1:])  # (n, V, B, h, w)
            for j, i in enumerate(missing):
                self.codes[i] = {v: codes[j, k] for k, v in enumerate(views)}
        frames = list(self.codes)
        frames = [frames[0]] * (self.history - len(frames)) + frames
        return {v: np.stack([f[v] for f in frames], axis=1) for v in views}  # view -> (B, M, h, w)


class RynnPolicy:
    """A RynnModel plus its tokenizers acting as a policy; see the module docstring."""

    def __init__(self, model: RynnModel, tokenizers: TokenizerSet, sample_config: SampleConfig,
                 config: PolicyConfig | None = None, device: str | torch.device | None = None) -> None:
        self.device = torch.device(device) if device is not None else dec.default_device()
        self.model = model.to(self.device).eval()
        self.tok = tokenizers
        self.tok.vq.to(self.device).eval()
        self.config = config or PolicyConfig()
        if self.config.modes != {"discrete"} and model.action_head is None:
            raise ValueError(f"mode {sorted(self.config.modes - {'discrete'})[0]!r} needs a checkpoint with a "
                             "continuous head (config.head.enabled)")
        self.builder = SampleBuilder(tokenizers, sample_config)
        steps = max((self.config.for_task(t).n_action_steps or 0) for t in [*(self.config.task_modes or {}), None])
        if steps > sample_config.chunk:
            raise ValueError(f"n_action_steps ({steps}) exceeds the chunk size K ({sample_config.chunk}) of this "
                             "checkpoint")
        self.num_chunks_predicted = 0  # read by the evaluation harness (rynn.eval.policies.CHUNK_COUNTER_ATTR)
        self.last_decode_passes = 0
        self._generator = torch.Generator(device=self.device)
        self.reset()

    @classmethod
    def from_pretrained(cls, folder: str | Path, mode: str = "continuous", device: str | torch.device | None = None,
                        **config: Any) -> RynnPolicy:
        """Load a checkpoint folder (model, tokenizers, statistics, sample layout); `config` goes to PolicyConfig."""
        b = load_for_inference(folder)
        return cls(b.model, b.tokenizers, b.sample_config, PolicyConfig(mode=mode, **config), device)

    # ----- the policy contract -----

    def reset(self) -> None:
        """Forget the image history and the queued actions (call at every episode start)."""
        self._history = FrameHistory(self.builder.config.history, self._encode)
        self._queue: deque[np.ndarray] = deque()
        self._batch: int | None = None
        self._ensembler = None  # built at an episode's first step, when its instruction says whether it ensembles
        self._active = self.config.for_task(None)  # the options of the observed instructions (config.for_tasks)

    def seed(self, seed: int) -> None:
        """Seed the sampler (only used when temperature > 0)."""
        self._generator.manual_seed(int(seed))

    @property
    def chunk_size(self) -> int:
        return self.builder.config.chunk

    def select_action(self, observation: dict[str, Any]) -> np.ndarray:
        """The next action (7,) (or (B, 7) for a batched observation), re-planning when the queue is empty."""
        obs = self._observe(observation)
        if self._active.temporal_ensemble is not None and self._ensembler is None:
            from lerobot.policies.act.modeling_act import ACTTemporalEnsembler

            self._ensembler = ACTTemporalEnsembler(float(self._active.temporal_ensemble), self.chunk_size)
        if self._active.temporal_ensemble is not None:  # a chunk every step, averaged with earlier chunks' predictions
            action = self._ensembler.update(torch.from_numpy(self._predict(obs))).numpy()  # (B, A)
            action = self._finish(action)  # an averaged snapped gripper is snapped again
            return action if obs.batched else action[0]
        if not self._queue:
            chunk = self._predict(obs)  # (B, K, A)
            n = self._active.n_action_steps or self.chunk_size
            self._queue.extend(chunk[:, i] for i in range(n))
        action = self._queue.popleft()  # (B, A)
        return action if obs.batched else action[0]

    def predict_action_chunk(self, observation: dict[str, Any]) -> np.ndarray:
        """A fresh chunk of raw actions (K, 7) (or (B, K, 7)); the observation counts as the next time step."""
        obs = self._observe(observation)
        chunk = self._predict(obs)
        return chunk if obs.batched else chunk[0]

    def tokenize(self, observation: dict[str, Any]) -> tuple[dec.PromptBatch, dec.Template]:
        """Observe (as the next time step) and return the batched VLA prompts and their chunk template."""
        obs = self._observe(observation)
        return dec.vla_batch(self._prompts(obs), self.tok.vocab.special("pad"), self.device)

    # ----- internals -----

    def _encode(self, images: np.ndarray) -> np.ndarray:
        """uint8 images (N, S, S, 3) at the tokenizer's size -> VQ codes (N, h, w) of the checkpoint's tokenizer."""
        return self.tok.vq.encode(images).numpy()

    def _observe(self, observation: dict[str, Any]) -> Observation:
        """Validate the observation and push its frame into the history."""
        state_dim = self.tok.state_action.dim("state") if self.builder.config.use_state else None
        obs = parse_observation(observation, self.builder.config.views, state_dim)
        if self._batch is not None and obs.batch_size != self._batch:
            raise ObservationError(f"observation batch size changed from {self._batch} to {obs.batch_size} without "
                                   "reset()")
        self._batch = obs.batch_size
        self._active = self.config.for_tasks(obs.tasks)
        self._history.push({v: self.tok.vq.resize(images) for v, images in obs.images.items()})  # (B, S, S, 3)
        return obs

    def _prompts(self, obs: Observation) -> list[VLAPrompt]:
        """One VLAPrompt per environment."""
        views = self.builder.config.views
        stacked = self._history.stacked(views)  # view -> (B, M, h, w)
        states = obs.state if obs.state is not None else [None] * obs.batch_size
        return [self.builder.vla_prompt(obs.tasks[b], states[b], {v: stacked[v][b] for v in views})
                for b in range(obs.batch_size)]

    @torch.no_grad()
    def _predict(self, obs: Observation) -> np.ndarray:
        """Raw actions (B, K, A) for the current history."""
        prompts, template = dec.vla_batch(self._prompts(obs), self.tok.vocab.special("pad"), self.device)
        self.num_chunks_predicted += 1
        modes = [self.config.mode_of(t) for t in obs.tasks]
        if len(set(modes)) == 1:
            return self._finish(self._chunk(prompts, template, modes[0]))
        actions, passes = None, 0  # environments with different modes: each mode's chunk for its own rows
        for mode in sorted(set(modes)):
            chunk = self._chunk(prompts, template, mode)
            actions = chunk if actions is None else actions
            rows = [b for b, m in enumerate(modes) if m == mode]
            actions[rows] = chunk[rows]
            passes += self.last_decode_passes
        self.last_decode_passes = passes
        return self._finish(actions)

    def _chunk(self, prompts: dec.PromptBatch, template: dec.Template, mode: str) -> np.ndarray:
        """Raw actions (B, K, A) of one mode for every prompt."""
        if mode == "discrete":
            return self._discrete_chunk(prompts, template)
        hidden = self.model.hidden_states(prompts.ids, prompts.seg)  # (B, P, D)
        norm = self.model.continuous_actions(hidden, prompts.seg).float().clamp(-1, 1)  # (B, K, A)
        actions = self.tok.state_action.unnormalize("action", norm.cpu().numpy())
        binned = list(self.model.config.head.binned_dims)
        if binned:  # those dimensions come out as bin centres, as the discrete head's
            actions[..., binned] = self._exact_zero(actions, norm.cpu().numpy())[..., binned]
        if mode == "continuous":
            self.last_decode_passes = 1
            return actions
        dims = list(self._active.discrete_dims)
        actions[..., dims] = self._discrete_chunk(prompts, template)[..., dims]
        self.last_decode_passes += 1  # the discrete decoding's passes and the continuous head's one
        return actions

    def _discrete_chunk(self, prompts: dec.PromptBatch, template: dec.Template) -> np.ndarray:
        """Raw actions (B, K, A) decoded by the discrete head."""
        ids = self.decode_action_ids(prompts, template)  # (B, K, A)
        return self._exact_zero(*self.builder.actions_from_ids(ids.cpu().numpy()))

    def _exact_zero(self, actions: np.ndarray, norm: np.ndarray) -> np.ndarray:
        """Raw actions decoded from bin centres `norm` (normalised), their zero bins exactly 0 when `exact_zero`."""
        if not self._active.exact_zero:
            return actions
        sa = self.tok.state_action
        return sa.exact_zero("action", actions, sa.bins_from_normalized(norm))

    def _finish(self, actions: np.ndarray) -> np.ndarray:
        """Raw actions (B, K, A) as executed: the gripper snapped to -1/+1 when `binarize_gripper` is set."""
        if self._active.binarize_gripper:
            actions = actions.copy()
            actions[..., GRIPPER] = np.where(actions[..., GRIPPER] >= 0.0, GRIPPER_CLOSED, GRIPPER_OPEN)
        return actions

    def decode_action_ids(self, prompts: dec.PromptBatch, template: dec.Template,
                          decoding: str | None = None) -> torch.Tensor:
        """Discrete action ids (B, K, A) by `decoding` (default: the config's), counting passes."""
        cfg = self._active
        sampler = dec.action_sampler(self.tok.vocab, cfg.temperature, cfg.top_k, self._generator)
        decoding = decoding or cfg.decoding
        if decoding == "auto":
            decoding = "parallel" if self.model.config.action_attention else "sequential"
        decoders = {"parallel": dec.decode_actions_parallel, "sequential": dec.decode_actions_sequential,
                    "uncached": dec.decode_actions_uncached}
        if decoding not in decoders:
            raise ValueError(f"decoding must be one of {DECODINGS}, got {decoding!r}")
        ids, self.last_decode_passes = decoders[decoding](self.model, prompts, template, sampler)
        return ids
