"""The layout contract: imports point one way between the packages, and no file imports
itself back through a circle (every import counts, also those inside functions)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: folder of the repository -> the package it installs as (pyproject's package-dir).
FOLDERS = {
    "ri_gym": "ri_gym",
    "baselines": "ri_gym.baselines",
    "training": "ri_gym.training",
    "reproduction": "ri_gym.reproduction",
    "policy_bench": "ri_gym.policy_bench",
    "ri_cli": "ri_gym.cli",
}
#: layer (its folder) -> the layers it may import (its own included).
ALLOWED = {
    "ri_gym": {"ri_gym"},
    "baselines": {"ri_gym", "baselines"},
    "training": {"ri_gym", "baselines", "training"},
    "reproduction": {"ri_gym", "baselines", "reproduction"},
    "policy_bench": {"ri_gym", "baselines", "training", "policy_bench"},
    "ri_cli": {"ri_gym", "baselines", "training", "reproduction", "policy_bench", "ri_cli"},
}


def _layer(module: str) -> str:
    """The folder a dotted module name lives in (the longest installed prefix wins)."""
    best = max((f for f, pkg in FOLDERS.items() if module == pkg or module.startswith(pkg + ".")),
               key=lambda f: len(FOLDERS[f]))
    return best


def _modules() -> dict[str, Path]:
    out = {}
    for folder, pkg in FOLDERS.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            parts = parts[:-1] if parts[-1] == "__init__" else parts
            out[".".join((pkg, *parts))] = path
    return out


def _imports(path: Path, name: str, known: set[str]) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def test_imports_point_down_the_layers_only() -> None:
    mods = _modules()
    bad = []
    for name, path in mods.items():
        layer = _layer(name)
        for target in _imports(path, name, set(mods)):
            if _layer(target) not in ALLOWED[layer]:
                bad.append(f"{name} -> {target}")
    assert not bad, bad


def test_no_import_circles_between_files() -> None:
    mods = _modules()
    graph = {
        n: {t for t in _imports(p, n, set(mods)) if not n.startswith(t + ".")}
        for n, p in mods.items()
    }
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt] if nxt in stack else [node, nxt])
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, cycles


def test_every_module_is_used() -> None:
    """No orphan module: each is imported, named (hyperparameter files, entry points) or run."""
    mods = _modules()
    texts = {name: path.read_text(encoding="utf-8") for name, path in mods.items()}
    texts |= {str(p): p.read_text(encoding="utf-8")
              for p in ROOT.glob("training/**/*.yml")}
    texts["pyproject"] = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    imported = set()
    for name, path in mods.items():
        imported |= _imports(path, name, set(mods))
    unused = []
    for name in mods:
        if name in imported or any(name == m.rpartition(".")[0] for m in imported):
            continue
        leaf = name.rpartition(".")[2]
        named = any(other != name and (name in text or f".{leaf} import" in text
                                       or ("import_module" in text and f'"{leaf}"' in text))
                    for other, text in texts.items())
        runnable = 'if __name__ == "__main__"' in texts[name]
        if not (named or runnable or leaf == "__init__"):
            unused.append(name)
    assert not unused, unused
