"""The continuous head's binned dimensions (head.binned_dims): bin centres at inference, CE beside the L1."""

from __future__ import annotations

import pytest
import torch

from rynn.model.config import ContinuousHeadConfig
from rynn.model.continuous_head import ContinuousActionHead

K, A, D = 3, 7, 16


def _head(**kw) -> ContinuousActionHead:
    torch.manual_seed(0)
    return ContinuousActionHead(ContinuousHeadConfig(hidden_size=32, num_layers=1, **kw), D, K, A)


def _inputs(b: int = 4) -> tuple[torch.Tensor, torch.Tensor]:
    torch.manual_seed(1)
    return torch.randn(b, 5, D), torch.ones(b, 5, dtype=torch.bool)


def test_binned_dims_come_out_on_the_bin_centres_and_the_rest_as_regressed() -> None:
    head = _head(binned_dims=(2,), n_bins=8)
    hidden, mask = _inputs()
    values, logits = head.values_and_logits(hidden, mask)
    out = head(hidden, mask)
    assert logits.shape == (4, K, 1, 8)
    torch.testing.assert_close(out[..., [0, 1, 3, 4, 5, 6]], values[..., [0, 1, 3, 4, 5, 6]])
    centres = -1.0 + (torch.arange(8) + 0.5) * 0.25
    torch.testing.assert_close(out[..., 2], centres[logits[..., 0, :].argmax(-1)])
    plain = _head()
    assert plain.bin_logits is None and plain.values_and_logits(hidden, mask)[1] is None


def test_the_loss_is_l1_of_the_regressed_dims_plus_weighted_ce_of_the_binned() -> None:
    head = _head(binned_dims=(2, 6), n_bins=4, bin_weight=0.5)
    hidden, mask = _inputs()
    target = torch.rand(4, K, A) * 2 - 1
    target[..., 2], target[..., 6] = -1.0, 1.0  # bins 0 and 3 (the upper edge is the last bin)
    step_mask = torch.ones(4, K, dtype=torch.bool)
    loss, terms = head.loss(hidden, mask, target, step_mask)
    values, logits = head.values_and_logits(hidden, mask)
    rest = [0, 1, 3, 4, 5]
    l1 = (values[..., rest] - target[..., rest]).abs().mean()
    ce = (torch.nn.functional.cross_entropy(logits[..., 0, :].reshape(-1, 4), torch.zeros(4 * K, dtype=torch.long))
          + torch.nn.functional.cross_entropy(logits[..., 1, :].reshape(-1, 4), torch.full((4 * K,), 3))) / 2
    torch.testing.assert_close(terms["action_l1"], l1)
    torch.testing.assert_close(terms["action_bin_ce"], ce)
    torch.testing.assert_close(loss, l1 + 0.5 * ce)
    loss.backward()
    assert head.bin_logits.weight.grad.abs().sum() > 0


def test_a_few_steps_teach_the_classifier_a_step_function() -> None:
    """z = -0.9 when the prompt's first feature is negative, +0.7 when positive: the binned head learns it by CE."""
    head = _head(binned_dims=(2,), n_bins=16)
    opt = torch.optim.Adam(head.parameters(), lr=3e-3)
    hidden, mask = _inputs(64)
    sign = torch.arange(64) % 2 * 2.0 - 1.0  # (64,)
    hidden[..., 0] = 3.0 * sign[:, None]
    target = torch.zeros(64, K, A)
    target[..., 2] = torch.where(sign[:, None] > 0, 0.7, -0.9)
    step_mask = torch.ones(64, K, dtype=torch.bool)
    for _ in range(150):
        loss, _ = head.loss(hidden, mask, target, step_mask)
        opt.zero_grad()
        loss.backward()
        opt.step()
    err = (head(hidden, mask)[..., 2] - target[..., 2]).abs()
    assert err.max() <= 2.0 / 16  # within one bin of the step function everywhere


def test_bad_binned_dims_are_refused() -> None:
    with pytest.raises(ValueError, match="binned_dims"):
        ContinuousHeadConfig(binned_dims=(2, 2))
    with pytest.raises(ValueError, match="binned_dims"):
        _head(binned_dims=(7,))
    with pytest.raises(ValueError, match="n_bins"):
        ContinuousHeadConfig(n_bins=1)
