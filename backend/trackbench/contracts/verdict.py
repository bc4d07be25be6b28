"""A run's verdict, one rule for the run list and the report alike."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

Verdict = Literal["pass", "fail", "incomplete", "no verdict"]
VERDICTS: tuple[Verdict, ...] = ("pass", "fail", "incomplete", "no verdict")


def run_verdict(status: str, stop_verdicts: Sequence[str | None]) -> Verdict:
    """fail if a stop failed; incomplete if the run did not complete (its stops all passed);
    pass if it completed and every stop passed; "no verdict" when it completed comparing none."""
    if any(v != "pass" for v in stop_verdicts):
        return "fail"
    if status != "completed":
        return "incomplete"
    return "pass" if stop_verdicts else "no verdict"
