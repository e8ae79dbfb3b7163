"""Golden outputs: a tiny checkpoint committed in tests/golden/tiny/ must keep giving the prompt ids, both heads'
action chunks and the imagined codes stored in tests/golden/expected.json.

Every other inference test builds its checkpoint fresh, so a change of the sample layout, the prompt, the folder
format or the decoding that is consistent with itself passes them all; this one fails. When such a change is meant,
regenerate with `python tests/golden/make_golden.py` and say so in the commit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from golden.make_golden import EXPECTED, FOLDER, outputs


@pytest.fixture(scope="module")
def got() -> dict:
    return outputs(FOLDER)


@pytest.fixture(scope="module")
def expected() -> dict:
    return json.loads(EXPECTED.read_text())


def test_prompt_ids_are_unchanged(got, expected):
    assert got["prompt_ids"] == expected["prompt_ids"]
    assert got["prompt_ids"][1] != got["prompt_ids"][0]  # the second prompt holds the first frame as history


@pytest.mark.parametrize("mode", ["continuous", "discrete"])
def test_action_chunks_are_unchanged(got, expected, mode):
    np.testing.assert_allclose(np.array(got[mode]), np.array(expected[mode]), atol=1e-4)


def test_imagined_codes_are_unchanged(got, expected):
    assert got["observation_codes"] == expected["observation_codes"]
    assert got["imagined_codes"] == expected["imagined_codes"]
