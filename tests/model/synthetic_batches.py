"""Synthetic collated batches that follow docs/CONTRACTS.md (a miniature of rynn.data's sample layouts)."""

from __future__ import annotations

import torch

from rynn.constants import IGNORE_INDEX, KIND_VLA, KIND_WM, SEG_ACTION, SEG_PAD, SEG_PROMPT, SEG_TARGET
from rynn.tokenizers.vocab import Vocabulary

K, A, IMG_TOKENS, TEXT_TOKENS = 3, 7, 6, 4


class SampleBuilder:
    """Appends (token, segment, carries-loss) triples; a miniature of the data pipeline's sample layout."""

    def __init__(self, vocab: Vocabulary, gen: torch.Generator) -> None:
        self.vocab, self.gen = vocab, gen
        self.ids: list[int] = []
        self.seg: list[int] = []
        self.loss: list[bool] = []

    def special(self, name: str, seg: int, loss: bool = False) -> None:
        self.add([self.vocab.special(name)], seg, loss)

    def rand(self, modality: str, n: int, seg: int, loss: bool = False) -> None:
        size = self.vocab.sizes[modality]
        local = torch.randint(0, size, (n,), generator=self.gen).tolist()
        self.add(self.vocab.to_global(modality, local), seg, loss)

    def add(self, ids: list[int], seg: int, loss: bool) -> None:
        self.ids += ids
        self.seg += [seg] * len(ids)
        self.loss += [loss] * len(ids)


def vla_sample(vocab: Vocabulary, gen: torch.Generator) -> SampleBuilder:
    s = SampleBuilder(vocab, gen)
    for name in ("bos", "vla"):
        s.special(name, SEG_PROMPT)
    s.rand("text", TEXT_TOKENS, SEG_PROMPT)
    s.special("sep", SEG_PROMPT)
    s.special("bos_state", SEG_PROMPT)
    s.rand("state", 8, SEG_PROMPT)
    s.special("eos_state", SEG_PROMPT)
    s.special("boi", SEG_PROMPT)
    s.rand("image", IMG_TOKENS, SEG_PROMPT)
    s.special("eoi", SEG_PROMPT)
    s.special("sep", SEG_PROMPT)
    for j in range(K):
        s.special("boa", SEG_ACTION + j, loss=True)
        s.rand("action", A, SEG_ACTION + j, loss=True)
        s.special("eoa", SEG_ACTION + j, loss=True)
    s.special("eos", SEG_TARGET, loss=True)
    return s


def wm_sample(vocab: Vocabulary, gen: torch.Generator) -> SampleBuilder:
    s = SampleBuilder(vocab, gen)
    for name in ("bos", "wm"):
        s.special(name, SEG_PROMPT)
    s.rand("text", TEXT_TOKENS, SEG_PROMPT)
    s.special("sep", SEG_PROMPT)
    s.special("boi", SEG_PROMPT)
    s.rand("image", IMG_TOKENS, SEG_PROMPT)
    s.special("eoi", SEG_PROMPT)
    s.special("boa", SEG_PROMPT)
    s.rand("action", A, SEG_PROMPT)
    s.special("eoa", SEG_PROMPT)
    s.special("sep", SEG_PROMPT)
    s.special("boi", SEG_TARGET, loss=True)
    s.rand("image", IMG_TOKENS, SEG_TARGET, loss=True)
    s.special("eoi", SEG_TARGET, loss=True)
    s.special("eos", SEG_TARGET, loss=True)
    return s


def make_batch(vocab: Vocabulary, n_vla: int = 2, n_wm: int = 2, seed: int = 0) -> dict[str, torch.Tensor]:
    """A right-padded collated batch of VLA then WM samples (the last VLA sample has one padded chunk step)."""
    gen = torch.Generator().manual_seed(seed)
    samples = [vla_sample(vocab, gen) for _ in range(n_vla)] + [wm_sample(vocab, gen) for _ in range(n_wm)]
    b, t = len(samples), max(len(s.ids) for s in samples)
    batch = {
        "input_ids": torch.full((b, t), vocab.special("pad"), dtype=torch.long),
        "labels": torch.full((b, t), IGNORE_INDEX, dtype=torch.long),
        "segment_ids": torch.full((b, t), SEG_PAD, dtype=torch.long),
        "kind": torch.tensor([KIND_VLA] * n_vla + [KIND_WM] * n_wm),
        "actions": torch.zeros(b, K, A),
        "action_mask": torch.zeros(b, K, dtype=torch.bool),
    }
    for i, s in enumerate(samples):
        n = len(s.ids)
        batch["input_ids"][i, :n] = torch.tensor(s.ids)
        batch["segment_ids"][i, :n] = torch.tensor(s.seg)
        batch["labels"][i, :n] = torch.where(torch.tensor(s.loss), torch.tensor(s.ids), IGNORE_INDEX)
    batch["actions"][:n_vla] = torch.rand(n_vla, K, A, generator=gen) * 2 - 1
    batch["action_mask"][:n_vla] = True
    if n_vla:
        batch["action_mask"][n_vla - 1, -1] = False
    return batch
