"""The cells of the command line's tables: a figure, or "n/a" where it does not apply (never
`None`), and the paper's Table 3 figure beside it."""

from __future__ import annotations

CELL = 14  # " 2.37% (1.70%)": E and the paper's figure


def percent(value: float | None) -> str:
    return f"{value * 100:5.2f}%" if value is not None else "  n/a "


def beside_paper(value: float | None, paper: float | None) -> str:
    """E with the paper's figure in brackets, one column wide."""
    return f"{percent(value)} ({percent(paper).strip()})".ljust(CELL)
