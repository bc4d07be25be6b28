"""Code stays easy to see (issue 16): no module over 400 lines, no function over 60, in the
backend, the frontend, the tests and the benchmarks.

The exceptions below are today's, each at most its present size: a ratchet that lets them only
shrink (a new long module or function, or one of these growing, fails here). They are loop
bodies and integrators whose steps read best in one place, each with its reason beside it.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("backend", "frontend", "tests", "benchmarks")
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
LONG_MODULES: dict[str, int] = {}  # every module is within the limit
LONG_FUNCTIONS = {
    # the stop's integration loop: each state equation of physics.md §3 once per step
    "backend/trackbench/physics/simulation.py:simulate_stop": 114,
    # the quasi-static balance of a block of states, vectorised: physics.md §2 in its order
    "backend/trackbench/physics/quasistatic.py:_evaluate_block": 73,
}


def sources() -> list[Path]:
    return sorted(
        path
        for top in SOURCES
        for path in (ROOT / top).rglob("*")
        if path.suffix in (".py", ".js") and "node_modules" not in path.parts
    )


def module_sizes() -> dict[str, int]:
    return {str(p.relative_to(ROOT)): len(p.read_text().splitlines()) for p in sources()}


def function_sizes() -> dict[str, int]:
    """`file:Class.function` → its lines, for every Python function (methods by their class)."""
    sizes = {}
    for path in sources():
        if path.suffix != ".py":
            continue
        tree = ast.parse(path.read_text())
        for parent in ast.walk(tree):
            for node in ast.iter_child_nodes(parent):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    owner = f"{parent.name}." if isinstance(parent, ast.ClassDef) else ""
                    key = f"{path.relative_to(ROOT)}:{owner}{node.name}"
                    sizes[key] = node.end_lineno - node.lineno + 1  # type: ignore[operator]
    return sizes


def over(sizes: dict[str, int], limit: int, allowed: dict[str, int]) -> list[str]:
    return [
        f"{name}: {size} lines (at most {allowed.get(name, limit)})"
        for name, size in sizes.items()
        if size > allowed.get(name, limit)
    ]


def test_no_module_is_longer_than_400_lines_or_than_it_was():
    assert over(module_sizes(), MAX_MODULE_LINES, LONG_MODULES) == []


def test_no_function_is_longer_than_60_lines_or_than_it_was():
    assert over(function_sizes(), MAX_FUNCTION_LINES, LONG_FUNCTIONS) == []


def test_the_exceptions_still_exist_and_are_still_long():
    """An exception that was split or removed leaves the lists (the ratchet tightens)."""
    modules, functions = module_sizes(), function_sizes()
    stale = [n for n in LONG_MODULES if modules.get(n, 0) <= MAX_MODULE_LINES]
    stale += [n for n in LONG_FUNCTIONS if functions.get(n, 0) <= MAX_FUNCTION_LINES]
    assert stale == []


def test_the_check_catches_a_long_function_and_a_grown_exception():
    assert over({"a.py:f": 61}, MAX_FUNCTION_LINES, {}) == ["a.py:f: 61 lines (at most 60)"]
    assert over({"b.py": 455}, MAX_MODULE_LINES, {"b.py": 454}) == ["b.py: 455 lines (at most 454)"]
