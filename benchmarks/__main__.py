"""`make bench`: every suite's figures, each beside its target. Misses are marked, not fatal.

`python -m benchmarks bench service` runs only the suites named.
"""

from __future__ import annotations

import importlib
import sys

SUITES = (
    "benchmarks.physics",
    "benchmarks.loadsim",
    "benchmarks.bench",
    "benchmarks.verdict",
    "benchmarks.shaft",
    "benchmarks.store",
    "benchmarks.exports",
    "benchmarks.service",
    "benchmarks.lab",
    "benchmarks.safety",
    "benchmarks.dashboard",
)


def main() -> int:
    missed = 0
    chosen = [f"benchmarks.{name}" for name in sys.argv[1:]] or SUITES
    unknown = [name for name in chosen if name not in SUITES]
    if unknown:
        print(
            f"unknown suite {unknown[0].split('.')[-1]!r}; expected one of "
            + ", ".join(n.split(".")[-1] for n in SUITES),
            file=sys.stderr,
        )
        return 2
    for name in chosen:
        suite = importlib.import_module(name)
        print(f"== {name.split('.')[-1]}: {suite.__doc__.strip().splitlines()[0]}")
        for figure in suite.figures():
            print(figure.line(), flush=True)
            missed += not figure.ok
    print(f"{missed} target(s) missed" if missed else "all targets met")
    return 0  # informational: the machines are shared and noisy; MISS lines say what to look at


if __name__ == "__main__":
    sys.exit(main())
