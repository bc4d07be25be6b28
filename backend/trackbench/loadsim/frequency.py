"""Frequency response of each variant's discrete loop: G_1(e^{jωTs})/G_em(e^{jωTs}), and poles.

Linear blocks of the 1 kHz loop (friction and resistances are disturbances, left out; the bench
model of (d) equals the bench):

    C(z)   = (b0·z + b1)/(z − 1)               Tustin PI
    P_m(z) = (1 − a)/(z·(z − a))               one-period delay, motor lag (a = e^{−Ts/τ_m})
    I(z)   = Ts/(J·(z − 1)),  G_em(z) = Ts/(J_em·(z − 1))   forward Euler, as plant and target

    (a) G_1 = I·(1 + P_m·C·G_em)/(1 + I·P_m·C)
    (b) G_1 = I·(1 − P_m + P_m·C·G_em)/(1 + I·P_m·C)
    (c) G_1 = I·(1 − P_m + P_m·C·C_comp·G_em)/(1 + I·P_m·C),
        C_comp = 1 + J·(1 − z⁻¹)/Ts·F(z)/C(z),  F(z) = (1 − f)/(1 − f·z⁻¹), f = e^{−Ts/τ_f}
    (d) G_1 = I·(1 + z⁻²·(J/J_em − 1 + J·K_d·G_em))/(1 + z⁻²·I·J·K_d)
        (the lag inversion makes the model's motor torque T_req two periods late; the PI sees
        no error when the model is exact)

The bandwidth is the highest frequency below which |G_1/G_em| stays within 1 ± 5 % and its
phase within ±5°.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy import signal

from trackbench.arrays import Array
from trackbench.loadsim.controllers import Variant
from trackbench.loadsim.tuning import Design

ComplexArray = npt.NDArray[np.complex128]
MAGNITUDE_BAND = 0.05  # issue 3: ±5 % magnitude
PHASE_BAND_DEG = 5.0  # issue 3: ±5° phase


def _pi(design: Design) -> tuple[float, float]:
    h = design.bench.period_s
    return design.kp + 0.5 * design.ki * h, -(design.kp - 0.5 * design.ki * h)


def _decay(design: Design) -> float:
    return math.exp(-design.bench.period_s / design.bench.motor.lag_s)


def response(
    design: Design, vehicle_inertia_kgm2: float, variant: Variant, omega_rad_s: Array
) -> ComplexArray:
    """G_1/G_em of one variant at the angular frequencies ω (rad/s), z = e^{jωTs}."""
    h, j = design.bench.period_s, design.inertia_kgm2
    z = np.exp(1j * np.asarray(omega_rad_s, dtype=np.float64) * h)
    b0, b1 = _pi(design)
    a = _decay(design)
    c = (b0 * z + b1) / (z - 1.0)
    pm = (1.0 - a) / (z * (z - a))
    i = h / (j * (z - 1.0))
    g_em = h / (vehicle_inertia_kgm2 * (z - 1.0))
    if variant == "a":
        g1 = i * (1.0 + pm * c * g_em) / (1.0 + i * pm * c)
    elif variant == "b":
        g1 = i * (1.0 - pm + pm * c * g_em) / (1.0 + i * pm * c)
    elif variant == "c":
        f = math.exp(-h / design.filter_s)
        filt = (1.0 - f) / (1.0 - f / z)
        comp = 1.0 + j * (1.0 - 1.0 / z) / h * filt / c
        g1 = i * (1.0 - pm + pm * c * comp * g_em) / (1.0 + i * pm * c)
    else:
        k = design.model_gain_per_s
        late = z**-2
        g1 = i * (1.0 + late * (j / vehicle_inertia_kgm2 - 1.0 + j * k * g_em))
        g1 = g1 / (1.0 + late * i * j * k)
    return np.asarray(g1 / g_em, dtype=np.complex128)


def bandwidth_hz(design: Design, vehicle_inertia_kgm2: float, variant: Variant) -> float:
    """Highest frequency (Hz) up to which G_1/G_em stays within ±5 % and ±5°; Nyquist if never."""
    nyquist = 0.5 / design.bench.period_s
    f = np.logspace(-2, math.log10(nyquist), 4000)
    r = response(design, vehicle_inertia_kgm2, variant, 2.0 * math.pi * f)
    bad = (np.abs(np.abs(r) - 1.0) > MAGNITUDE_BAND) | (
        np.abs(np.degrees(np.angle(r))) > PHASE_BAND_DEG
    )
    if not bad.any():
        return float(nyquist)
    first = int(np.argmax(bad))
    return float(f[first - 1]) if first > 0 else 0.0


def closed_loop_poles(design: Design, variant: Variant) -> ComplexArray:
    """Poles (z) of every internal loop and filter of a variant; all inside |z| < 1 if stable.

    Speed loop 1 + I·P_m·C = 0: J·(z − 1)²·z·(z − a) + Ts·(1 − a)·(b0·z + b1) = 0, for all.
    (c) adds C⁻¹'s pole −b1/b0 and F's pole f; (d) adds the model loop z²·(z − 1) + K_d·Ts = 0.
    """
    h, j = design.bench.period_s, design.inertia_kgm2
    b0, b1 = _pi(design)
    a = _decay(design)
    den = np.polymul(np.polymul([1.0, -1.0], [1.0, -1.0]), np.polymul([1.0, 0.0], [1.0, -a]))
    char = np.polyadd(j * den, h * (1.0 - a) * np.array([b0, b1]))
    poles = [np.roots(char)]
    if variant == "c":
        poles.append(np.array([-b1 / b0, math.exp(-h / design.filter_s)]))
    if variant == "d":
        poles.append(np.roots([1.0, -1.0, 0.0, design.model_gain_per_s * h]))
    return np.asarray(np.concatenate(poles), dtype=np.complex128)


def speed_loop_margins(design: Design) -> tuple[float, float]:
    """(phase margin in degrees, crossover in rad/s) of the speed loop I·P_m·C, via scipy.signal."""
    h, j = design.bench.period_s, design.inertia_kgm2
    b0, b1 = _pi(design)
    a = _decay(design)
    den = j * np.polymul(np.polymul([1.0, -1.0], [1.0, -1.0]), [1.0, -a, 0.0])
    num = h * (1.0 - a) * np.array([0.0, 0.0, 0.0, b0, b1])  # same degree: freqz reads z⁻¹
    w, resp = signal.freqz(num, den, worN=np.logspace(-5, math.log10(math.pi), 20000))
    mag = np.abs(resp)
    k = int(np.argmax(mag < 1.0))
    return float(180.0 + np.degrees(np.angle(resp[k]))), float(w[k] / h)
