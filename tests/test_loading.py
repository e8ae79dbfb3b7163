"""load_for_inference: a model folder says how to feed it (the sample layout and the render size), and a folder that
does not is refused, never guessed."""

import json

import pytest

from rynn.loading import load_for_inference
from rynn.runs import TRAIN_CONFIG_FILE
from rynn.model.pretrained import ModelFolderError
from rynn.testing import TinySpec, build_tiny_checkpoint, fake_observation, tiny_config, tiny_tokenizers

SPEC = TinySpec(history=1, chunk_size=2)


@pytest.fixture(scope="module")
def tokenizers():
    return tiny_tokenizers(SPEC)


def save(folder, tokenizers, **layout):
    from rynn.model.rynn_model import RynnModel

    config = tiny_config(SPEC, tokenizers)
    if layout:
        config = config.with_layout(layout["use_state"], layout["max_text_tokens"], layout["image_size"])
    return RynnModel(config).save_pretrained(folder, tokenizers)


def edit_config(folder, fn):
    path = folder / "config.json"
    data = json.loads(path.read_text())
    fn(data)
    path.write_text(json.dumps(data))


def test_a_saved_folder_keeps_its_layout_without_a_train_config(tmp_path, tokenizers):
    from rynn.policy import RynnPolicy

    folder = save(tmp_path / "m", tokenizers, use_state=False, max_text_tokens=20, image_size=SPEC.image_size)
    assert not (folder / TRAIN_CONFIG_FILE).exists()
    b = load_for_inference(folder)
    assert (b.sample_config.use_state, b.sample_config.max_text_tokens) == (False, 20)
    assert (b.sample_config.history, b.sample_config.chunk, b.image_size) == (1, 2, SPEC.image_size)
    policy = RynnPolicy.from_pretrained(folder, mode="continuous")
    obs = fake_observation(SPEC, image_size=SPEC.image_size)
    del obs["state"]  # a policy trained without the state needs none (it used to default to use_state=True)
    assert policy.select_action(obs).shape == (7,)


def test_an_old_folder_without_a_layout_is_refused_by_name(tmp_path, tokenizers):
    folder = build_tiny_checkpoint(tmp_path / "old", SPEC)
    edit_config(folder, lambda d: d.pop("layout"))
    with pytest.raises(ModelFolderError, match="has no 'layout' section.*written by an older rynn"):
        load_for_inference(folder)


def test_an_old_training_checkpoint_reads_its_train_config_strictly(tmp_path, tokenizers):
    folder = build_tiny_checkpoint(tmp_path / "ckpt", SPEC)
    edit_config(folder, lambda d: d.pop("layout"))
    (folder / TRAIN_CONFIG_FILE).write_text(json.dumps({"data": {"use_state": False, "max_text_tokens": 30}}))
    b = load_for_inference(folder)
    assert (b.sample_config.use_state, b.sample_config.max_text_tokens, b.image_size) == (False, 30, SPEC.image_size)
    (folder / TRAIN_CONFIG_FILE).write_text(json.dumps({"data": {"max_text_tokens": 30}}))
    with pytest.raises(ModelFolderError, match=r"lacks \['use_state'\]"):
        load_for_inference(folder)


def test_a_layout_that_disagrees_with_the_vq_is_refused(tmp_path, tokenizers):
    folder = save(tmp_path / "m", tokenizers, use_state=True, max_text_tokens=48, image_size=2 * SPEC.image_size)
    with pytest.raises(ModelFolderError, match=f"does not match the {SPEC.image_size} px frames of its VQ"):
        load_for_inference(folder)


def test_the_eval_loader_takes_the_render_size_and_state_from_the_layout(tmp_path, tokenizers):
    from rynn.eval.checkpoint_policy import checkpoint_loader

    folder = save(tmp_path / "m", tokenizers, use_state=False, max_text_tokens=48, image_size=SPEC.image_size)
    factory = checkpoint_loader(folder, {})
    assert factory.image_size == SPEC.image_size and factory.state_dim is None
    edit_config(folder, lambda d: d.pop("layout"))
    with pytest.raises(ModelFolderError, match="has no 'layout' section"):  # in the parent, before any worker
        checkpoint_loader(folder, {})
