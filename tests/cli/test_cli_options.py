"""rynn-eval's and rynn-record's options are generated from their config dataclasses (rynn.cli.options): the
defaults cannot drift from the fields', every option has its help, and a bad value is argparse's named error."""

import argparse
import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from rynn.cli import eval as eval_cli
from rynn.cli import record as record_cli
from rynn.cli.options import add_dataclass_options, config_values, field_default, flag
from rynn.config import option
from rynn.constants import DEFAULT_IMAGE_SIZE, EVAL_SEED
from rynn.data.record_config import RecordConfig
from rynn.eval.evaluate import EvalConfig

# (parser, config class, the fields a CLI builds otherwise: rynn-eval's policy_options come from --mode, --device
# and --policy-option)
CLIS = [(eval_cli.build_parser, EvalConfig, {"policy_options"}), (record_cli.build_parser, RecordConfig, set())]
IDS = ["rynn-eval", "rynn-record"]


def field_actions(parser: argparse.ArgumentParser, cls: type) -> dict[str, argparse.Action]:
    names = {f.name for f in dataclasses.fields(cls)}
    return {a.dest: a for a in parser._actions if a.dest in names}


@pytest.mark.parametrize(("build", "cls", "own"), CLIS, ids=IDS)
def test_every_field_is_an_option_with_the_fields_default(build, cls, own):
    actions = field_actions(build(), cls)
    assert set(actions) == {f.name for f in dataclasses.fields(cls) if f.init} - own
    for f in dataclasses.fields(cls):
        if f.name not in actions:
            continue
        action, default = actions[f.name], field_default(f)
        assert action.option_strings[0] == flag(f.name)
        if default is dataclasses.MISSING:
            assert action.required, f.name
        elif cls is EvalConfig and f.name in eval_cli.PERTURB_TEXT:  # kept as results.json has always held it
            assert (action.default, default) == ("", ())
        else:
            assert not action.required and action.default == default, f.name


def test_the_seed_and_the_image_size_have_one_owner_each():
    eval_actions = field_actions(eval_cli.build_parser(), EvalConfig)
    assert eval_actions["seed"].default == EvalConfig.seed == EVAL_SEED
    assert f"{DEFAULT_IMAGE_SIZE} for the built-ins" in eval_actions["image_size"].help
    assert field_actions(record_cli.build_parser(), RecordConfig)["image_size"].default == DEFAULT_IMAGE_SIZE


@pytest.mark.parametrize(("build", "cls", "own"), CLIS, ids=IDS)
def test_help_lists_every_option_with_its_help_text(build, cls, own, capsys):
    with pytest.raises(SystemExit) as exit_:
        build().parse_args(["--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    for f in dataclasses.fields(cls):
        if f.name not in own:
            assert flag(f.name) in text
            assert " ".join(f.metadata["help"].split()) in text, f.name


@pytest.mark.parametrize(
    ("build", "args", "message"),
    [
        (eval_cli.build_parser, ["--policy", "noop", "--out", "x", "--episodes", "abc"],
         "argument --episodes: invalid int value: 'abc'"),
        (eval_cli.build_parser, ["--policy", "noop", "--out", "x", "--tasks", "0,x"],
         "argument --tasks: expected comma-separated task ids like 0,3, got '0,x'"),
        (eval_cli.build_parser, ["--out", "x"], "the following arguments are required: --policy"),
        (record_cli.build_parser, ["--suite", "spatial", "--out", "x", "--action-noise", "lots"],
         "argument --action-noise: invalid float value: 'lots'"),
        (record_cli.build_parser, ["--suite", "spatial"], "the following arguments are required: --out"),
    ],
)
def test_a_bad_value_is_argparses_error_naming_the_option(build, args, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        build().parse_args(args)
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err


def test_parsed_values_build_the_config_the_command_line_means():
    args = record_cli.build_parser().parse_args(["--suite", "spatial", "--out", "d", "--seed", "3", "--videos",
                                                 "--action-noise-dims", "0,1"])
    config = RecordConfig(**config_values(args, RecordConfig))
    assert (config.seed, config.videos, config.action_noise_dims, config.out) == (3, True, (0, 1), Path("d"))
    assert "backend" not in config_values(args, RecordConfig)  # the CLI's own options stay out


@dataclass
class Demo:
    name: str = option(help="a required name")
    rate: float = option(0.5, help="a number")
    dry: bool = option(False, help="a switch, off by default")
    render: bool | None = option(None, help="on, off, or undecided")
    dims: tuple[int, ...] = option((0, 1), help="a tuple: needs a parsing type")
    quiet: bool = False


def demo_parser(names, **flags) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="demo")
    add_dataclass_options(parser, Demo, names, flags=flags)
    return parser


def test_types_and_switches_come_from_the_annotations():
    parser = demo_parser(("name", "rate", "dry", "render"))
    assert vars(parser.parse_args(["--name", "a"])) == {"name": "a", "rate": 0.5, "dry": False, "render": None}
    parsed = parser.parse_args(["--name", "a", "--rate", "2", "--dry", "--no-render"])
    assert (parsed.rate, parsed.dry, parsed.render) == (2.0, True, False)


@pytest.mark.parametrize(
    ("names", "flags", "message"),
    [
        (("quiet",), {}, "Demo.quiet has no help text"),
        (("dims",), {}, "Demo.dims: argparse cannot parse"),
        (("nope",), {}, "Demo has no field(s) ['nope']"),
        (("rate",), {"rat": {"metavar": "R"}}, "Demo has no field(s) ['rat']"),
    ],
)
def test_a_field_the_helper_cannot_generate_is_a_clear_error(names, flags, message):
    with pytest.raises(TypeError, match=re.escape(message)):
        demo_parser(names, **flags)
