"""CSV and MDF4 exports: every sample back bit for bit, the run's identity and hash with them."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest
from asammdf import MDF
from numpy.testing import assert_array_equal

from trackbench.analysis.export import (
    csv_parts,
    metadata,
    read_mdf4_metadata,
    to_csv,
    to_mdf4,
    unit_of,
    write_mdf4,
)
from trackbench.analysis.record import RunRecord, SampleDigest, bench_sha256, raw_sha256
from trackbench.contracts.channels import CHANNELS, COLUMN


def awkward_samples(n: int = 3000) -> np.ndarray:
    """Values a text format gets wrong: thirds, subnormals, −0, huge, NaN, ±∞."""
    rng = np.random.default_rng(7)
    data = rng.normal(scale=1e3, size=(n, len(CHANNELS))) / 3.0
    data[:, COLUMN["t_s"]] = np.arange(n) * 0.001
    data[:, COLUMN["step"]] = np.repeat(np.arange(3.0), -(-n // 3))[:n]
    data[5, 2], data[6, 3], data[7, 4] = 5e-324, -0.0, 1.7976931348623157e308
    data[100:120, COLUMN["chamber_torque_nm"]] = np.nan
    data[:50, COLUMN["radius_m"]] = np.inf
    data[50:60, COLUMN["radius_m"]] = -np.inf
    return data


def record(data: np.ndarray | None = None, **changes: object) -> RunRecord:
    fields: dict[str, object] = {
        "run_id": 42,
        "plan_name": "paper",
        "plan": {"name": "paper", "steps": [{"kind": "brake", "pressure_mpa": 1.0}]},
        "vehicle": {"name": "T-72 <B>", "version": 3, "parameters": {"mass_kg": 41500.0}},
        "bench": {"name": "bench & 1", "axle": "rigid"},
        "settings": {"variant": "d", "period_s": 0.001},
        "status": "completed",
        "operator": "Ana Müller",
        "created_at": "2024-05-01T10:00:00+00:00",
        "started_at": "2024-05-01T10:00:02+00:00",
        "ended_at": "2024-05-01T10:01:02+00:00",
        "results": [],
        "events": [],
        "summary": {},
        "data": awkward_samples() if data is None else data,
    }
    fields.update(changes)
    return RunRecord(**fields)  # type: ignore[arg-type]


def parse_csv(text: str) -> tuple[dict[str, str], list[str], np.ndarray]:
    lines = text.splitlines()
    comments = [line for line in lines if line.startswith("# ")]
    meta = dict(line[2:].split(": ", 1) if ": " in line else (line[2:-1], "") for line in comments)
    header = lines[len(comments)].split(",")
    rows = lines[len(comments) + 1 :]
    body = np.loadtxt(rows, delimiter=",", ndmin=2) if rows else np.empty((0, len(header)))
    return meta, header, body


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_raw_sha256_is_the_documented_recomputation_whatever_the_layout():
    data = awkward_samples(100)
    expected = hashlib.sha256(data.astype("<f8").tobytes(order="C")).hexdigest()
    assert raw_sha256(data) == expected
    assert raw_sha256(np.asfortranarray(data)) == expected
    assert raw_sha256(data.astype(">f8")) == expected
    data[0, 1] += 1e-12
    assert raw_sha256(data) != expected


def test_a_record_has_the_recorded_channels():
    with pytest.raises(ValueError, match="26 channels"):
        record(np.zeros((10, len(CHANNELS) - 1)))


def test_units_from_the_channel_names():
    units = {name: unit_of(name) for name in CHANNELS}
    assert units["t_s"] == "s" and units["step"] == ""
    assert units["speed_rpm_left"] == units["target_rpm_right"] == "rpm"
    assert units["brake_torque_nm_right"] == units["chamber_torque_nm"] == "N·m"
    assert units["pressure_cmd_mpa_left"] == units["line_pressure_mpa_right"] == "MPa"
    assert units["retarder_cmd_pct_left"] == "%"
    assert units["disc_temp_c_right"] == "°C"
    assert units["radius_m"] == "m"
    assert units["loop_us"] == "µs"
    assert all(units[name] for name in CHANNELS if name != "step")


def test_csv_reads_back_bit_exactly_with_its_hash():
    run = record()
    meta, header, body = parse_csv(to_csv(run).decode("utf-8"))
    assert header == list(CHANNELS)
    assert body.shape == run.data.shape
    assert_array_equal(bits(body), bits(run.data))  # −0, subnormal, NaN, ±∞ included
    assert meta["raw_sha256"] == raw_sha256(run.data) == raw_sha256(body)


def test_csv_comment_lines_carry_the_run():
    run = record(plan_name="two\nlines", ended_at=None)
    meta, _, _ = parse_csv(to_csv(run).decode("utf-8"))
    assert meta["run_id"] == "42"
    assert meta["plan_name"] == "two lines"  # a value stays on its comment line
    assert meta["vehicle_name"] == "T-72 <B>" and meta["vehicle_version"] == "3"
    assert meta["bench_name"] == "bench & 1" and meta["bench_axle"] == "rigid"
    assert meta["status"] == "completed" and meta["operator"] == "Ana Müller"
    assert meta["created_at"] == "2024-05-01T10:00:00+00:00"
    assert meta["started_at"] == "2024-05-01T10:00:02+00:00" and meta["ended_at"] == ""
    assert meta["samples"] == "3000"
    assert meta["channels"].split(",") == list(CHANNELS)
    assert meta["units"].split(",")[COLUMN["disc_temp_c_left"]] == "°C"


def test_the_streamed_csv_is_the_whole_one_byte_for_byte():
    """The export in parts (one chunk at a time, identity given) is `to_csv` exactly."""
    whole = record()
    n = len(whole.data)
    identity = metadata(dataclasses.replace(whole, data=whole.data[:0]), digest(whole.data, 3))
    assert identity["samples"] == str(n)
    blocks = [whole.data[:7], whole.data[7:7], whole.data[7:]]
    assert b"".join(csv_parts(identity, blocks)) == to_csv(whole)


def digest(data: np.ndarray, parts: int) -> SampleDigest:
    """A stored run's digest, chunk by chunk."""
    found = SampleDigest()
    for block in np.array_split(data, parts):
        found.update(block)
    return found


