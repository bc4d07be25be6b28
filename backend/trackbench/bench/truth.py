"""The twin's own truth: how its hardware deviates from the nominal models (issue 13).

The controllers and the reference vehicle use the nominal bench and brakes (`loadsim.plant.Bench`,
`physics.brakes.BrakeSystem`); the twin is that hardware as built, and differs from it the way a
real bench does (../shared/design/twin-truth.md). E is then a measurement: of the load
simulation where the hardware differs in the bench (inertia, shaft, drive), of the reference's
brake model where it differs in the brakes. Every deviation is a field here, with its source;
`TwinTruth.nominal()` is a twin equal to the nominal models (as before issue 13).

Sources: F — a published figure; I — an inference, an assumption stated as such.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from trackbench.loadsim.plant import Motor
from trackbench.physics.brakes import BrakeSystem, fade
from trackbench.physics.validation import ParameterError

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class TwinTruth:
    """The twin's deviations from nominal. Scales are factors on the nominal value."""

    # I: 1: the brake model the reference uses was identified on this bench at commissioning (a
    # torque sweep over pressure), so its mean friction is the pads'. The material's own range,
    # μ 0.35–0.55 (F: Kateel sintered datasheet), is what a model from elsewhere could be off
    # by; the defect table tries +10 %
    brake_mu_scale: float = 1.0
    # μ ∝ (V/V_ref)^b (F: Rhee, SAE 740415, b in −0.25…+0.25; sintered Fe-Cu rises with
    # speed, F: Ferrer et al., Wear 268 (2010)); I: b = 0.01 about the model's 500 rpm
    mu_speed_exponent: float = 0.01
    mu_reference_rpm: float = 500.0  # I: the middle of the mechanical brake's band (Fig. 27)
    # fade: as the model has it (BrakeSystem: F: sintered pads stable to 450 °C, Kateel; I: −10 %
    # per 100 K beyond it); the defect table tries an earlier onset
    fade_onset_c: float = 450.0
    fade_per_100k: float = 0.10
    # the brakes' dynamics as built: I: as the model has them (BrakeSystem: the retarder's τ
    # 40 ms, F: Telma's ≈ 120 ms switching ≈ 3τ; the valve's dead time 10 ms, I: servo valves
    # 10–30 ms), identified at commissioning as the friction is; each ms off costs ≈ 4.5 % of
    # torque E at a 3 MPa onset (45 N·m/ms), as the defect table shows
    retarder_time_constant_s: float = 0.04
    pressure_dead_time_s: float = 0.01
    # F: HBK T40B, bandwidth up to 6 kHz: well under one period
    torque_meter_delay_s: float = 0.0
    # I: ±1 % of the flywheels' nominal inertia (ECE R90 allows ±5 % for a test's set-up)
    flywheel_inertia_scale: float = 1.01
    # I: a shaft with its couplings within 10 % of its nominal stiffness (unknown until
    # identified; the defect table tries ×0.5 and ×2)
    shaft_stiffness_scale: float = 0.9
    # I: the couplings' damping ratio, the least known of the shaft's figures (elastomer
    # couplings vary with temperature and wear), 20 % above the nominal ζ = 0.3
    shaft_damping_scale: float = 1.2
    # F: ABB Technical Guide No. 1: DTC drives reach their torque in < 5 ms; nominal 2 ms
    motor_lag_s: float = 0.003

    def __post_init__(self) -> None:
        for name, low, high in BOUNDS:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and low <= value <= high):  # NaN fails too
                raise ParameterError(f"twin.{name}", f"a number in [{low:g}, {high:g}]", value)

    @classmethod
    def nominal(cls) -> TwinTruth:
        """No deviation at all: the twin is the nominal models."""
        brakes = BrakeSystem()
        return cls(
            brake_mu_scale=1.0,
            mu_speed_exponent=0.0,
            fade_onset_c=brakes.fade_onset_c,
            fade_per_100k=brakes.fade_per_100k,
            retarder_time_constant_s=brakes.retarder_time_constant_s,
            pressure_dead_time_s=brakes.pressure_dead_time_s,
            torque_meter_delay_s=0.0,
            flywheel_inertia_scale=1.0,
            shaft_stiffness_scale=1.0,
            shaft_damping_scale=1.0,
            motor_lag_s=Motor().lag_s,
        )

    def with_changes(self, changes: dict[str, float]) -> TwinTruth:
        """This truth with `changes` ({field: value}); ParameterError names an unknown field."""
        for name in changes:
            if name not in FIELDS:
                raise ParameterError(f"twin.{name}", f"one of {', '.join(FIELDS)}", name)
        return dataclasses.replace(self, **{k: float(v) for k, v in changes.items()})

    def as_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def mu_factor(self, speed_rad_s: float, disc_c: float) -> float:
        """The pads' friction against the brake model's: scale × speed law × fade."""
        rpm = max(abs(speed_rad_s) * RPM_PER_RAD_S, MU_FLOOR_RPM)
        speed = (rpm / self.mu_reference_rpm) ** self.mu_speed_exponent
        return float(
            self.brake_mu_scale * speed * fade(self.fade_onset_c, self.fade_per_100k, disc_c)
        )


