"""No literal token id outside the Vocabulary: an AST check over every module of rynn/.

Flagged (a line may opt out with `# token-id-ok: <reason>`, e.g. a library's own option):
- comparing an id-like value (`input_ids`, `labels`, `token`, `*_ids`, `codes`, ...) with an integer literal,
  or testing it for membership in a literal collection of integers;
- adding or subtracting an integer literal (other than 0 and 1) to an id-like value (a hard-coded offset);
- an integer literal given to a keyword or assigned to a name that denotes a token id (`pad_token_id=0`,
  `BOA_ID = 1234`, `IMAGE_OFFSET = 300`).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "rynn"
OWNER = ROOT / "tokenizers" / "vocab.py"
PRAGMA = "token-id-ok"
_SPECIAL = r"(pad|bos|eos|sep|unk|boi|eoi|boa|eoa|bos_state|eos_state|vla|wm)"
ID_LIKE = re.compile(r"^(input_ids|ids|labels|targets|token|tokens|codes|.*_ids|.*_token_ids?|.*_token)$")
NOT_ID = re.compile(r"^(n|num|max|min)_|_(len|length|size|count|dim)$")
ID_NAME = re.compile(
    rf"(token_id|^{_SPECIAL}(_token)?_id$|^{_SPECIAL}$|^(text|image|state|action|code|vocab)_(offset|start)$|_id_offset$)",
    re.IGNORECASE,
)


def _terminal(node: ast.AST) -> str | None:
    """The identifier an expression names: x, a.x, x[...] -> 'x'; batch["labels"] -> 'labels'."""
    while isinstance(node, ast.Subscript):
        key = node.slice
        if isinstance(key, ast.Constant) and isinstance(key.value, str):
            return key.value
        node = node.value
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def _id_like(node: ast.AST) -> bool:
    name = _terminal(node)
    return bool(name) and bool(ID_LIKE.match(name.lower())) and not NOT_ID.search(name.lower())


def _int_literal(node: ast.AST) -> int | None:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _int_literal(node.operand)
        return None if inner is None else (-inner if isinstance(node.op, ast.USub) else inner)
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return node.value
    return None


def _int_collection(node: ast.AST) -> bool:
    elts = getattr(node, "elts", None) if isinstance(node, (ast.Tuple, ast.List, ast.Set)) else None
    return bool(elts) and all(_int_literal(e) is not None for e in elts)


def _violations(node: ast.AST) -> list[str]:
    if isinstance(node, ast.Compare):
        sides = [node.left, *node.comparators]
        if any(_id_like(s) for s in sides) and any(_int_literal(s) is not None or _int_collection(s) for s in sides):
            return ["id compared with an integer literal"]
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        for a, b in ((node.left, node.right), (node.right, node.left)):
            lit = _int_literal(b)
            if _id_like(a) and lit is not None and abs(lit) > 1:
                return [f"hard-coded offset {lit} on an id"]
    if isinstance(node, ast.keyword) and node.arg and ID_NAME.search(node.arg) and _int_literal(node.value) is not None:
        return [f"literal id passed as {node.arg}="]
    if isinstance(node, (ast.Assign, ast.AnnAssign)) and _int_literal(node.value) is not None:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        names = [_terminal(t) for t in targets]
        if any(n and ID_NAME.search(n) for n in names):
            return [f"literal id assigned to {names}"]
    return []


def find_literal_ids(source: str, filename: str = "<snippet>") -> list[str]:
    """Messages `file:line: what` for every literal token id in `source`."""
    lines = source.splitlines()
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        line = getattr(node, "lineno", None) or getattr(getattr(node, "value", None), "lineno", 0)
        if line and PRAGMA in lines[line - 1]:
            continue
        found += [f"{filename}:{line}: {msg}" for msg in _violations(node)]
    return found


BAD = [
    "if input_ids[0] == 3: pass",
    "mask = batch['labels'] != -100",
    "x = token in (5, 6, 7)",
    "codes = codes + 1024",
    "g = local_ids - 300",
    "cfg = LlamaConfig(pad_token_id=0, bos_token_id=1)",
    "BOA_ID = 1234",
    "IMAGE_OFFSET = 300",
    "self.eos_token_id = 2",
    "y = (ids == 0).sum()",
]
GOOD = [
    "if input_ids[0] == vocab.special('bos'): pass",
    "mask = labels != IGNORE_INDEX",
    "if len(ids) == 0: pass",
    "n = ids.shape[0] + 2",
    "x = max_tokens + 4",
    "nxt = token_positions + 1",
    "cfg = LlamaConfig(pad_token_id=vocab.special('pad'))",
    "bos_id=-1  # token-id-ok: sentencepiece option",
    "steps = 3",
    "batch_size = 64",
]


@pytest.mark.parametrize("snippet", BAD)
def test_checker_flags_literal_ids(snippet):
    assert find_literal_ids(snippet), snippet


@pytest.mark.parametrize("snippet", GOOD)
def test_checker_accepts_ids_from_the_vocabulary(snippet):
    assert not find_literal_ids(snippet), snippet


def test_no_literal_token_ids_in_rynn():
    files = [p for p in sorted(ROOT.rglob("*.py")) if p != OWNER]
    assert len(files) > 10, f"expected to scan the rynn package, found {len(files)} files under {ROOT}"
    found = [v for p in files for v in find_literal_ids(p.read_text(), str(p.relative_to(ROOT.parent)))]
    assert not found, "literal token ids outside rynn/tokenizers/vocab.py:\n" + "\n".join(found)
