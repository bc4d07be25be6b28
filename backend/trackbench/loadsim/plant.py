"""The bench plant of one side: spindle inertia, spindle friction, loading motor, sensors.

    J·dω/dt = T + M0(ω) + T_m           (physics.md §4, Fig. 22b; J = J0 + engaged flywheels)

T is the test piece's torque on the spindle (the brake: negative), M0 the spindle's own friction
(Coulomb + viscous + quadratic, opposing ω) and T_m the loading motor's torque after a one-period
transport delay and a first-order lag τ_m·dT_m/dt = u_delayed − T_m. The motor drive limits its
command by torque, power and speed. Speed and torque sensors add seeded Gaussian noise and
quantise. Every period: `sense(T)` samples the sensors, the loop computes its command, then
`step(u, T)` advances the plant by one period (forward Euler for ω, the same rule the target uses,
so an ideal bench matches the target sample for sample).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field, replace

from trackbench.physics.brakes import RPM_PER_RAD_S
from trackbench.physics.validation import ParameterError, finite, non_negative, positive

RAD_S_PER_RPM = 1.0 / RPM_PER_RAD_S
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class Friction:
    """Spindle friction M0 (N·m), opposing rotation: −(c + v·|ω| + q·ω²)·sign(ω)."""

    coulomb_nm: float = 15.0  # assumption: bearings and seals of a ~100 kg·m² spindle
    viscous_nm_s: float = 0.05  # assumption: N·m per rad/s, ~8 N·m at 1500 rpm
    quadratic_nm_s2: float = 5e-4  # assumption: windage of the flywheels, ~12 N·m at 1500 rpm

    def __post_init__(self) -> None:
        for name in ("coulomb_nm", "viscous_nm_s", "quadratic_nm_s2"):
            non_negative(name, getattr(self, name))

    def torque(self, speed_rad_s: float) -> float:
        """M0(ω), signed: negative while ω > 0, zero at rest (static friction is the clamp)."""
        w = abs(speed_rad_s)
        if w == 0.0:
            return 0.0
        m = self.coulomb_nm + (self.viscous_nm_s + self.quadratic_nm_s2 * w) * w
        return -m if speed_rad_s > 0.0 else m

    def scaled(self, factor: float) -> Friction:
        """The same law with every coefficient times `factor` (an as-built bench's deviation)."""
        positive("friction factor", factor)
        return Friction(
            self.coulomb_nm * factor, self.viscous_nm_s * factor, self.quadratic_nm_s2 * factor
        )


@dataclass(frozen=True, slots=True)
class Motor:
    """The loading motor and its drive, at the spindle."""

    lag_s: float = 0.002  # issue 3: motor torque lag 2 ms
    # assumption: sized for the Table 2 roads at 1–3 MPa: the 10° grade's share alone is 2.7 kN·m
    # at the spindle (420 kW at 1500 rpm), the 3 MPa transfer-torque split 3.3 kN·m per side
    torque_limit_nm: float = 5000.0
    power_limit_w: float = 800e3  # assumption: an 800 kW PMSM loading motor, 5 kN·m to 1530 rpm
    speed_limit_rad_s: float = 3000.0 * RAD_S_PER_RPM  # assumption: twice the 1500 rpm test speed

    def __post_init__(self) -> None:
        for name in ("lag_s", "torque_limit_nm", "power_limit_w", "speed_limit_rad_s"):
            positive(name, getattr(self, name))

    def limit(self, torque_nm: float, speed_rad_s: float) -> float:
        """The command the drive accepts: |T| ≤ T_max, |T·ω| ≤ P_max, no drive beyond ω_max."""
        w = abs(speed_rad_s)
        cap = self.torque_limit_nm
        if w * cap > self.power_limit_w:
            cap = self.power_limit_w / w
        if w >= self.speed_limit_rad_s and torque_nm * speed_rad_s > 0.0:
            return 0.0
        if torque_nm > cap:
            return cap
        if torque_nm < -cap:
            return -cap
        return torque_nm


@dataclass(frozen=True, slots=True)
class Sensors:
    """Speed and torque sensors of one side; a zero noise or resolution switches that part off."""

    speed_noise_rad_s: float = 0.1 * RAD_S_PER_RPM  # physics.md §5: 0.1 rpm RMS
    speed_resolution_rad_s: float = 0.01 * RAD_S_PER_RPM  # physics.md §5: 0.01 rpm
    torque_noise_nm: float = 5.0  # physics.md §5: 0.1 % of a 5 kN·m full scale, RMS
    # assumption: physics.md names a 5 kN·m meter, but the 3 MPa stop puts ~9 kN·m on the spindle;
    # the meter's range must cover it, so 10 kN·m full scale with the same 5 N·m noise.
    torque_full_scale_nm: float = 10_000.0
    torque_bits: int = 16  # physics.md §5: 16 bit over ± full scale
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("speed_noise_rad_s", "speed_resolution_rad_s", "torque_noise_nm"):
            non_negative(name, getattr(self, name))
        positive("torque_full_scale_nm", self.torque_full_scale_nm)
        if not (isinstance(self.torque_bits, int) and 2 <= self.torque_bits <= 32):
            raise ParameterError(
                "torque_bits", "a whole number of bits in [2, 32]", self.torque_bits
            )

    @classmethod
    def ideal(cls) -> Sensors:
        """Noise-free, unquantised sensors (analytic tests)."""
        return cls(0.0, 0.0, 0.0, torque_bits=32)

    @property
    def torque_resolution_nm(self) -> float:
        """One count: 2·FS / 2^bits."""
        return 2.0 * self.torque_full_scale_nm / 2.0**self.torque_bits


@dataclass(frozen=True, slots=True)
class Bench:
    """One side of the bench: base inertia, its flywheels, friction, motor and sensors."""

    # assumption: J0 = rotor of the loading motor, shaft, brake disc and torque meter
    base_inertia_kgm2: float = 10.0
    # assumption: a binary set in 12.5 kg·m² steps, 97.5 kg·m² in all with the base (issue 3: "a
    # spindle of about 100 kg·m²"), just below the 101.6 kg·m² of the default vehicle's wheel.
    flywheels_kgm2: tuple[float, ...] = (12.5, 25.0, 50.0)
    friction: Friction = field(default_factory=Friction)
    motor: Motor = field(default_factory=Motor)
    sensors: Sensors = field(default_factory=Sensors)
    period_s: float = 0.001  # issue 3: the 1 kHz control loop

    def __post_init__(self) -> None:
        positive("base_inertia_kgm2", self.base_inertia_kgm2)
        positive("period_s", self.period_s)
        wheels = self.flywheels_kgm2
        if not (isinstance(wheels, tuple) and all(finite(j) and j > 0 for j in wheels)):
            raise ParameterError("flywheels_kgm2", "a tuple of positive inertias", wheels)

    def inertia(self, engaged: tuple[bool, ...]) -> float:
        """J = J0 + Σ engaged J_FW (kg·m²)."""
        if len(engaged) != len(self.flywheels_kgm2):
            raise ParameterError(
                "engaged", f"one flag per flywheel ({len(self.flywheels_kgm2)})", engaged
            )
        return self.base_inertia_kgm2 + sum(
            j for j, on in zip(self.flywheels_kgm2, engaged, strict=True) if on
        )


def engaged(bench: Bench, period_s: float, inertia_kgm2: float | None) -> tuple[Bench, float]:
    """The bench at a loop body's `period_s` and each side's inertia, J0 + engaged flywheels
    (None: all engaged), both checked: what the two-spindle loop bodies are designed for."""
    positive("period_s", period_s)
    if period_s != bench.period_s:
        bench = replace(bench, period_s=period_s)
    if inertia_kgm2 is None:  # the twin's default: every flywheel engaged (Commands.flywheels)
        inertia_kgm2 = bench.inertia((True,) * len(bench.flywheels_kgm2))
    positive("inertia_kgm2", inertia_kgm2)
    return bench, inertia_kgm2


class BenchPlant:
    """State of one side: ω, the motor's torque, its delayed command, the last sensor samples."""

    __slots__ = (
        "_decay",
        "_delayed",
        "_friction",
        "_inv_inertia",
        "_limit",
        "_period",
        "_rng",
        "_speed_lsb",
        "_speed_noise",
        "_torque_fs",
        "_torque_lsb",
        "_torque_noise",
        "inertia_kgm2",
        "measured_speed",
        "measured_torque",
        "motor_torque",
        "speed",
    )

    def __init__(self, bench: Bench, inertia_kgm2: float, speed_rad_s: float) -> None:
        positive("inertia_kgm2", inertia_kgm2)
        non_negative("speed_rad_s", speed_rad_s)
        s = bench.sensors
        self.inertia_kgm2 = inertia_kgm2
        self._inv_inertia = 1.0 / inertia_kgm2
        self._period = bench.period_s
        self._decay = math.exp(-bench.period_s / bench.motor.lag_s)  # exact for a held command
        self._friction = bench.friction.torque
        self._limit = bench.motor.limit
        self._rng = random.Random(s.seed)
        self._speed_noise, self._speed_lsb = s.speed_noise_rad_s, s.speed_resolution_rad_s
        self._torque_noise, self._torque_lsb = s.torque_noise_nm, s.torque_resolution_nm
        self._torque_fs = s.torque_full_scale_nm
        self.speed = speed_rad_s
        self.motor_torque = 0.0
        self._delayed = 0.0
        self.measured_speed = speed_rad_s
        self.measured_torque = 0.0

    @property
    def next_motor_torque(self) -> float:
        """T_m one period ahead: already fixed by the delayed command (N·m)."""
        return self._decay * self.motor_torque + (1.0 - self._decay) * self._delayed

    @property
    def lag_decay(self) -> float:
        """a = exp(−Ts/τ_m), the motor lag's pole in z."""
        return self._decay

    def sense(self, test_torque_nm: float) -> None:
        """Sample both sensors now: value + N(0, σ²), rounded to the resolution, torque clipped.

        One Box–Muller pair per period gives both sensors' noise (two C-level uniforms instead
        of two pure-Python `gauss` calls: this runs every period).
        """
        rng = self._rng.random
        radius = math.sqrt(-2.0 * math.log(1.0 - rng()))
        angle = TWO_PI * rng()
        w = self.speed + self._speed_noise * radius * math.cos(angle)
        if self._speed_lsb:
            w = round(w / self._speed_lsb) * self._speed_lsb
        t = test_torque_nm + self._torque_noise * radius * math.sin(angle)
        t = round(t / self._torque_lsb) * self._torque_lsb
        fs = self._torque_fs
        self.measured_speed = w
        self.measured_torque = fs if t > fs else (-fs if t < -fs else t)

    def cut_torque(self) -> None:
        """Safe torque off: the drive's gates open, its torque and the queued command are gone."""
        self.motor_torque = 0.0
        self._delayed = 0.0

    def step(self, command_nm: float, test_torque_nm: float) -> float:
        """Advance one period under the motor command u and test torque T; returns the new ω.

        The spindle turns one way only: the brakes and friction hold it at rest (ω ≥ 0).
        """
        w = self.speed
        acting = self.motor_torque
        a = self._decay
        self.motor_torque = a * acting + (1.0 - a) * self._delayed
        self._delayed = self._limit(command_nm, w)  # reaches the lag one period later
        w += self._period * self._inv_inertia * (test_torque_nm + self._friction(w) + acting)
        self.speed = w if w > 0.0 else 0.0
        return self.speed
