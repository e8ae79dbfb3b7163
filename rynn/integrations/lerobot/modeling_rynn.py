"""The rynn LeRobot policies (`PreTrainedPolicy` subclasses; their configs are in configuration_rynn).

RynnPolicy wraps rynn.policy.RynnPolicy (called `agent` here): a LeRobot batch (float 3xHxW images in [0, 1] under
`observation.images.<view>`, `observation.state`, `task`) becomes the suite observation the agent reads (uint8 HxWx3
views, the state, the instructions), and its actions come back as a (B, 7) float32 tensor. The agent keeps the
frame history and the action queue, so `reset()` must start every episode, as lerobot-eval's rollout does.
RynnExpertPolicy replays `observation.expert_action` (env.py `expert_action=True`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from lerobot.policies.pretrained import PreTrainedPolicy

from rynn.constants import OBS_IMAGES, OBS_STATE, TASK, image_key
from rynn.integrations.lerobot.configuration_rynn import NOT_TRAINABLE, RynnConfig, RynnExpertConfig

EXPERT_KEY = "observation.expert_action"


def to_suite_observation(batch: dict[str, Any], views: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """The suite observation (uint8 (B, H, W, 3) views, float32 (B, 8) state, list of tasks) of a LeRobot batch."""
    obs: dict[str, Any] = {}
    for view in views:
        key = image_key(view)
        if key not in batch:
            found = sorted(k for k in batch if k.startswith(OBS_IMAGES))
            raise KeyError(f"the batch has no {key}, which the rynn checkpoint needs (its views: {list(views)}); "
                           f"found images {found}")
        image = batch[key].detach().float().clamp(0.0, 1.0).mul(255.0).round().to(torch.uint8)
        obs[view] = image.permute(0, 2, 3, 1).cpu().numpy()  # B, 3, H, W -> B, H, W, 3
    if OBS_STATE in batch:
        obs["state"] = batch[OBS_STATE].detach().float().cpu().numpy()
    task = batch.get(TASK, "")
    obs[TASK] = [str(t) for t in task] if isinstance(task, (list, tuple)) else str(task)
    return obs


class RynnPolicy(PreTrainedPolicy):
    """A rynn checkpoint (rynn.policy.RynnPolicy, either head) behind LeRobot's policy contract."""

    config_class = RynnConfig
    name = "rynn"

    def __init__(self, config: RynnConfig, folder: str | Path | None = None, **_: Any) -> None:
        """Load `config.checkpoint`, resolved against `folder` (the folder of config.json) when it is relative."""
        super().__init__(config)
        from rynn.policy import RynnPolicy as Agent

        checkpoint = Path(config.checkpoint)
        if not checkpoint.is_absolute():
            checkpoint = Path(folder or ".") / checkpoint
        checkpoint = checkpoint.resolve()
        pc = config.policy_config()
        self.agent = Agent.from_pretrained(
            checkpoint, mode=pc.mode, device=config.device, n_action_steps=pc.n_action_steps, decoding=pc.decoding,
            temperature=pc.temperature, top_k=pc.top_k, binarize_gripper=pc.binarize_gripper, exact_zero=pc.exact_zero,
            temporal_ensemble=pc.temporal_ensemble)
        self.checkpoint = checkpoint
        self.model = self.agent.model  # a submodule, so .to() / .eval() / .parameters() reach it

    @classmethod
    def from_pretrained(cls, pretrained_name_or_path: str | Path, *, config: RynnConfig | None = None,
                        **kwargs: Any) -> RynnPolicy:
        """The policy of a `<checkpoint>/lerobot` folder, written at save time or by export_for_lerobot (its
        config.json names the rynn checkpoint)."""
        folder = Path(pretrained_name_or_path)
        if not folder.is_dir():
            raise FileNotFoundError(f"{folder} is not a folder: rynn policies load from a local folder written by "
                                    "rynn.integrations.lerobot.export_for_lerobot")
        if config is None:
            config = RynnConfig.from_pretrained(folder)
        return cls(config, folder=folder)

    @property
    def views(self) -> tuple[str, ...]:
        return tuple(self.agent.builder.config.views)

    def reset(self) -> None:
        """Forget the frame history and the queued actions (every episode start)."""
        self.agent.reset()

    def select_action(self, batch: dict[str, Any], **kwargs: Any) -> torch.Tensor:
        """The next action of every env, (B, 7) float32."""
        action = self.agent.select_action(to_suite_observation(batch, self.views))
        return torch.as_tensor(np.asarray(action, np.float32)).reshape(-1, action.shape[-1])

    def predict_action_chunk(self, batch: dict[str, Any], **kwargs: Any) -> torch.Tensor:
        """A fresh chunk of every env, (B, K, 7) float32 (the observation counts as the next step)."""
        chunk = np.asarray(self.agent.predict_action_chunk(to_suite_observation(batch, self.views)), np.float32)
        return torch.as_tensor(chunk if chunk.ndim == 3 else chunk[None])

    def forward(self, batch: dict[str, Any]):
        raise NotImplementedError(NOT_TRAINABLE)

    def get_optim_params(self) -> dict:
        raise NotImplementedError(NOT_TRAINABLE)

    def _save_pretrained(self, save_directory: Path) -> None:
        raise NotImplementedError("a rynn policy is saved by rynn-train, which writes LeRobot's files into every "
                                  "checkpoint (<checkpoint>/lerobot); for an older checkpoint, run "
                                  "python -m rynn.integrations.lerobot.export CHECKPOINT")


class RynnExpertPolicy(PreTrainedPolicy):
    """The suite's scripted expert: the action the rynn env computed for this observation (`expert_action=True`)."""

    config_class = RynnExpertConfig
    name = "rynn_expert"

    def __init__(self, config: RynnExpertConfig, **_: Any) -> None:
        super().__init__(config)

    def reset(self) -> None:
        """The env resets the expert with the episode."""

    def select_action(self, batch: dict[str, Any], **kwargs: Any) -> torch.Tensor:
        if EXPERT_KEY not in batch:
            raise KeyError(f"the batch has no {EXPERT_KEY} (found {sorted(batch)}): run the rynn env with "
                           "--env.expert_action=true for the rynn_expert policy")
        return batch[EXPERT_KEY].float()

    def predict_action_chunk(self, batch: dict[str, Any], **kwargs: Any) -> torch.Tensor:
        return self.select_action(batch)[:, None]

    def forward(self, batch: dict[str, Any]):
        raise NotImplementedError(NOT_TRAINABLE)

    def get_optim_params(self) -> dict:
        raise NotImplementedError(NOT_TRAINABLE)
