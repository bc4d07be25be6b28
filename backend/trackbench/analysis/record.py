"""What a finished (or interrupted) run is, as the exports and the report read it.

One value object instead of the store's rows or the worker's RunResult, so that CSV, MDF4 and the
report are pure functions of it and can be tested without a database or a bench.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from trackbench.contracts.channels import BENCH_COLUMNS, CHANNELS

# an alarm record of the bench (service/alarms.py), as a report lists it
ALARM_FIELDS = (
    "level",
    "channel",
    "value",
    "bound",
    "unit",
    "start_t_s",
    "end_t_s",
    "acked_by",
    "acked_at",
    "ack_comment",
)


@dataclass(frozen=True, eq=False)  # eq=False: an ndarray field has no truth-valued ==
class RunRecord:
    """A run with its configuration, results, events and every sample (samples × CHANNELS)."""

    run_id: int
    plan_name: str
    plan: dict[str, Any]  # the plan body {"name", "steps": [...]}
    vehicle: dict[str, Any]  # {"name", "version", "parameters"}
    bench: dict[str, Any]  # {"name", "axle"}
    settings: dict[str, Any]
    status: str  # store.models.RUN_STATUSES
    operator: str
    created_at: str  # ISO 8601
    started_at: str | None
    ended_at: str | None
    results: list[dict[str, Any]]  # per stop, as cli.run.summary()["stops"]
    events: list[dict[str, Any]]  # t_s, kind, cause, detail, value
    summary: dict[str, Any]  # loop and bus figures; may be empty
    data: np.ndarray  # samples × len(CHANNELS), float64, columns in CHANNELS order
    alarms: list[dict[str, Any]] = field(default_factory=list)  # ALARM_FIELDS each

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.shape[1] != len(CHANNELS):
            raise ValueError(
                f"data: expected samples × {len(CHANNELS)} channels, got shape {self.data.shape}"
            )


def raw_sha256(data: np.ndarray) -> str:
    """SHA-256 (hex) of the samples as little-endian float64, row-major (samples × channels).

    To recompute it elsewhere: take the samples in CHANNELS column order, one row per sample, each
    value as an 8-byte IEEE 754 little-endian double, rows one after another, and hash the bytes.
    In numpy: `hashlib.sha256(np.ascontiguousarray(data, dtype="<f8").tobytes()).hexdigest()`.
    The CSV and MDF4 exports carry it, so a copy can be checked against the run it came from.
    """
    return hashlib.sha256(_bytes(data)).hexdigest()


def bench_sha256(data: np.ndarray) -> str:
    """raw_sha256 of the bench's channels alone (all but HOST_CHANNELS, which time the host):
    the fingerprint two lockstep runs of the same plan, settings and seed share on any host."""
    return raw_sha256(data[:, list(BENCH_COLUMNS)])


class SampleDigest:
    """The sample count, raw_sha256 and bench_sha256 of samples given block by block (rows in
    order): a stored run's identity read one chunk at a time, in bounded memory."""

    def __init__(self) -> None:
        self.samples = 0
        self._raw = hashlib.sha256()
        self._bench = hashlib.sha256()

    def update(self, block: np.ndarray) -> SampleDigest:
        self.samples += len(block)
        self._raw.update(_bytes(block))
        self._bench.update(_bytes(block[:, list(BENCH_COLUMNS)]))
        return self

    def through(self, blocks: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
        """Each block, counted and hashed on its way (one read serves the digest and a use)."""
        for block in blocks:
            self.update(block)
            yield block

    @property
    def raw(self) -> str:
        return self._raw.hexdigest()

    @property
    def bench(self) -> str:
        return self._bench.hexdigest()


def _bytes(data: np.ndarray) -> bytes:
    return np.ascontiguousarray(data, dtype="<f8").tobytes()
