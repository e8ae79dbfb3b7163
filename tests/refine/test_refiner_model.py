"""GeoRefiner's guarantees: the bound, the gate's range, identity at init, save/load, config errors."""

import pytest
import torch

from rynn.config import ConfigError
from rynn.refine.config import RefinerConfig
from rynn.refine.model import Refiner, load_refiner

from .conftest import make_inputs


def _scrambled(config, gate_bias):
    """A refiner with large random weights everywhere and the gate's last bias at `gate_bias`."""
    torch.manual_seed(0)
    model = Refiner(config)
    with torch.no_grad():
        for p in model.parameters():
            p.normal_(0, 3.0)
        model.gate_head[1][-1].bias.fill_(gate_bias)
    return model.eval()


@pytest.mark.parametrize("gate_bias", [-8.0, 0.0, 30.0])
@pytest.mark.parametrize("scale", [1.0, 1e4])
def test_correction_never_exceeds_the_bound(tiny_config, gate_bias, scale):
    model = _scrambled(tiny_config, gate_bias)
    images, text, nominal, state = make_inputs(tiny_config, batch=3, scale=scale)
    with torch.no_grad():
        out = model(images * 100, text, nominal, state * 100)
    bound = torch.tensor(tiny_config.bound)
    assert torch.all((out.refined - nominal).abs() <= bound)
    assert torch.all(out.residual.abs() <= bound)
    assert torch.all((out.gate >= 0) & (out.gate <= 1))


def test_the_bound_is_reached_with_an_open_gate(tiny_config):
    """Not vacuous: an open gate and a saturated residual move an action by s, and no more."""
    model = _scrambled(tiny_config, 30.0)
    with torch.no_grad():
        model.gate_head[1][-1].weight.zero_()
        model.residual_head[1][-1].bias.fill_(1e3)
        images, text, nominal, state = make_inputs(tiny_config)
        out = model(images, text, nominal, state)
    torch.testing.assert_close((out.refined - nominal).abs(), torch.tensor(tiny_config.bound).expand_as(nominal))


def test_the_gate_lies_strictly_between_0_and_1(tiny_config):
    """At init, and with the gate's last layer re-drawn so that it varies by step and dimension (float32 rounds a
    logit past ~17 to exactly 1, hence the closed interval in the extreme tests above)."""
    torch.manual_seed(0)
    model = Refiner(tiny_config).eval()
    with torch.no_grad():
        assert torch.all((model(*make_inputs(tiny_config)).gate > 0))
        torch.nn.init.normal_(model.gate_head[1][-1].weight, 0, 1.0)
        model.gate_head[1][-1].bias.zero_()
        out = model(*make_inputs(tiny_config))
    assert torch.all((out.gate > 0) & (out.gate < 1))
    assert out.gate.std() > 0.05
    assert out.gate.shape == (2, tiny_config.chunk_size, tiny_config.action_dim)  # per step and dimension


def test_an_untrained_refiner_leaves_actions_unchanged(tiny_config):
    torch.manual_seed(1)
    model = Refiner(tiny_config).eval()
    images, text, nominal, state = make_inputs(tiny_config, scale=1.0)
    with torch.no_grad():
        out = model(images, text, nominal, state)
    assert (out.refined - nominal).abs().max() < 1e-3
    # the zeroed residual head keeps it still; the gate starts open enough to learn through
    assert out.residual.abs().max() == 0
    torch.testing.assert_close(out.gate, torch.full_like(out.gate, torch.sigmoid(torch.tensor(-2.0)).item()))


def test_a_few_steps_learn_to_correct_a_constant_offset(tiny_config):
    """The gate must open under training: with a gate closed at init (bias -8) the refined chunk stayed the
    nominal one after 600 stage-2 steps, because gamma and the residual each got gradients scaled by the other."""
    torch.manual_seed(0)
    model = Refiner(tiny_config)
    images, text, nominal, state = make_inputs(tiny_config, scale=1.0)
    target = nominal - 0.05  # the base is off by 5 cm of normalised action on every dimension
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3, weight_decay=0.0)
    first = None
    for _ in range(60):
        err = (model(images, text, nominal, state).refined - target).abs().mean()
        first = err.item() if first is None else first
        opt.zero_grad()
        err.backward()
        opt.step()
    assert err.item() < 0.2 * first  # measured: 0.02x with this init, 0.57x with the closed gate


def test_without_the_gate_the_residual_is_applied_whole(tiny_config):
    config = RefinerConfig(**{**tiny_config.to_dict(), "use_gate": False, "use_regions": False})
    model = Refiner(config).eval()
    images, text, nominal, state = make_inputs(config)
    with torch.no_grad():
        out = model(images, text, nominal, state)
    torch.testing.assert_close(out.refined, nominal + out.residual)


def test_save_and_load_give_identical_outputs(tiny_config, tmp_path):
    model = _scrambled(tiny_config, 0.0)
    model.save_pretrained(tmp_path / "r")
    loaded = load_refiner(tmp_path / "r")
    inputs = make_inputs(tiny_config)
    with torch.no_grad():
        a, b = model(*inputs), loaded(*inputs)
    assert loaded.config == tiny_config
    assert torch.equal(a.refined, b.refined) and torch.equal(a.gate, b.gate)


def test_a_folder_of_another_config_is_refused(tiny_config, tmp_path):
    Refiner(tiny_config).save_pretrained(tmp_path / "r")
    config = tiny_config.to_dict() | {"hidden": 64}
    (tmp_path / "r" / "config.json").write_text(__import__("json").dumps(config))
    with pytest.raises(ValueError, match="does not hold the refiner"):
        load_refiner(tmp_path / "r")


@pytest.mark.parametrize("bad, message", [
    ({"bound": [0.5] * 6}, "action_dim=7 values"),
    ({"bound": [0.5] * 6 + [0.0]}, "bound .s. must be finite and > 0"),
    ({"chunk_anchor": "middle"}, "'middle'"),
    ({"hidden": 30, "heads": 4}, r"hidden \(30\)"),
    ({"lambda_gate": -1.0}, "lambda_gate must be finite and >= 0, got -1.0"),
    ({"action_beta": 0.0}, "action_beta must be finite and > 0, got 0.0"),
])
def test_bad_config_values_are_named(bad, message):
    with pytest.raises(ConfigError, match=message):
        RefinerConfig.from_dict(bad)


def test_the_action_loss_is_quadratic_below_its_beta_and_linear_above(tiny_config):
    import dataclasses

    from rynn.refine.losses import action_loss

    expert = torch.zeros(1, 2, tiny_config.action_dim)
    refined = torch.full_like(expert, 0.2)  # every error 0.2
    quadratic = action_loss(refined, expert, tiny_config)  # beta 1: 0.5 * 0.2^2 / 1
    linear = action_loss(refined, expert, dataclasses.replace(tiny_config, action_beta=0.05))  # 0.2 - 0.025
    torch.testing.assert_close(quadratic, torch.tensor(0.02))
    torch.testing.assert_close(linear, torch.tensor(0.175))
