"""The hard axle identified on the bench: its stiffness and damping from a differential
multisine at spin-up (issue 14), for the shaft filter's model (`shaft_observer`).

With the spindles held at speed, a periodic differential torque ±x(t) is added to the two
motors' commands. The shaft's own law, T_s = k·φ + c·ω_d with ω_d = ω_L − ω_R and the twist
integrated as the filter's model has it (φ[n] = φ[n−1] + Ts·ω_d[n]), is at each frequency the
impedance

    Z(e^{jωTs}) = T_s / Ω_d = c + k·G,   G = Ts / (1 − e^{−jωTs})   (≈ 1/(jω))

between two measured signals: the chamber torque meter and the two speed sensors, sampled in
the same period. The inertias, the motors' delay and lag, the friction and the speed loops that
hold the spindles do not enter it, so the fit needs none of them; J_red only turns c into the
damping ratio ζ = c / (2·sqrt(k·J_red)) that `Axle` carries.

Excitation (the periodic-excitation method: Pintelon & Schoukens, System Identification, 2nd
ed., ch. 2): a multisine of EXCITATION_PERIOD_S with LINES lines at multiples of its frequency
and Schroeder's phases (a low crest factor), applied for 1 + AVERAGED_PERIODS periods; the first
is dropped (the transient), the others' spectra are averaged per line: the sensors' noise, not
periodic, falls by sqrt(AVERAGED_PERIODS), the response does not, and no window is needed. A
last period fades the excitation out (a half cosine), so that the shaft rings less into the
brake step. Measured at the first stop's start (dry runs, 3 MPa, seed 0): cut at once, the
chamber read up to 69 N·m on the twin as built and 276 N·m on a shaft damped at ζ = 0.1; faded,
17 and 152 N·m, which the brake step's controller then damps (the masked start of its E).

Fit: linear least squares of T̄_h = c·W̄_h + k·G_h·W̄_h over the lines (real and imaginary
parts stacked); the residual relative to |T̄| and the parameters' standard errors are reported,
and a fit is accepted only inside ACCEPTANCE's bounds.

The drives' lag and delay from the same periods (`fit_drive_lag`): the mode's balance with the
brakes off gives the differential torque acting, M = J_red·(z − 1)/Ts·Ω_d + T_s
(z = e^{jωTs}), and the differential command sent U reaches it through n periods of delay and
the lag, M = (1 − a)·z⁻ⁿ⁻¹/(1 − a·z⁻¹)·U with a = e^(−Ts/τ_m): linear in a as
M − z⁻ⁿ⁻¹·U = a·(z⁻¹·M − z⁻ⁿ⁻¹·U). The drive's datasheet bounds τ_m only (< 5 ms, ABB); the
delay n is not fitted but measured: the plant's own period plus the link's latency
(`BenchLoop.link_lag_s`: one more period in lockstep, where period k reads the answer to command
k − 1). Fitted alongside τ_m on 20 seeds, n came out 1, 2 or 3 (a period of delay and a
millisecond of lag look alike over 4–28 Hz), and the seeds that found 3 read 10 % chamber E.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, replace

import numpy as np

from trackbench.loadsim.axle import Axle, AxleBench
from trackbench.loadsim.plant import Bench
from trackbench.physics.validation import positive

# assumption: 0.25 s periods put lines every 4 Hz; LINES = 7 spans 4–28 Hz, around the shaft
# mode (10.2 Hz with the nominal k = 200 kN·m/rad and J_red = 48.75 kg·m²; 7.2 Hz at k ×0.5,
# 14.4 Hz at k ×2): above it the speed difference sinks into the sensors' noise (10 lines to
# 40 Hz at 150 N·m: k within 9 %, c within 10 %)
EXCITATION_PERIOD_S = 0.25
LINES = 7
# assumption: 4 averaged periods (8 halve the errors below); with the dropped one and the
# fade-out 1.5 s, once per run
AVERAGED_PERIODS = 4
# assumption: 250 N·m RMS of differential torque (5 % of the drives' 5 kN·m). Measured on the
# two-spindle plant with the nominal sensors, ten seeds per shaft of k ×0.5…×2 and ζ 0.1…0.5
# (tests/loadsim/test_shaft_identification.py): k within 4.6 %, c within 6.2 %, residual ≤ 8 %;
# the shaft carries at most 1.1 kN·m (k ×2, ζ 0.1), a fifth of the chamber meter's range
EXCITATION_RMS_NM = 250.0
# assumption: a fit is used only when it explains its data (residual ≤ 10 % of |T̄|) and its
# stiffness lies within the twin's own bounds of a shaft (bench/truth.py: k ×0.1…×10)
MAX_RESIDUAL = 0.1
STIFFNESS_RANGE = (0.1, 10.0)
# assumption: a drive's lag is believed between 0.1 and 20 ms (F: ABB Technical Guide No. 1, DTC
# drives reach their torque in < 5 ms; bench/truth.py's twin lags 3 ms); outside, or with a
# residual above MAX_RESIDUAL, the loop keeps the configured lag
DRIVE_LAG_RANGE_S = (1e-4, 0.02)


def periods_in_samples(period_s: float) -> int:
    """Samples in one excitation period: EXCITATION_PERIOD_S to the nearest period, and more
    than 2·LINES so that every line is below the Nyquist frequency."""
    positive("period_s", period_s)
    return max(round(EXCITATION_PERIOD_S / period_s), 2 * LINES + 1)


def duration_s(period_s: float) -> float:
    """How long the experiment holds a spin-up: the dropped, averaged and fading periods."""
    return (2 + AVERAGED_PERIODS) * periods_in_samples(period_s) * period_s


def excitation(period_s: float) -> np.ndarray:
    """One period of the multisine (N·m): Σ_h a·cos(2π·h·n/N + φ_h), h = 1…LINES,
    φ_h = −π·h·(h − 1)/LINES (Schroeder), a = EXCITATION_RMS_NM·sqrt(2/LINES)."""
    samples = periods_in_samples(period_s)
    n = np.arange(samples)
    amplitude = EXCITATION_RMS_NM * math.sqrt(2.0 / LINES)
    lines = np.arange(1, LINES + 1)[:, None]
    phases = -math.pi * lines * (lines - 1) / LINES
    return np.asarray(amplitude * np.cos(2.0 * math.pi * lines * n / samples + phases).sum(0))


@dataclass(frozen=True, slots=True)
class DriveFit:
    """The drives' lag the identification found, and whether the loop may use it."""

    lag_s: float
    delay_periods: int  # n: the periods between a command and the motors' lag (given)
    residual: float  # ||M̄ − H·Ū|| / ||M̄|| over the lines
    accepted: bool
    reason: str = ""

    def bench(self, configured: Bench) -> Bench:
        """The configured bench with its drives' identified lag; unchanged if rejected."""
        if not self.accepted:
            return configured
        return replace(configured, motor=replace(configured.motor, lag_s=self.lag_s))

    def describe(self, configured_s: float) -> str:
        found = (
            f"the drives' lag τ_m = {1e3 * self.lag_s:.2f} ms (configured {1e3 * configured_s:g})"
            f" behind {self.delay_periods} period(s) of delay, residual {100 * self.residual:.1f} %"
        )
        return found if self.accepted else f"{found}; not used ({self.reason})"


