"""The twin's fault injection for tests: what a fault is, which one acts when, what it does to
a frame's signals.

Faults are scheduled in seconds after the first command frame: drop or delay frames, freeze or
spike a sensor signal, stop answering, press the e-stop button. `trackbench twin --fault` parses
them; the node (bench/twin.py) and its transmitter (bench/twin_send.py) ask which are active as
the frames go out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

FaultKind = Literal["drop", "delay", "freeze", "spike", "silence", "estop"]
FAULT_KINDS: tuple[FaultKind, ...] = ("drop", "delay", "freeze", "spike", "silence", "estop")


@dataclass(frozen=True)
class Fault:
    """One injected fault: from `at_s` for `duration_s` (inf: for good) after the first command.

    `target` is a frame name (drop, delay; "*" for all frames) or a DBC signal name (freeze,
    spike); `value` is the delay in seconds or the spike added to the signal.
    """

    kind: FaultKind
    at_s: float = 0.0
    duration_s: float = float("inf")
    target: str = "*"
    value: float = 0.0

    @classmethod
    def parse(cls, text: str) -> Fault:
        """From `kind=drop,target=MEAS_FAST_LEFT,at=1.0,duration=0.5` (ValueError if bad)."""
        fields_ = dict(part.split("=", 1) for part in text.split(",") if "=" in part)
        kind = fields_.pop("kind", "")
        if kind not in FAULT_KINDS:
            raise ValueError(f"fault kind: expected one of {', '.join(FAULT_KINDS)}, got {kind!r}")
        names = {"at": "at_s", "duration": "duration_s", "target": "target", "value": "value"}
        values: dict[str, object] = {}
        for key, raw in fields_.items():
            if key not in names:
                raise ValueError(f"fault key: expected one of {', '.join(names)}, got {key!r}")
            values[names[key]] = raw if key == "target" else float(raw)
        return cls(kind, **values)  # type: ignore[arg-type]

    def active(self, t_s: float) -> bool:
        return self.at_s <= t_s < self.at_s + self.duration_s


def active_fault(
    faults: tuple[Fault, ...], kind: FaultKind, t_s: float, target: str = "*"
) -> Fault | None:
    """The first of `faults` of `kind` aimed at `target` (or at everything) active at `t_s`, the
    time after the first command (negative before it)."""
    for fault in faults:
        if fault.kind == kind and fault.target in ("*", target) and fault.active(t_s):
            return fault
    return None


def freeze_and_spike(
    faults: tuple[Fault, ...], values: dict[str, float], t_s: float, frozen: dict[str, float]
) -> None:
    """Freeze or spike the signals a fault names, in place; `frozen` holds a frozen signal's
    value from the frame its fault began in until the fault ends."""
    for signal in list(values):
        if active_fault(faults, "freeze", t_s, signal):
            values[signal] = frozen.setdefault(signal, values[signal])
        else:
            frozen.pop(signal, None)
        spike = active_fault(faults, "spike", t_s, signal)
        if spike:
            values[signal] += spike.value
