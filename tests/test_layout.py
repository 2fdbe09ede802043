"""The architecture holds: the core stands alone, no import cycles, no private names across modules."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ss2d_env", "estimators")
HEAVY = ("gymnasium", "pettingzoo", "torch", "stable_baselines3", "estimators")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(absolute module, imported names, line) of every import in the file, lazy ones included."""
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[: len(base) - node.level + 1]
                mod = ".".join(anchor + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.append((mod, [a.name for a in node.names], node.lineno))
    return out


def _graph() -> dict[str, set[str]]:
    g: dict[str, set[str]] = {m: set() for m in MODULES}
    for name, path in MODULES.items():
        for mod, names, _ in _imports(name, path):
            targets = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in MODULES] or [mod]
            for t in targets:
                while t and t not in MODULES:  # `import a.b.c` of a name defined in a.b
                    t = t.rpartition(".")[0]
                if t and t != name:
                    g[name].add(t)
    return g


def _cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in g:
        if v not in index:
            visit(v)
    return out


def test_cycle_finder_finds_a_planted_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(g) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_core_imports_no_gym_torch_sb3_or_estimators_not_even_lazily():
    bad = []
    for name, path in MODULES.items():
        if not name.startswith("ss2d_env.core"):
            continue
        for mod, _, line in _imports(name, path):
            if mod.split(".")[0] in HEAVY:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {mod}")
            if mod.startswith("ss2d_env.") and not mod.startswith("ss2d_env.core"):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {mod} (outside the core)")
    assert bad == []


def test_import_core_match_loads_none_of_them():
    code = ("import sys, ss2d_env.core.match; "
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("code", [
    "import ss2d_env, gymnasium as gym; gym.make('SS2DVision-v0')",  # ss2d_env first, gymnasium after
    "import gymnasium as gym, ss2d_env; gym.make('SS2DVision-v0')",  # gymnasium first
    "import gymnasium as gym; gym.make('ss2d_env:SS2DVision-v0')",  # gymnasium's module:id form
])
def test_gym_make_after_import(code):
    subprocess.run([sys.executable, "-c", code + "; print('ok')"], check=True, cwd=ROOT, capture_output=True)


def test_package_root_keeps_only_the_entry_points():
    files = sorted(p.name for p in (ROOT / "ss2d_env").glob("*.py"))
    assert files == ["__init__.py", "__main__.py", "cli.py"]


def test_no_private_names_imported_across_modules():
    bad = []
    for name, path in MODULES.items():
        for mod, names, line in _imports(name, path):
            if mod.split(".")[0] not in PACKAGES:
                continue
            for n in names:
                if n.startswith("_") and not n.startswith("__"):
                    bad.append(f"{path.relative_to(ROOT)}:{line} imports {mod}.{n}")
    assert bad == []


def test_known_private_methods_are_not_called_from_outside():
    pattern = re.compile(r"\.(_restart|_kick|_make|_rcg_path)\(")
    bad = [f"{p.relative_to(ROOT)}:{i}" for p in MODULES.values()
           for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert bad == []


def test_repeated_facts_are_named():
    """The never-seen count and the cone table are imported, not rewritten."""
    literal = re.compile(r"count\w*(\[[^]]*\])?\)? *[<>]=? *1000\b|full\([^)]*, -?1000\b"  # COUNT_MAX
                         r"|[(\[]30\.0, 60\.0, 90\.0[)\]]|[(\[]60\.0, 120\.0, 180\.0[)\]]")  # sensor's cone table
    bad = [f"{p.relative_to(ROOT)}:{i}: {line.strip()}" for p in MODULES.values()
           for i, line in enumerate(p.read_text().splitlines(), 1) if literal.search(line)]
    assert bad == []


def test_learned_estimators_come_from_the_registry():
    from estimators import learned_estimators, online_estimators

    assert set(learned_estimators()) >= {"dnn", "lstm", "joint"}
    assert set(online_estimators()) >= {"last_seen", "helios", "kalman"}
    assert not set(learned_estimators()) & set(online_estimators())
    tuples = re.compile(r"\(\s*\"dnn\",\s*\"lstm\",\s*\"joint\"\s*\)")
    bad = [str(p.relative_to(ROOT)) for p in MODULES.values() if tuples.search(p.read_text())]
    assert bad == []
