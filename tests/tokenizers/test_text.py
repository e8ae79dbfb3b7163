"""Text tokenizer: BPE on task strings, round trip, max length, save/load and loading an existing .model."""

import pytest

from rynn.tokenizers.text import TextConfig, TextTokenizer, TextTooLongError

TASKS = ["put the red block in the bowl", "open the top drawer of the cabinet", "turn on the stove"]


@pytest.fixture(scope="module")
def tok() -> TextTokenizer:
    return TextTokenizer.train(TASKS, TextConfig(vocab_size=400, max_tokens=16))


def test_encode_decode_round_trip_including_unseen_characters(tok):
    for text in TASKS + ["pick up the zebra-striped mug, then stop!"]:
        ids = tok.encode(text, max_tokens=100)
        assert all(0 <= i < len(tok) for i in ids)
        assert tok.decode(ids) == text


def test_bpe_merges_the_training_words(tok):
    assert len(tok.encode(TASKS[0])) < len(TASKS[0]) / 2


def test_too_long_text_fails_naming_the_length(tok):
    with pytest.raises(TextTooLongError, match=r"encodes to \d+ tokens, more than max_tokens=16"):
        tok.encode(" ".join(TASKS * 3))
    with pytest.raises(TypeError, match="expected text of type str"):
        tok.encode(3)
    with pytest.raises(ValueError, match="text ids must lie in"):
        tok.decode([len(tok)])


def test_save_load_and_model_file_round_trip(tok, tmp_path):
    tok.save(tmp_path / "t")
    again = TextTokenizer.load(tmp_path / "t")
    assert len(again) == len(tok) and again.encode(TASKS[1]) == tok.encode(TASKS[1])
    from_file = TextTokenizer.train([], TextConfig(model_file=str(tmp_path / "t" / "text.model")))
    assert from_file.encode(TASKS[2]) == tok.encode(TASKS[2])


def test_optional_corpus_file_is_used(tmp_path):
    corpus = tmp_path / "corpus.txt"
    corpus.write_text("microwave " * 50 + "\n" + "microwave oven door\n" * 20)
    with_corpus = TextTokenizer.train(TASKS, TextConfig(vocab_size=320, corpus_file=str(corpus)))
    without = TextTokenizer.train(TASKS, TextConfig(vocab_size=320))
    assert len(with_corpus.encode("microwave")) < len(without.encode("microwave"))


def test_empty_corpus_and_missing_files_fail():
    with pytest.raises(ValueError, match="empty corpus"):
        TextTokenizer.train(["", "  "])
    with pytest.raises(FileNotFoundError, match="model_file not found"):
        TextTokenizer.train([], TextConfig(model_file="/nonexistent/text.model"))