@dataclass(frozen=True, slots=True)
class ShaftFit:
    """What the identification found, and whether the loop may use it."""

    stiffness_nm_rad: float
    damping_nm_s: float
    damping_ratio: float  # ζ = c / (2·sqrt(k·J_red)) with the configured J_red
    stiffness_se: float  # standard errors of k and c, from the fit's residual
    damping_se: float
    residual: float  # ||T̄ − Z·W̄|| / ||T̄|| over the lines
    lines_hz: tuple[float, float]  # the band the lines span
    accepted: bool
    reason: str = ""  # why not, when not accepted

    def axle(self, configured: Axle) -> Axle:
        """The configured axle with the identified k and ζ; the configured one if rejected."""
        if not self.accepted:
            return configured
        return replace(
            configured, stiffness_nm_rad=self.stiffness_nm_rad, damping_ratio=self.damping_ratio
        )

    def describe(self, configured: Axle) -> str:
        lo, hi = self.lines_hz
        found = (
            f"k = {self.stiffness_nm_rad / 1e3:.1f} ± {self.stiffness_se / 1e3:.1f} kN·m/rad "
            f"(configured {configured.stiffness_nm_rad / 1e3:.1f}), ζ = {self.damping_ratio:.3f} "
            f"(configured {configured.damping_ratio:.3f}), c = {self.damping_nm_s:.0f} ± "
            f"{self.damping_se:.0f} N·m·s/rad, residual {100 * self.residual:.1f} % over "
            f"{LINES} lines {lo:g}–{hi:g} Hz"
        )
        if not self.accepted:
            found = f"{found}; not used ({self.reason}): the loop keeps the configured shaft"
        return found