def test_the_digest_chunk_by_chunk_is_the_whole_runs():
    data = awkward_samples(1000)
    found = digest(data, 7)
    assert found.samples == 1000 and found.raw == raw_sha256(data)
    assert found.bench == bench_sha256(data) != found.raw


def test_csv_of_a_run_without_samples():
    meta, header, body = parse_csv(to_csv(record(np.empty((0, len(CHANNELS))))).decode())
    assert meta["samples"] == "0" and header == list(CHANNELS) and body.size == 0


def test_mdf4_reads_back_every_channel_bit_exactly(tmp_path):
    run = record()
    path = tmp_path / "run.mf4"
    to_mdf4(run, path)
    with MDF(path) as mdf:
        assert mdf.version == "4.10"
        assert len(mdf.groups) == 1
        for name in CHANNELS[1:]:
            signal = mdf.get(name)
            assert signal.samples.dtype == np.float64
            assert_array_equal(bits(signal.samples), bits(run.data[:, COLUMN[name]]))
            assert_array_equal(bits(signal.timestamps), bits(run.data[:, 0]))
            assert signal.unit == unit_of(name)
        assert mdf.header.start_time.isoformat() == "2024-05-01T10:00:02+00:00"


def test_mdf4_written_chunk_by_chunk_is_the_whole_runs(tmp_path):
    """A stored run goes to MDF4 one chunk at a time (empty chunks too): the same channels, bit
    for bit, and the same header."""
    run = record()
    whole, parts = tmp_path / "whole.mf4", tmp_path / "parts.mf4"
    to_mdf4(run, whole)
    blocks = [run.data[:5], run.data[5:5], *np.array_split(run.data[5:], 4)]
    write_mdf4(dataclasses.replace(run, data=run.data[:0]), iter(blocks), parts)
    assert read_mdf4_metadata(parts) == read_mdf4_metadata(whole)
    with MDF(whole) as a, MDF(parts) as b:
        assert len(b.groups) == 1
        for name in CHANNELS[1:]:
            assert_array_equal(bits(b.get(name).samples), bits(a.get(name).samples))
            assert_array_equal(bits(b.get(name).timestamps), bits(a.get(name).timestamps))


def test_mdf4_header_carries_the_run(tmp_path):
    run = record(ended_at=None, operator="O'Brien <ops>")
    path = tmp_path / "run.mf4"
    to_mdf4(run, path)
    meta = read_mdf4_metadata(path)
    assert meta["version"] == "4.10"
    assert meta["channels"] == list(CHANNELS)  # master t_s first, then the recorder's order
    assert meta["units"]["t_s"] == "s" and meta["units"]["brake_torque_nm_left"] == "N·m"
    assert meta["run_id"] == 42 and meta["samples"] == 3000
    assert meta["plan_name"] == "paper"
    assert meta["vehicle_name"] == "T-72 <B>" and meta["vehicle_version"] == "3"
    assert meta["bench_name"] == "bench & 1" and meta["bench_axle"] == "rigid"
    assert meta["operator"] == meta["author"] == "O'Brien <ops>"
    assert meta["project"] == "TrackBench" and meta["subject"] == "T-72 <B> 3"
    assert meta["status"] == "completed" and meta["ended_at"] is None
    assert meta["raw_sha256"] == raw_sha256(run.data)
    assert "run 42" in meta["description"]


def test_mdf4_samples_hash_to_the_header_hash(tmp_path):
    """What an engineer does with a copy: recompute the hash from the file alone."""
    path = tmp_path / "run.mf4"
    to_mdf4(record(), path)
    with MDF(path) as mdf:
        columns = [mdf.get(CHANNELS[1]).timestamps]
        columns += [mdf.get(name).samples for name in CHANNELS[1:]]
    assert raw_sha256(np.column_stack(columns)) == read_mdf4_metadata(path)["raw_sha256"]


def test_mdf4_of_an_interrupted_run_without_samples(tmp_path):
    run = record(np.empty((0, len(CHANNELS))), status="interrupted", started_at=None)
    path = tmp_path / "run.mf4"
    to_mdf4(run, path)
    meta = read_mdf4_metadata(path)
    assert meta["samples"] == 0 and meta["status"] == "interrupted"
    assert meta["started_at"] is None and meta["channels"] == list(CHANNELS)
    with MDF(path) as mdf:
        assert mdf.get("loop_us").samples.size == 0


def test_mdf4_survives_control_characters_in_names(tmp_path):
    path = tmp_path / "run.mf4"
    to_mdf4(record(plan_name="bad\x00\x1bname"), path)
    assert read_mdf4_metadata(path)["plan_name"] == "bad  name"
