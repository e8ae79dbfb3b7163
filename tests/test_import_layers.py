"""The package's import direction: every module imports only from its own layer or the layers below it.

Layers, lowest first (README.md, Layout). An import inside `if __name__ == "__main__":` is an entry
point, like the CLI, and is not a dependency. A new upward import fails this test; the remaining known ones are
listed in KNOWN with what removes them, and the test also fails when one of them is gone (so the list shrinks).
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "rynn"
LAYERS = [
    {"rynn.constants"},
    {"rynn.config"},
    {"rynn.sim", "rynn.observation"},
    {"rynn.tokenizers"},
    {"rynn.data"},
    {"rynn.model"},
    {"rynn.decoding", "rynn.loading", "rynn.runs"},
    {"rynn.policy", "rynn.world_model", "rynn.refine"},
    {"rynn.eval"},
    {"rynn.integrations"},
    {"rynn.train", "rynn.training", "rynn.pipeline"},
    {"rynn.cli"},
    {"rynn.testing"},  # helpers for tests and benchmarks: may use anything
]
# (importing module, imported unit): upward imports that remain, and what removes them.
KNOWN: set[tuple[str, str]] = set()  # none left: add one only with what removes it


def unit(module: str) -> str:
    """The layer unit of a module: rynn.<first part>."""
    return ".".join(module.split(".")[:2])


def rank(module: str) -> int:
    for i, layer in enumerate(LAYERS):
        if unit(module) in layer:
            return i
    raise AssertionError(f"{module} is in no layer of tests/test_import_layers.py: add its unit to LAYERS")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_main_guard(node: ast.AST) -> bool:
    return (isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
            and isinstance(node.test.left, ast.Name) and node.test.left.id == "__name__")


def imports(tree: ast.AST) -> list[str]:
    """Every rynn module a file imports (at any depth: lazy imports count), outside its __main__ guard."""
    found, stack = [], [tree]
    while stack:
        node = stack.pop()
        if is_main_guard(node):
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "rynn" \
                and node.level == 0:
            found += [f"{node.module}.{a.name}" if node.module == "rynn" else node.module for a in node.names]
        elif isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "rynn"]
        stack.extend(ast.iter_child_nodes(node))
    return found


def upward_imports() -> set[tuple[str, str]]:
    bad = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        src = module_name(path)
        if src == "rynn":
            continue
        for dst in imports(ast.parse(path.read_text())):
            if unit(dst) != unit(src) and rank(dst) > rank(src):
                bad.add((src, unit(dst)))
    return bad


def test_every_import_points_down_the_layers():
    bad = upward_imports()
    assert bad - KNOWN == set(), f"imports that point up the layers: {sorted(bad - KNOWN)}"
    assert KNOWN - bad == set(), f"fixed, so remove them from KNOWN: {sorted(KNOWN - bad)}"


def test_the_checker_sees_lazy_imports_and_skips_entry_points():
    tree = ast.parse("def f():\n    from rynn.cli.eval import main\nif __name__ == '__main__':\n    import rynn.cli\n")
    assert imports(tree) == ["rynn.cli.eval"]
    assert rank("rynn.cli.eval") > rank("rynn.policy") > rank("rynn.model.config") > rank("rynn.constants")