def line_frequencies(period_s: float) -> np.ndarray:
    """The excitation's lines ω_h = 2π·h/(N·Ts), h = 1…LINES (rad/s)."""
    return 2.0 * math.pi * np.arange(1, LINES + 1) / (periods_in_samples(period_s) * period_s)


def lines(signal: np.ndarray, period_s: float) -> np.ndarray:
    """The averaged periods' spectrum at the excitation's lines (the samples after the dropped
    period, AVERAGED_PERIODS of them)."""
    shape = (AVERAGED_PERIODS, periods_in_samples(period_s))
    return np.asarray(np.fft.rfft(np.reshape(signal, shape), axis=1)[:, 1 : LINES + 1].mean(0))


def fit_shaft(
    chamber_torque_nm: np.ndarray,
    speed_difference_rad_s: np.ndarray,
    period_s: float,
    reduced_inertia_kgm2: float,
    configured: Axle,
) -> ShaftFit:
    """k and c from the averaged periods (the samples after the dropped one), module docstring."""
    positive("reduced_inertia_kgm2", reduced_inertia_kgm2)
    torque, rate = lines(chamber_torque_nm, period_s), lines(speed_difference_rad_s, period_s)
    omega = line_frequencies(period_s)
    integrator = period_s / (1.0 - np.exp(-1j * omega * period_s))
    regressors = np.column_stack([rate, integrator * rate])  # T = c·W + k·G·W
    a = np.vstack([regressors.real, regressors.imag])
    b = np.concatenate([torque.real, torque.imag])
    (c, k), *_ = np.linalg.lstsq(a, b, rcond=None)
    residual = b - a @ np.array([c, k])
    scale = float(np.linalg.norm(b))
    relative = float(np.linalg.norm(residual)) / scale if scale > 0.0 else math.inf
    variance = float(residual @ residual) / (len(b) - 2)
    c_se, k_se = np.sqrt(np.diag(variance * np.linalg.pinv(a.T @ a)))
    ratio = c / (2.0 * math.sqrt(k * reduced_inertia_kgm2)) if k > 0.0 else math.nan
    low, high = (s * configured.stiffness_nm_rad for s in STIFFNESS_RANGE)
    reason = ""
    if not relative <= MAX_RESIDUAL:
        reason = f"its residual is above {100 * MAX_RESIDUAL:g} %"
    elif not low <= k <= high:
        reason = f"k outside ×{STIFFNESS_RANGE[0]:g}…×{STIFFNESS_RANGE[1]:g} of the configured"
    elif not c >= 0.0:
        reason = "a negative damping"
    hz = omega / (2.0 * math.pi)
    return ShaftFit(
        stiffness_nm_rad=float(k),
        damping_nm_s=float(c),
        damping_ratio=float(ratio),
        stiffness_se=float(k_se),
        damping_se=float(c_se),
        residual=relative,
        lines_hz=(float(hz[0]), float(hz[-1])),
        accepted=not reason,
        reason=reason,
    )


def fit_drive_lag(
    chamber_torque_nm: np.ndarray,
    speed_difference_rad_s: np.ndarray,
    command_nm: np.ndarray,
    period_s: float,
    reduced_inertia_kgm2: float,
    delay_periods: int = 1,
) -> DriveFit:
    """τ_m from the averaged periods behind a delay of `delay_periods` (n, measured by the link,
    not fitted): a of M − z⁻ⁿ⁻¹·U = a·(z⁻¹·M − z⁻ⁿ⁻¹·U) by least squares (module docstring), U
    the differential command sent in each period."""
    positive("reduced_inertia_kgm2", reduced_inertia_kgm2)
    z = np.exp(1j * line_frequencies(period_s) * period_s)
    rate, sent = lines(speed_difference_rad_s, period_s), lines(command_nm, period_s)
    acting = reduced_inertia_kgm2 * (z - 1.0) / period_s * rate + lines(chamber_torque_nm, period_s)
    delayed = sent / z ** (delay_periods + 1)
    p, q = acting - delayed, acting / z - delayed
    a = float(np.real(np.vdot(q, p)) / np.real(np.vdot(q, q)))
    model = (1.0 - a) * delayed / (1.0 - a / z)
    residual = float(np.linalg.norm(acting - model) / np.linalg.norm(acting))
    lag = -period_s / math.log(a) if 0.0 < a < 1.0 else math.nan
    low, high = DRIVE_LAG_RANGE_S
    reason = ""
    if not residual <= MAX_RESIDUAL:
        reason = f"its residual is above {100 * MAX_RESIDUAL:g} %"
    elif not low <= lag <= high:
        reason = f"τ_m outside {1e3 * low:g}–{1e3 * high:g} ms"
    return DriveFit(lag, delay_periods, residual, accepted=not reason, reason=reason)


