"""State/action tokenizer: bins, round-trip error bound, clipping counts, kept gripper dimension, save/load."""

import numpy as np
import pytest

from rynn.tokenizers.state_action import StateActionConfig, StateActionTokenizer


@pytest.fixture
def data():
    rng = np.random.default_rng(0)
    states = rng.normal(0.0, [0.1, 0.2, 0.3, 1, 2, 3, 0.01, 0.02], size=(500, 8)).astype(np.float32)
    actions = rng.uniform(-1, 1, size=(500, 7)).astype(np.float32) * [0.5, 1, 1, 0.2, 0.2, 0.2, 1]
    actions[:, 6] = np.sign(actions[:, 6])
    return states, actions


def test_round_trip_error_is_at_most_half_a_bin_inside_the_range(data):
    states, actions = data
    tok = StateActionTokenizer.fit(states, actions)
    for kind, x in (("state", states), ("action", actions)):
        st = tok.stats[kind]
        half_bin = tok.bin_width / 2 * (st.high - st.low) / 2  # in raw units, per dimension
        err = np.abs(tok.decode(kind, tok.encode(kind, x)) - x)
        assert np.all(err <= half_bin + 1e-6), (kind, (err - half_bin).max())
        assert err.max() > 0.3 * half_bin.min()  # the bound is tight, not vacuous
    assert tok.clip_counts == {"state": 0, "action": 0}


def test_bins_cover_0_to_n_bins_minus_1_uniformly():
    tok = StateActionTokenizer.fit(np.zeros((2, 8)), np.zeros((2, 7)))
    xn = np.linspace(-1, 1, 10_001)
    bins = tok.bins_from_normalized(xn)
    assert bins.min() == 0 and bins.max() == tok.n_bins - 1 == 255
    assert len(np.unique(bins)) == 256
    centres = tok.normalized_from_bins(np.arange(256))
    assert np.allclose(np.diff(centres), 2 / 256) and np.isclose(centres[0], -1 + 1 / 256)


def test_values_outside_the_range_are_clipped_and_counted(data):
    states, actions = data
    tok = StateActionTokenizer.fit(states, actions)
    far = actions[:3].copy()
    far[:, 0] = 100.0
    bins = tok.encode("action", far)
    assert (bins[:, 0] == 255).all() and tok.clip_counts["action"] == 3
    assert np.allclose(tok.normalize("action", far)[:, 0], 1.0)


def test_gripper_is_kept_as_is_and_stats_use_quantiles_when_asked(data):
    states, actions = data
    tok = StateActionTokenizer.fit(states, actions * [1, 1, 1, 1, 1, 1, 0.5])  # gripper never reaches +-1
    assert tok.stats["action"].low[6] == -1 and tok.stats["action"].high[6] == 1
    assert np.allclose(tok.normalize("action", actions)[:, 6], actions[:, 6])
    q = StateActionTokenizer.fit(states, actions, StateActionConfig(stats="quantile"))
    assert np.allclose(q.stats["state"].low, np.quantile(states, 0.01, axis=0))
    outside = (states < q.stats["state"].low) | (states > q.stats["state"].high)
    bins = q.encode("state", states)
    assert bins.shape == states.shape and q.clip_counts["state"] == int(outside.sum()) > 0
    assert set(np.unique(bins[outside])) <= {0, 255}  # a value beyond the 1%/99% quantiles lands in an end bin


def test_normalize_unnormalize_are_inverse_and_constant_dims_are_safe(data):
    states, actions = data
    states[:, 3] = 0.5  # a constant dimension
    tok = StateActionTokenizer.fit(states, actions)
    back = tok.unnormalize("state", tok.normalize("state", states))
    assert np.allclose(back, states, atol=1e-5)
    assert np.isfinite(tok.normalize("state", states)).all()


def test_save_load_round_trip(data, tmp_path):
    states, actions = data
    tok = StateActionTokenizer.fit(states, actions, StateActionConfig(stats="quantile", quantiles=(0.05, 0.95)))
    tok.save(tmp_path)
    again = StateActionTokenizer.load(tmp_path)
    assert again.config == tok.config
    assert np.array_equal(again.encode("state", states), tok.encode("state", states))
    assert np.array_equal(again.stats["action"].high, tok.stats["action"].high)


