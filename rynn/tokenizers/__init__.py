"""Tokenizers of rynn's shared vocabulary: image VQ, text BPE, state/action bins, and the Vocabulary itself."""

from rynn.tokenizers.state_action import StateActionConfig, StateActionTokenizer
from rynn.tokenizers.text import TextConfig, TextTokenizer, TextTooLongError
from rynn.tokenizers.tokenizer_set import TokenizerSet
from rynn.tokenizers.vocab import SPECIALS, Vocabulary, VocabularyMismatch
from rynn.tokenizers.vq import VQConfig, VQTokenizer

__all__ = [
    "SPECIALS",
    "StateActionConfig",
    "StateActionTokenizer",
    "TextConfig",
    "TextTokenizer",
    "TextTooLongError",
    "TokenizerSet",
    "VQConfig",
    "VQTokenizer",
    "Vocabulary",
    "VocabularyMismatch",
]