class ShaftIdentification:
    """The experiment, one period at a time: `torque(n)` to add (+ left, − right), `record`
    the period's measurements, then `fit` once `done`."""

    __slots__ = (
        "_chamber",
        "_command",
        "_configured",
        "_period",
        "_reduced",
        "_signal",
        "_speed",
        "sample",
    )

    def __init__(self, period_s: float, reduced_inertia_kgm2: float, configured: Axle) -> None:
        self._signal = excitation(period_s)
        self._period, self._reduced, self._configured = period_s, reduced_inertia_kgm2, configured
        self._chamber: list[float] = []
        self._speed: list[float] = []
        self._command: list[float] = []
        self.sample = 0

    @property
    def done(self) -> bool:
        """The dropped period, the averaged ones and the fade-out are behind."""
        return self.sample >= (2 + AVERAGED_PERIODS) * len(self._signal)

    def torque(self) -> float:
        """The differential torque of this period (N·m): + on the left motor, − on the right."""
        n = len(self._signal)
        x = float(self._signal[self.sample % n])
        fading = self.sample - (1 + AVERAGED_PERIODS) * n
        if fading >= 0:
            x *= 0.5 * (1.0 + math.cos(math.pi * min(fading / n, 1.0)))
        return x

    def record(
        self, chamber_torque_nm: float, speed_difference_rad_s: float, command_nm: float
    ) -> None:
        """This period's chamber torque and ω_L − ω_R, and the differential command (u_L − u_R)/2
        sent after them, the excitation and the speed loops' own (kept for the averaged periods
        only)."""
        n = len(self._signal)
        if n <= self.sample < (1 + AVERAGED_PERIODS) * n:
            self._chamber.append(chamber_torque_nm)
            self._speed.append(speed_difference_rad_s)
            self._command.append(command_nm)
        self.sample += 1

    def fit(self, delay_periods: int = 1) -> tuple[ShaftFit, DriveFit]:
        """The shaft's fit, and the drives' lag from the same periods behind `delay_periods`."""
        chamber, speed, sent = (np.asarray(x) for x in (self._chamber, self._speed, self._command))
        return (
            fit_shaft(chamber, speed, self._period, self._reduced, self._configured),
            fit_drive_lag(chamber, speed, sent, self._period, self._reduced, delay_periods),
        )


def identify_offline(
    rig: AxleBench,
    reduced_inertia_kgm2: float,
    configured: Axle,
    hold_nm: float = 30.0,
    stale_periods: int = 0,
) -> tuple[ShaftFit, DriveFit, float]:
    """The experiment on an offline two-spindle plant (tests, benchmarks), brakes off, each
    motor holding `hold_nm` against its side's friction, its measurements read `stale_periods`
    late (the lockstep link: 1): both fits, and the largest torque the shaft carried meanwhile
    (N·m)."""
    ident = ShaftIdentification(rig.period_s, reduced_inertia_kgm2, configured)
    peak = 0.0
    readings: collections.deque[tuple[float, float]] = collections.deque(maxlen=stale_periods + 1)
    while not ident.done:
        rig.sense(0.0, 0.0)
        peak = max(peak, abs(rig.shaft.torque_nm))
        left, right = rig.left, rig.right
        readings.append((rig.shaft.measured_torque_nm, left.measured_speed - right.measured_speed))
        x = ident.torque()
        ident.record(*readings[0], x)
        rig.step(hold_nm + x, hold_nm - x, 0.0, 0.0)
    shaft, drive = ident.fit(1 + stale_periods)
    return shaft, drive, peak
