"""Write the golden fixture: a tiny committed checkpoint and the outputs it must keep giving.

    python tests/golden/make_golden.py            # writes tests/golden/tiny/ and tests/golden/expected.json

Run it only when a change of the sample layout or of decoding is *meant*; then say so in the commit. The test
(tests/test_golden.py) loads the committed folder, not a fresh build, so that a silent change of the layout, the
prompt, the decoding or the folder format fails it, even when every other test keeps passing.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch

HERE = Path(__file__).resolve().parent
FOLDER = HERE / "tiny"
EXPECTED = HERE / "expected.json"
HORIZON = 2  # imagined frames
OBS_SEEDS = (0, 1)  # two consecutive observations: the second prompt holds a frame history


def golden_actions() -> np.ndarray:
    """The raw actions (HORIZON, 7) the world model imagines after."""
    return np.random.default_rng(5).uniform(-1, 1, size=(HORIZON, 7)).astype(np.float32)


def outputs(folder: Path) -> dict[str, Any]:
    """Everything the golden test compares, computed from the checkpoint folder on one thread."""
    from fixtures.rynn_checkpoint import TINY_SPEC
    from rynn.policy import RynnPolicy
    from rynn.testing import fake_observation, torch_threads
    from rynn.world_model import WorldModel

    observations = [fake_observation(TINY_SPEC, seed=s) for s in OBS_SEEDS]
    out: dict[str, Any] = {}
    with torch_threads(1), torch.no_grad():
        for mode in ("continuous", "discrete"):
            policy = RynnPolicy.from_pretrained(folder, mode=mode, device="cpu")
            policy.reset()
            prompts = []
            for obs in observations:  # each call observes the next time step, as the policy does in an episode
                batch, _template = policy.tokenize(obs)
                prompts.append(batch.ids[0, : int(batch.lengths[0])].tolist())
            policy.reset()
            out[mode] = [policy.predict_action_chunk(obs).tolist() for obs in observations]  # (K, 7) each
            out["prompt_ids"] = prompts
        wm = WorldModel.from_pretrained(folder, device="cpu")
        codes = wm.encode({v: observations[0][v][None] for v in wm.views})[0]
        out["observation_codes"] = codes.tolist()
        out["imagined_codes"] = wm.imagine_codes(codes, observations[0]["task"], golden_actions()).tolist()
    return out


def main() -> None:
    import sys

    sys.path.insert(0, str(HERE.parent))  # the tests' fixtures package
    from fixtures.rynn_checkpoint import TINY_SPEC
    from rynn.testing import build_tiny_checkpoint

    shutil.rmtree(FOLDER, ignore_errors=True)
    build_tiny_checkpoint(FOLDER, TINY_SPEC)
    EXPECTED.write_text(json.dumps(outputs(FOLDER)) + "\n")
    print(f"wrote {FOLDER} and {EXPECTED}")


if __name__ == "__main__":
    main()