MU_FLOOR_RPM = 50.0  # I: below this the speed law is held (static friction, not V^b → 0)
#: (field, lowest, highest): what a bench could be, and no wilder
BOUNDS = (
    ("brake_mu_scale", 0.5, 1.5),
    ("mu_speed_exponent", -0.25, 0.25),
    ("mu_reference_rpm", 50.0, 2000.0),  # TWIN_TRUTH carries ±2147
    ("fade_onset_c", 100.0, 1000.0),
    ("fade_per_100k", 0.0, 1.0),
    ("retarder_time_constant_s", 0.0, 1.0),
    ("pressure_dead_time_s", 0.0, 0.2),
    ("torque_meter_delay_s", 0.0, 0.1),
    ("flywheel_inertia_scale", 0.8, 1.2),
    ("shaft_stiffness_scale", 0.1, 10.0),
    ("shaft_damping_scale", 0.0, 10.0),
    ("motor_lag_s", 0.0005, 0.05),
)
FIELDS = tuple(name for name, _, _ in BOUNDS)
TRUTHS = {"default": TwinTruth(), "nominal": TwinTruth.nominal()}


def truth_of(base: str, changes: dict[str, float]) -> TwinTruth:
    """One of TRUTHS with `changes`; ParameterError naming the bad field or the unknown base."""
    if base not in TRUTHS:
        raise ParameterError("twin_truth", f"one of {', '.join(TRUTHS)}", base)
    return TRUTHS[base].with_changes(changes)


SEED_MAX = 2**32 - 1  # TWIN_CLOCK's TwinSeed


def split_seed(changes: dict[str, float]) -> tuple[dict[str, float], int | None]:
    """`changes` without `seed` (the sensors' noise seed, set beside the truth, not in it), and
    that seed; ParameterError when it is no integer in 0…2³²−1."""
    rest = {k: v for k, v in changes.items() if k != "seed"}
    if "seed" not in changes:
        return rest, None
    seed = changes["seed"]
    if not (float(seed).is_integer() and 0 <= seed <= SEED_MAX):
        raise ParameterError("twin.seed", f"an integer in [0, {SEED_MAX}]", seed)
    return rest, int(seed)


def run_seed(seed: int, twin_seed: int | None) -> int:
    """The noise seed of a run given `seed` (0 when not given) and twin-set's `seed`: the one
    given; ParameterError (twin.seed) when both are given and differ."""
    if twin_seed is None:
        return seed
    if seed not in (0, twin_seed):
        raise ParameterError("twin.seed", f"{seed}, the seed given beside it, or none", twin_seed)
    return twin_seed


def parse_twin_set(specs: list[str]) -> dict[str, float]:
    """`NAME=VALUE` items (the CLI's --twin-set) as {name: value}; ParameterError if bad."""
    changes: dict[str, float] = {}
    for spec in specs:
        name, sep, text = spec.partition("=")
        if not sep:
            raise ParameterError("twin-set", "NAME=VALUE", spec)
        try:
            changes[name.strip()] = float(text)
        except ValueError:
            raise ParameterError(f"twin.{name.strip()}", "a number", text) from None
    return changes
