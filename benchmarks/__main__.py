"""`make bench`: every suite's figures, each beside its target. Misses are marked, not fatal."""

from __future__ import annotations

import importlib
import sys

SUITES = (
    "benchmarks.physics",
    "benchmarks.loadsim",
    "benchmarks.bench",
    "benchmarks.store",
    "benchmarks.service",
    "benchmarks.dashboard",
)


def main() -> int:
    missed = 0
    for name in SUITES:
        suite = importlib.import_module(name)
        print(f"== {name.split('.')[-1]}: {suite.__doc__.strip().splitlines()[0]}")
        for figure in suite.figures():
            print(figure.line(), flush=True)
            missed += not figure.ok
    print(f"{missed} target(s) missed" if missed else "all targets met")
    return 0  # informational: the machines are shared and noisy; MISS lines say what to look at


if __name__ == "__main__":
    sys.exit(main())
