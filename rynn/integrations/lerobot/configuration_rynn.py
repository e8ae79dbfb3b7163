"""LeRobot policy configs of rynn (`PreTrainedConfig` subclasses, found by lerobot through
`--policy.discover_packages_path=rynn.integrations.lerobot` or `--env.discover_packages_path=...`).

- `rynn` (RynnConfig): a rynn checkpoint acting through rynn.policy.RynnPolicy, either head (`mode`). Its
  `config.json` is what `export.export_for_lerobot` writes into `<checkpoint>/lerobot/`, with `checkpoint: ".."`;
  `lerobot-eval --policy.path=<checkpoint>/lerobot` then loads it (modeling_rynn.RynnPolicy.from_pretrained).
- `rynn_expert` (RynnExpertConfig): the suite's scripted expert, replaying the `observation.expert_action` that the
  rynn env adds with `--env.expert_action=true` (env.py); no weights, so `--policy.type=rynn_expert`.

The class names follow LeRobot's convention (`<X>Config` here, `<X>Policy` in modeling_rynn,
`make_<type>_pre_post_processors` in processor_rynn). Neither trains in lerobot-train: rynn trains with rynn-train.
"""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.configs.policies import PreTrainedConfig

POLICY_TYPE, EXPERT_TYPE = "rynn", "rynn_expert"
NOT_TRAINABLE = "rynn policies are trained with rynn-train, not lerobot-train"


class _InferenceOnly:
    """The training hooks of PreTrainedConfig, for policies that lerobot only evaluates."""

    @property
    def observation_delta_indices(self) -> None:
        return None

    @property
    def action_delta_indices(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None

    def get_optimizer_preset(self):
        raise NotImplementedError(NOT_TRAINABLE)

    def get_scheduler_preset(self) -> None:
        return None

    def validate_features(self) -> None:
        """Nothing to check up front: the policy checks the observation it gets."""


@PreTrainedConfig.register_subclass(POLICY_TYPE)
@dataclass
class RynnConfig(_InferenceOnly, PreTrainedConfig):
    """A rynn checkpoint as a LeRobot policy; the fields after `checkpoint` are rynn.policy.PolicyConfig's."""

    checkpoint: str = ".."  # the rynn checkpoint folder, relative to the folder of this config.json (or absolute)
    mode: str = "continuous"  # continuous (regression head) | discrete (LM head over action bins)
    n_action_steps: int | None = None  # actions run from each chunk before re-planning; None: the whole chunk
    decoding: str = "auto"
    temperature: float = 0.0
    top_k: int | None = None
    binarize_gripper: bool = False
    exact_zero: bool = False  # decode the action bin that holds 0 as exactly 0 (rynn.policy.PolicyConfig)
    temporal_ensemble: float | None = None  # ACT's temporal ensembling coefficient (rynn.policy.PolicyConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.policy_config()  # a bad mode, decoding, ... raises here, naming the value

    def policy_config(self):
        """The rynn.policy.PolicyConfig of these fields."""
        from rynn.policy import PolicyConfig

        return PolicyConfig(mode=self.mode, n_action_steps=self.n_action_steps, decoding=self.decoding,
                            temperature=self.temperature, top_k=self.top_k, binarize_gripper=self.binarize_gripper,
                            exact_zero=self.exact_zero, temporal_ensemble=self.temporal_ensemble)


@PreTrainedConfig.register_subclass(EXPERT_TYPE)
@dataclass
class RynnExpertConfig(_InferenceOnly, PreTrainedConfig):
    """The suite's scripted expert (needs the rynn env with `expert_action=True`)."""
