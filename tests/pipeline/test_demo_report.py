"""The demo report's refit section: what rynn-refit-head did to the continuous head, read from its head_refit.json."""

import json

import pytest

from rynn.pipeline.report import _refit_section


def _head_refit(folder, **extra):
    folder.mkdir(parents=True, exist_ok=True)
    report = {"config": {"steps": 300, "batch_size": 64}, "train_samples": 1634, "held_out_samples": 181,
              "held_out_l1_before": 0.025095, "held_out_l1_after": 0.020029, "extract_seconds": 9.6,
              "fit_seconds": 150.2, **extra}
    (folder / "head_refit.json").write_text(json.dumps(report))
    return folder


def test_the_refit_section_states_the_held_out_l1_before_and_after(tmp_path):
    text = "\n".join(_refit_section(_head_refit(tmp_path / "refit")))
    assert text.startswith("## Continuous head refit")
    assert "| 181 samples | 0.0251 | 0.0200 |" in text
    assert "300 steps of 64 on 1634 cached policy samples" in text
    assert "fit 150 s" in text


def test_a_missing_or_incomplete_refit_names_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="head_refit.json"):
        _refit_section(tmp_path / "nowhere")
    folder = _head_refit(tmp_path / "partial")
    data = json.loads((folder / "head_refit.json").read_text())
    del data["held_out_l1_after"]
    (folder / "head_refit.json").write_text(json.dumps(data))
    with pytest.raises(FileNotFoundError, match="held_out_l1_after"):
        _refit_section(folder)


def test_a_refit_without_its_config_names_the_file(tmp_path):
    folder = _head_refit(tmp_path / "noconfig", config={})
    with pytest.raises(FileNotFoundError, match="head_refit.json.*steps"):
        _refit_section(folder)
