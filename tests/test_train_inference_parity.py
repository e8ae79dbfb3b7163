"""Train/inference parity: what the policy sees when it acts equals what training showed the model.

The policy is fed an episode's recorded frames one step at a time, as an environment would give them; at every step
its prompt must equal the prompt of the training sample of that frame (MixedDataset over the token cache), and the
continuous head must give the same chunk for both. A skew here (a different resize, history padding, text or state
layout) would make a model that fits its data fail in closed loop.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from fixtures.rynn_data import (  # noqa: F401 - pytest fixtures
    synthetic_dataset,
    synthetic_source,
    tiny_tokenizers,
    token_cache,
)

from rynn.constants import SEG_PROMPT
from rynn.data.dataset import MixedDataset
from rynn.data.samples import SampleBuilder, SampleConfig
from rynn.model.rynn_model import RynnModel
from rynn.policy import PolicyConfig, RynnPolicy
from rynn.testing import TinySpec, tiny_config, torch_threads


@pytest.mark.parametrize("history", [1, 2])
def test_policy_prompts_equal_training_prompts_over_an_episode(synthetic_source, tiny_tokenizers, token_cache,
                                                               history):
    spec = TinySpec(history=history, image_embed=("codebook", "pos2d"))
    with torch_threads(1):
        torch.manual_seed(0)
        model = RynnModel(tiny_config(spec, tiny_tokenizers)).eval()
        sample_config = SampleConfig(history, spec.views, True, spec.chunk_size)
        data = MixedDataset(synthetic_source, token_cache, SampleBuilder(tiny_tokenizers, sample_config),
                            wm_ratio=0.0)
        policy = RynnPolicy(model, tiny_tokenizers, sample_config, PolicyConfig(mode="continuous"), device="cpu")
        boa = tiny_tokenizers.vocab.special("boa")
        for episode in (0, 2):
            start, stop = synthetic_source.episode_bounds[episode]
            rows = np.arange(start, stop)
            frames = {v: synthetic_source.frames(v, rows) for v in spec.views}  # (L, 64, 64, 3) as recorded
            policy.reset()
            for t, row in enumerate(rows):
                obs = {v: frames[v][t] for v in spec.views}
                obs["state"] = synthetic_source.states[row]
                obs["task"] = synthetic_source.task(int(row))
                prompts, _ = policy.tokenize(obs)
                sample = data[int(row)]  # VLA items come first, in row order
                first_boa = int(np.flatnonzero(sample.input_ids == boa)[0])
                np.testing.assert_array_equal(prompts.ids[0].numpy(), sample.input_ids[:first_boa],
                                              err_msg=f"episode {episode} frame {t}")
                with torch.no_grad():
                    live = model.continuous_actions(model.hidden_states(prompts.ids, prompts.seg), prompts.seg)
                    ids = torch.as_tensor(sample.input_ids)[None]
                    seg = torch.as_tensor(sample.segment_ids)[None]
                    trained = model.continuous_actions(model.hidden_states(ids, seg), seg)
                assert int((prompts.seg == SEG_PROMPT).sum()) == first_boa
                torch.testing.assert_close(live, trained, rtol=1e-4, atol=1e-5)
