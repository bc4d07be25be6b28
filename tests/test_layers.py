"""The layers only point down (issue 16): a package imports its own modules and those of the
layers below it, never a layer above and never a sibling of its own layer.

    sched_slice      the fair scheduler's slice, through sched_setattr(2): no project imports
    arrays, pacing   the array types and the loop's clock
    physics          the paper's equations and parameters
    contracts        what crosses processes: channels, events, messages, plans (a step's road
                     is a physics Road), the verdict rule
    loadsim          the bench plant and the load-simulation controllers
    bench            the CAN protocol, the twin and its hub
    worker           the 1 kHz loop, safety, the recorder
    analysis, store  E and the reports; the database (neither imports the other)
    service          runs, followers, accounts, the compute pool
    api              HTTP and WebSocket
    cli              the commands (and `python -m trackbench` above them)
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "backend" / "trackbench"
LAYERS: tuple[frozenset[str], ...] = tuple(
    frozenset(names)
    for names in (
        ("sched_slice",),
        ("arrays", "pacing"),
        ("physics",),
        ("contracts",),
        ("loadsim",),
        ("bench",),
        ("worker",),
        ("analysis", "store"),
        ("service",),
        ("api",),
        ("cli",),
        ("__main__",),
    )
)


def layer_of(package: str) -> int:
    return next(rank for rank, names in enumerate(LAYERS) if package in names)


def imported(path: Path) -> list[tuple[int, str]]:
    """(line, top package) of every trackbench import in a module, those inside functions
    too (a lazy import is a dependency all the same)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "trackbench" and len(parts) > 1:
                found.append((node.lineno, parts[1]))
    return found


def upward_imports(root: Path) -> list[str]:
    """Each import under `root` that points up or sideways, as `file:line: a → b`."""
    wrong = []
    for path in sorted(root.rglob("*.py")):
        relative = path.relative_to(root)
        if relative.parts == ("__init__.py",):
            continue
        package = relative.parts[0].removesuffix(".py")
        for line, target in imported(path):
            if target != package and layer_of(target) >= layer_of(package):
                wrong.append(f"{relative}:{line}: {package} → {target}")
    return wrong


def test_every_package_has_a_layer():
    packages = {p.name.removesuffix(".py") for p in ROOT.iterdir() if p.name != "__init__.py"}
    packages -= {"__pycache__", "py.typed"}
    assert packages <= set().union(*LAYERS), packages - set().union(*LAYERS)


def test_no_import_points_up_or_sideways():
    assert upward_imports(ROOT) == []


@pytest.mark.parametrize(
    ("package", "source", "caught"),
    [
        ("loadsim", "from trackbench.analysis import error\n", "loadsim → analysis"),
        ("store", "def f():\n    import trackbench.analysis.report\n", "store → analysis"),
        ("service", "from trackbench.api.auth import COOKIE\n", "service → api"),
    ],
)
def test_the_check_catches_an_upward_import(tmp_path, package, source, caught):
    (tmp_path / package).mkdir()
    (tmp_path / package / "bad.py").write_text(source)
    (tmp_path / "physics.py").write_text("from trackbench.arrays import Array\n")  # down: fine
    assert [w.split(": ", 1)[1] for w in upward_imports(tmp_path)] == [caught]
