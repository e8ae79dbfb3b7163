"""Pre/post processors of the rynn LeRobot policies (found by lerobot's naming convention).

RynnPolicy normalises states and actions with its checkpoint's own statistics, so the pipelines only rename (the
step lerobot-eval's `--rename_map` overrides), add a batch dimension and move tensors: to the policy's device before
it, back to the CPU after it.
"""

from __future__ import annotations

from lerobot.processor import (
    AddBatchDimensionProcessorStep, DeviceProcessorStep, RenameObservationsProcessorStep,
)
from lerobot.processor.factory import make_policy_processor_pipelines


def _pipelines(config):
    return make_policy_processor_pipelines(
        input_steps=[RenameObservationsProcessorStep(rename_map={}), AddBatchDimensionProcessorStep(),
                     DeviceProcessorStep(device=config.device)],
        output_steps=[DeviceProcessorStep(device="cpu")])


def make_rynn_pre_post_processors(config, dataset_stats=None):
    """(preprocessor, postprocessor) of a `rynn` policy; dataset_stats are unused (the checkpoint has its own)."""
    return _pipelines(config)


def make_rynn_expert_pre_post_processors(config, dataset_stats=None):
    """(preprocessor, postprocessor) of the `rynn_expert` policy."""
    return _pipelines(config)
