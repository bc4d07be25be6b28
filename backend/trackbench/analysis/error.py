"""Error E between a bench channel and the vehicle's, computed one fixed way (physics.md §5).

    E = (x_bench − x_vehicle)/x_vehicle           (a fraction; ×100 for %)

so that a figure means the same in every run and cannot be tuned by the choice of mask:

1. both series are the measured signals, sampled together (aligned in time);
2. isolated spikes are removed from each by a Hampel filter (window 51 samples, 3 scaled MADs:
   a sample farther than 3·1.4826·MAD from its window's median is replaced by that median) and
   counted as `removed` — before the low-pass, which would otherwise smear a spike into its
   neighbours;
3. both are low-pass filtered identically (2nd-order Butterworth run forwards and backwards, so
   without phase shift; cut-off 20 Hz);
4. the first and last 25 ms are masked: the zero-phase filter has no data beyond them, and its
   start-up transient (three time constants of the 20 Hz cut-off) is no error of the bench;
   E is also undefined where the vehicle's value is near zero (before braking, at standstill):
   samples with |x_vehicle| < 10 % of that channel's peak are masked; both counted as `masked`;
5. E_max = max |E| over the rest; the RMS of x_bench − x_vehicle over the same samples is given
   in the channel's unit;
6. the difference in the channel's unit over every sample but the edges, RMS and peak: for a
   channel whose reference passes through zero (the transfer torque T_d: 10 % of a 110 N·m
   peak at 2 MPa, nothing at 1 MPa), where a relative E divides by almost nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from trackbench.arrays import Array, BoolArray
from trackbench.physics.validation import ParameterError

CUTOFF_HZ = 20.0  # physics.md §5: one documented cut-off
FLOOR_FRACTION = 0.10  # physics.md §5: mask |x_vehicle| < 10 % of the channel's peak
EDGE_S = 0.025  # 3/(2π·20 Hz): the filter's settling at either end of the series
HAMPEL_WINDOW = 51  # physics.md §5: samples
HAMPEL_SIGMAS = 3.0  # physics.md §5: scaled MADs
MAD_SCALE = 1.4826  # MAD → σ for Gaussian data


@dataclass(frozen=True, slots=True)
class RelativeError:
    """E of one channel; `error` is E per sample (NaN where masked)."""

    error: Array
    e_max: float  # fraction; NaN when every sample is masked
    rms_error: float  # RMS of x_bench − x_vehicle over the unmasked samples, channel unit
    masked: int
    removed: int  # Hampel replacements, both series together
    samples: int
    difference_rms: float  # step 6: x_bench − x_vehicle over all but the edges, channel unit
    difference_peak: float  # step 6: its largest magnitude


def hampel(
    x: Array, window: int = HAMPEL_WINDOW, sigmas: float = HAMPEL_SIGMAS
) -> tuple[Array, BoolArray]:
    """(x with outliers replaced by their window median, outlier mask); the ends are reflected."""
    if window < 3 or window % 2 == 0:
        raise ParameterError("window", "an odd number of samples ≥ 3", window)
    x = np.asarray(x, dtype=np.float64)
    half = window // 2
    if x.size <= half:
        return x.copy(), np.zeros(x.shape, dtype=bool)
    windows = np.lib.stride_tricks.sliding_window_view(np.pad(x, half, mode="reflect"), window)
    median = np.median(windows, axis=1)
    mad = np.median(np.abs(windows - median[:, None]), axis=1)
    outlier = np.abs(x - median) > sigmas * MAD_SCALE * mad
    return np.where(outlier, median, x), outlier


def lowpass(x: Array, sample_rate_hz: float, cutoff_hz: float = CUTOFF_HZ) -> Array:
    """Zero-phase 2nd-order Butterworth low-pass (forwards and backwards)."""
    if not 0 < cutoff_hz < 0.5 * sample_rate_hz:
        raise ParameterError(
            "cutoff_hz", f"a cut-off in (0, {0.5 * sample_rate_hz:g}) Hz", cutoff_hz
        )
    sos = signal.butter(2, cutoff_hz, fs=sample_rate_hz, output="sos")
    return np.asarray(signal.sosfiltfilt(sos, np.asarray(x, dtype=np.float64)), dtype=np.float64)


def relative_error(
    bench: Array,
    vehicle: Array,
    sample_rate_hz: float,
    *,
    cutoff_hz: float = CUTOFF_HZ,
    floor_fraction: float = FLOOR_FRACTION,
    window: int = HAMPEL_WINDOW,
    sigmas: float = HAMPEL_SIGMAS,
) -> RelativeError:
    """E of one channel, steps 2–5 of the module docstring, on aligned measured series."""
    xb, xv = np.asarray(bench, dtype=np.float64), np.asarray(vehicle, dtype=np.float64)
    if xb.shape != xv.shape or xb.ndim != 1 or xb.size < 16:
        raise ParameterError("series", "two aligned 1-D series of at least 16 samples", xb.shape)
    xb, out_b = hampel(xb, window, sigmas)
    xv, out_v = hampel(xv, window, sigmas)
    xb, xv = lowpass(xb, sample_rate_hz, cutoff_hz), lowpass(xv, sample_rate_hz, cutoff_hz)
    edge = round(EDGE_S * sample_rate_hz)
    inner = np.ones(xb.size, dtype=bool)
    inner[:edge] = inner[xb.size - edge :] = False
    masked = ~inner | (np.abs(xv) < floor_fraction * np.max(np.abs(xv)))
    kept = ~masked
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        error = np.where(kept, (xb - xv) / xv, np.nan)
    diff = (xb - xv)[kept]
    whole = (xb - xv)[inner]
    return RelativeError(
        error=error,
        e_max=float(np.max(np.abs(error[kept]))) if diff.size else float("nan"),
        rms_error=_rms(diff),
        masked=int(np.count_nonzero(masked)),
        removed=int(np.count_nonzero(out_b) + np.count_nonzero(out_v)),
        samples=int(xb.size),
        difference_rms=_rms(whole),
        difference_peak=float(np.max(np.abs(whole))) if whole.size else float("nan"),
    )


def _rms(x: Array) -> float:
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")
