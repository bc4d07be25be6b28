"""`trackbench loadsim --pressure-mpa 1,2,3` (or `all`): the stop at each pressure, as an
operator reads it — a progress line on a terminal (stop n of N, elapsed and left), then one
table row per pressure with the paper's Table 3 figure beside the speed's E (the loadsim stop is
on the horizontal road) and "n/a" where a figure does not apply; `--json` gives the summaries
as a list, and no progress line.
"""

from __future__ import annotations

import math
import time
from typing import Any, TextIO

from trackbench.analysis.stop_result import TABLE3
from trackbench.cli.cells import CELL, beside_paper, percent
from trackbench.cli.errors import UsageError
from trackbench.cli.progress import CLEAR_LINE, clock

PRESSURES_MPA = (1.0, 2.0, 3.0)  # Section 5.3


def pressures(text: str) -> tuple[float, ...]:
    """ "2" → (2.0,); "1,3" → (1.0, 3.0); "all" → Section 5.3's three."""
    if text == "all":
        return PRESSURES_MPA
    chosen = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            value = math.nan
        if value not in PRESSURES_MPA:
            raise UsageError(
                f"--pressure-mpa: expected 1, 2 or 3 (Section 5.3), a list such as 1,3, "
                f"or all; got {text!r}"
            )
        chosen.append(value)
    return tuple(dict.fromkeys(chosen))


class SweepProgress:
    """ "stop 2 of 3 (2 MPa) · 0:05 elapsed, ≈ 0:05 left" on `stream`, the time left as the
    stops so far took each."""

    def __init__(self, total: int, stream: TextIO) -> None:
        self.total, self.stream = total, stream
        self._started = time.monotonic()

    def stop(self, number: int, pressure_mpa: float) -> None:
        elapsed = time.monotonic() - self._started
        done = number - 1
        left = f"≈ {clock(elapsed / done * (self.total - done))} left" if done else "time left …"
        line = f"stop {number} of {self.total} ({pressure_mpa:g} MPa) · {clock(elapsed)} elapsed"
        self.stream.write(f"{CLEAR_LINE}{line}, {left}")
        self.stream.flush()

    def done(self) -> None:
        self.stream.write(CLEAR_LINE)
        self.stream.flush()


def _number(value: float | None, spec: str, width: int) -> str:
    return format(value, spec).rjust(width) if value is not None else "n/a".rjust(width)


def sweep_table(reports: list[dict[str, Any]]) -> str:
    """One row per pressure: speed E_max (the paper's), the chamber torque's E_max and RMS
    difference (the axle only, and only with a side at its adhesion limit), the peak T_d, the
    peak motor torque and the inertia the bench presents, as an error."""
    paper = TABLE3["horizontal"]["speed"]
    head = (
        f"{'p/MPa':>5}  {'speed E_max':<{CELL}}  {'chamber E':>9}  {'RMS N·m':>7}  "
        f"{'peak T_d':>8}  {'peak motor':>10}  {'inertia':>7}"
    )
    lines = ["the paper's Table 3 speed figure (horizontal road) in brackets:", head]
    for r in reports:
        motor = r["peak_motor_torque_nm"]  # the axle's per side
        motor = max(motor.values()) if isinstance(motor, dict) else motor
        lines.append(
            f"{r['pressure_mpa']:5.1f}  {beside_paper(r['speed_e_max'], paper)}  "
            f"{percent(r.get('chamber_torque_e_max')):>9}  "
            f"{_number(r.get('chamber_torque_rms_error_nm'), '.1f', 7)}  "
            f"{_number(r.get('peak_transfer_torque_nm'), '.0f', 8)}  "
            f"{_number(motor, '.0f', 10)}  "
            f"{percent(r['inertia_error']):>7}"
        )
    return "\n".join(lines)
