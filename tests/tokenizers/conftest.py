"""Fixtures for the tokenizer tests: the shared synthetic dataset and tokenizer set."""

from fixtures.rynn_data import synthetic_dataset, synthetic_source, tiny_tokenizers, token_cache  # noqa: F401
