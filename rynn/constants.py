"""Names shared across rynn: LeRobot batch keys, camera views and token segment ids.

These are the only spellings of these names in the code base; import them, never retype them.
"""

from collections.abc import Sequence

# LeRobot feature / batch keys.
OBS_IMAGES = "observation.images"
OBS_STATE = "observation.state"
ACTION = "action"
TASK = "task"

# Camera views of the rynn simulation suite, in canonical order.
VIEWS = ("agentview", "wrist")


def image_key(view: str) -> str:
    """LeRobot feature key of a camera view, e.g. 'observation.images.agentview'."""
    return f"{OBS_IMAGES}.{view}"


# Dimensions of the suite's proprioceptive state and action.
STATE_DIM = 8  # eef position (3), eef axis-angle (3), two finger positions (2)
ACTION_DIM = 7  # delta position (3), delta axis-angle (3), gripper (1)
GRIPPER = ACTION_DIM - 1  # the gripper's index in an action
GRIPPER_OPEN, GRIPPER_CLOSED = -1.0, 1.0  # its two commands (values in between close the fingers part way)
MOTION_DIMS = tuple(range(GRIPPER))  # the action dimensions that move the gripper: translation, rotation
DEFAULT_IMAGE_SIZE = 128  # render size (px) of the suite's views when nothing says otherwise
EVAL_SEED = 7  # rynn-eval's default run seed (EvalConfig.seed), from which every episode's seed derives

# Sample kinds (the task marker token of each sample).
KIND_VLA = 0
KIND_WM = 1

# Keys of a collated training batch (docs/CONTRACTS.md): the data pipeline writes them, the model and loop read them.
INPUT_IDS, LABELS, SEGMENT_IDS, KIND, ACTIONS, ACTION_MASK = (
    "input_ids", "labels", "segment_ids", "kind", "actions", "action_mask",
)
BATCH_KEYS = (INPUT_IDS, LABELS, SEGMENT_IDS, KIND, ACTIONS, ACTION_MASK)

# Per-token segment ids of a sample (used by the action-attention mask and the heads).
# SEG_PAD: padding, never attended. SEG_PROMPT: everything a sample conditions on (specials, text, state,
# input images, a world-model sample's input action). SEG_TARGET: generated tokens that attend causally as
# usual (world-model target images, the trailing eos). SEG_ACTION + j: the tokens (boa a1..a7 eoa) of step j of
# a VLA sample's action chunk; step j may not attend to steps < j.
SEG_PAD = 0
SEG_PROMPT = 1
SEG_TARGET = 2
SEG_ACTION = 3

# Label value ignored by the cross-entropy loss.
IGNORE_INDEX = -100


def parse_action_dims(dims: Sequence[int] | str | int, what: str) -> tuple[int, ...]:
    """Action dimensions as a sorted tuple, from a list, an int or a comma-separated string ("2, 6"), each in
    [0, ACTION_DIM); `what` names the option in the error."""
    if isinstance(dims, str):
        items = [d.strip() for d in dims.split(",") if d.strip()]
    else:
        items = [dims] if isinstance(dims, int) else list(dims)
    try:
        out = tuple(sorted({int(d) for d in items}))
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be action dimensions (ints), got {dims!r}") from None
    if not out or out[0] < 0 or out[-1] >= ACTION_DIM:
        raise ValueError(f"{what} must name action dimensions in [0, {ACTION_DIM}), got {dims!r}")
    return out
