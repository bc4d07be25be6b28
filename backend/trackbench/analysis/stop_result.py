"""What one stop's analysis gives: its row of the Table 3 style table and what that rests on.

`ChannelError` (E of one channel, with the link's latency and without), `Fidelity` (the load
simulation against its own vehicle) and `StopResult` (a stop's channels, its verdict, the
attribution of what its E measures), with the figures they are judged by: the acceptance limit,
the paper's Table 3, the tolerances of the brake model and of the fitted lag. stops.py computes
them; they are held apart from it (issue 16's 400 lines) so that the report and the catalogue
read the table and its rules without the analysis.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

ACCEPTANCE_LIMIT = 0.05  # physics.md §5: E_max < 5 % per channel
CHANNELS = ("left_torque", "right_torque", "speed", "chamber_torque")
#: physics.md §5, Table 3 of the paper: E_max its bench reached (left, right torque, speed)
TABLE3 = {
    "horizontal": {"left_torque": 0.017, "right_torque": 0.016, "speed": 0.009},
    "longitudinal": {"left_torque": 0.023, "right_torque": 0.032, "speed": 0.029},
    "lateral": {"left_torque": 0.035, "right_torque": 0.027, "speed": 0.035},
}
# a brake within this of its model is the model's (the meters' class and the pads' spread)
BRAKE_MODEL_TOLERANCE = 0.02
# a fitted lag within this of the applied one is the fit's own scatter (measured: 0–1.1 ms on
# the default and nominal twins over the paper plan, issue 13's defect table)
LAG_TOLERANCE_S = 0.002
VERDICT_CHANNELS = ("left_torque", "right_torque", "speed")  # the paper's Table 3


@dataclass(frozen=True)
class ChannelError:
    """E of one channel: with the link's latency and without, what was masked and removed."""

    e_max: float | None
    masked: int
    removed: int
    note: str = ""
    rms: float | None = None  # RMS of bench − reference over the compared samples, channel unit
    e_max_unaligned: float | None = None  # the bench read at the reference's own samples
    lag_s: float = 0.0  # the latency applied: the link's, measured
    # bench − reference over the whole stop in the channel's unit (error.py step 6): what a
    # reference near zero (T_d at 1 and 2 MPa) leaves for E to divide by
    difference_rms: float | None = None
    difference_peak: float | None = None


@dataclass(frozen=True)
class Fidelity:
    """The load simulation against its own vehicle: the worse spindle's speed E against the
    emulated target; the inertia the brakes felt on the bench against the vehicle's; the rig's
    own inertia (motor, brake and the spindles' nominal friction against its speed) against its
    nominal; how long the
    loading motor was at its limit, where no controller can follow."""

    speed_e_max: float | None
    speed_rms_rpm: float | None
    inertia_error: float | None  # J_bench / J_vehicle − 1, from the same torques
    rig_inertia_error: float | None = None  # J_rig identified / J_rig nominal − 1
    motor_at_limit_s: float = 0.0
    # the shaft against the load simulation's own T_d (the hard axle's controller, issue 14):
    # E where T_d is large enough, and the difference in N·m over the whole stop
    chamber_e_max: float | None = None
    chamber_rms_nm: float | None = None

    def as_json(self) -> dict[str, float | None]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class StopResult:
    """One row group of the Table 3 style table, and what it rests on."""

    road: str
    pressure_mpa: float
    channels: dict[str, ChannelError]
    fidelity: Fidelity | None = None
    brake_model: dict[str, float | None] = field(default_factory=dict)  # per side, a fraction
    fitted_lag_s: dict[str, float | None] = field(default_factory=dict)  # reported, not applied
    fit_at_bound: dict[str, bool] = field(default_factory=dict)
    reference: str = "nominal models"  # or "measurement"
    limit: float = ACCEPTANCE_LIMIT

    @property
    def e_max(self) -> dict[str, float | None]:
        return {name: ch.e_max for name, ch in self.channels.items()}

    @property
    def rms_error(self) -> dict[str, float | None]:
        """Per channel, in its unit (N·m, rpm): where a reference is small, E says less."""
        return {name: ch.rms for name, ch in self.channels.items()}

    @property
    def verdict(self) -> str:
        """pass when each Table 3 channel has an E below the limit (chamber torque is reported)."""
        values = [self.channels[name].e_max for name in VERDICT_CHANNELS]
        return "pass" if all(e is not None and e < self.limit for e in values) else "fail"

    @property
    def attribution(self) -> str:
        """What the vehicle-equivalence E measures here, in a sentence (empty: the load
        simulation, as it should)."""
        parts = []
        off = {side: d for side, d in self.brake_model.items() if d is not None}
        if any(abs(d) > BRAKE_MODEL_TOLERANCE for d in off.values()):
            deviations = ", ".join(f"{d:+.1%} ({side})" for side, d in off.items())
            parts.append(
                f"the bench's brakes give {deviations} of the reference's brake model at the "
                "same line pressure and speed: this stop's vehicle-equivalence E measures the "
                "brake model's calibration, not the load simulation"
            )
        applied = self.channels["left_torque"].lag_s
        late = {k: v - applied for k, v in self.fitted_lag_s.items() if v is not None}
        if any(abs(v) > LAG_TOLERANCE_S for v in late.values()):
            shifts = ", ".join(
                f"{v * 1e3:+.1f} ms ({k.removesuffix('_torque')})" for k, v in late.items()
            )
            parts.append(
                f"the bench's torques trail the reference by {shifts} beyond the link's latency "
                "(fitted, not applied): a delay in the brakes' actuation or in the torque "
                "meters that the reference's brake model lacks"
            )
        fid = self.fidelity
        if fid is not None and fid.speed_e_max is not None and fid.speed_e_max >= self.limit:
            parts.append(
                f"the load simulation does not follow its vehicle (speed E {fid.speed_e_max:.1%}"
                + (
                    f"; the loading motor at its limit for {fid.motor_at_limit_s:.2f} s: beyond "
                    "what the bench can reproduce)"
                    if fid.motor_at_limit_s > 0
                    else ")"
                )
            )
        return "; ".join(parts)

    def as_json(self) -> dict[str, Any]:
        """The stop's row of the Table 3 style table, the paper's figures beside it."""
        return {
            "road": self.road,
            "pressure_mpa": self.pressure_mpa,
            "reference": self.reference,
            "e_max": self.e_max,
            "e_max_unaligned": {k: c.e_max_unaligned for k, c in self.channels.items()},
            "lag_s": {k: c.lag_s for k, c in self.channels.items()},
            "fitted_lag_s": self.fitted_lag_s,
            "fit_at_bound": self.fit_at_bound,
            "masked": {k: c.masked for k, c in self.channels.items()},
            "removed": {k: c.removed for k, c in self.channels.items()},
            "rms_error": self.rms_error,
            "difference_rms": {k: c.difference_rms for k, c in self.channels.items()},
            "difference_peak": {k: c.difference_peak for k, c in self.channels.items()},
            "fidelity": self.fidelity.as_json() if self.fidelity else None,
            "brake_model": self.brake_model,
            "attribution": self.attribution,
            "verdict": self.verdict,
            "limit": self.limit,
            "table3": TABLE3.get(self.road),
            "notes": {k: c.note for k, c in self.channels.items() if c.note},
        }