def test_bad_input_errors_name_the_value():
    tok = StateActionTokenizer.fit(np.zeros((2, 8)), np.zeros((2, 7)))
    with pytest.raises(ValueError, match=r"expected action of shape \(\.\.\., 7\), got \(3, 8\)"):
        tok.encode("action", np.zeros((3, 8)))
    with pytest.raises(ValueError, match=r"bin ids must lie in \[0, 256\)"):
        tok.decode("state", np.full(8, 256))
    with pytest.raises(ValueError, match="stats must be"):
        StateActionConfig(stats="mean")
    with pytest.raises(ValueError, match="action_keep_dims entry 9"):
        StateActionTokenizer.fit(np.zeros((2, 8)), np.zeros((2, 7)), StateActionConfig(action_keep_dims=(9,)))


def test_a_missed_grasp_and_a_held_block_land_in_different_bins():
    """Demo fingers are open (0.06 m) or closed on a block (~0.0195 m); closing on nothing reads 0.0. Fitted on
    demos alone, min/max put both closed readings in the lowest bins; the margin gives the miss a bin of its own
    and the min_span gives a tiny demo tilt room for corrections."""
    rng = np.random.default_rng(0)
    n = 400
    states = np.zeros((n, 8))
    states[:, :3] = rng.uniform(-0.3, 0.3, size=(n, 3))
    states[:, 3:5] = rng.uniform(-0.028, 0.028, size=(n, 2))  # the demos' small tilt
    states[:, 6:] = np.where(rng.random((n, 1)) < 0.5, 0.06, rng.uniform(0.019, 0.020, (n, 1)))
    actions = rng.uniform(-1, 1, size=(n, 7))
    config = StateActionConfig(stats="quantile", margin=0.25, min_span=0.2)
    tok = StateActionTokenizer.fit(states, actions, config)
    missed, held = np.zeros(8), np.zeros(8)
    held[6:] = 0.0195
    b_missed, b_held = tok.encode("state", missed)[6], tok.encode("state", held)[6]
    assert b_missed < b_held - 20, (b_missed, b_held)
    assert tok.clip_counts["state"] == 0  # 0.0 lies inside the widened range, not clipped to the edge
    tilt = np.zeros(8)
    tilt[3] = 0.08  # a correction three times the demos' largest tilt still gets a distinct, non-edge bin
    assert 0 < tok.encode("state", tilt)[3] < tok.n_bins - 1
    plain = StateActionTokenizer.fit(states, actions, StateActionConfig(stats="minmax"))
    assert plain.encode("state", missed)[6] == 0 and plain.encode("state", tilt)[3] == plain.n_bins - 1


def test_the_zero_bin_decodes_to_its_centre_off_zero_and_exactly_to_zero_when_asked():
    """RESULTS section 29: the experts hold most motion dimensions at exactly 0; a bin's centre misses it."""
    rng = np.random.default_rng(1)
    actions = np.zeros((400, 7), np.float32)
    actions[:40, :6] = rng.uniform(-1.2, 1.5, size=(40, 6))  # an asymmetric range, as goal's yaw (-1.26, 1.45)
    actions[:, 5][40:60] = 2.0  # dimension 5's range ends above 0 ...
    actions[:, 4] = rng.uniform(0.5, 1.0, size=400)  # ... and dimension 4 never holds 0 at all
    actions[:, 6] = np.where(rng.random(400) < 0.5, -1.0, 1.0)
    config = StateActionConfig(stats="minmax", action_keep_dims=(6,))
    tok = StateActionTokenizer.fit(np.zeros((400, 8)), actions, config)
    zero = tok.zero_bins("action")
    assert zero[4] == -1 and zero[6] == -1  # no zero inside the range; the gripper is kept as is
    bins = tok.encode("action", actions[100:110])  # rows of zeros in dimensions 0-3 and 5
    assert (bins[:, [0, 1, 2, 3, 5]] == zero[[0, 1, 2, 3, 5]]).all()
    centres = tok.decode("action", bins)
    assert np.abs(centres[:, 5]).min() > 1e-4  # half a bin off, every step
    snapped = tok.exact_zero("action", centres, bins)
    assert (snapped[:, [0, 1, 2, 3, 5]] == 0.0).all()
    np.testing.assert_array_equal(snapped[:, [4, 6]], centres[:, [4, 6]])  # no zero bin: left as decoded
    other = tok.encode("action", actions[:40])
    moved = other != zero
    np.testing.assert_array_equal(tok.exact_zero("action", tok.decode("action", other), other)[moved],
                                  tok.decode("action", other)[moved])  # every other bin keeps its centre
