"""A run's samples out of TrackBench: CSV for anything, ASAM MDF 4.10 for measurement tools.

Both carry every sample bit-exactly and the run's identity with `raw_sha256`, so a copy opened
elsewhere can be traced to its run and checked against it.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from asammdf import MDF, Signal

from trackbench.analysis.record import RunRecord, SampleDigest
from trackbench.contracts.channels import CHANNELS

#: The unit token in a channel name (recorder.CHANNELS) and the unit it stands for.
UNITS = {
    "s": "s",
    "rpm": "rpm",
    "nm": "N·m",
    "mpa": "MPa",
    "pct": "%",
    "c": "°C",
    "m": "m",
    "us": "µs",
}
MDF_PROPERTIES = "trackbench"  # name of the <tree> in the MDF4 header comment holding the run
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f]")  # control characters XML 1.0 forbids


def unit_of(channel: str) -> str:
    """The unit of a recorded channel from its name: the last token before _left/_right."""
    tokens = channel.split("_")
    if tokens[-1] in ("left", "right"):
        tokens = tokens[:-1]
    return UNITS.get(tokens[-1], "") if len(tokens) > 1 else ""


def metadata(record: RunRecord, digest: SampleDigest | None = None) -> dict[str, str]:
    """The run's identity as text, one entry each; what both exports carry beside the samples.
    The `digest` of a record read without its data (a streamed export) is given."""
    digest = digest or SampleDigest().update(record.data)
    fields: dict[str, Any] = {
        "run_id": record.run_id,
        "plan_name": record.plan_name,
        "vehicle_name": record.vehicle.get("name"),
        "vehicle_version": record.vehicle.get("version"),
        "bench_name": record.bench.get("name"),
        "bench_axle": record.bench.get("axle"),
        "status": record.status,
        "operator": record.operator,
        "created_at": record.created_at,
        "started_at": record.started_at,
        "ended_at": record.ended_at,
        "samples": digest.samples,
        "raw_sha256": digest.raw,
    }
    return {key: "" if value is None else str(value) for key, value in fields.items()}


def to_csv(record: RunRecord) -> bytes:
    """UTF-8 CSV: `# key: value` lines (metadata(), channels, units), a header row, the samples.

    Values are Python's repr of each float64: the shortest text that reads back to the same bits
    (float(), numpy.loadtxt, pandas). A missing value is written `nan` (infinities `inf`,
    `-inf`), which those readers also parse; line breaks in a metadata value become spaces.
    """
    return b"".join(csv_parts(metadata(record), [record.data]))


def csv_parts(identity: dict[str, str], blocks: Iterable[np.ndarray]) -> Iterator[bytes]:
    """`to_csv` in parts: the header, then each block of samples' rows (a streamed export holds
    one block at a time)."""
    comments = {
        **identity,
        "channels": ",".join(CHANNELS),
        "units": ",".join(unit_of(name) for name in CHANNELS),
    }
    lines = [f"# {key}: {' '.join(value.splitlines())}" for key, value in comments.items()]
    lines.append(",".join(CHANNELS))
    yield ("\n".join(lines) + "\n").encode("utf-8")
    for block in blocks:
        if len(block):
            rows = "\n".join(",".join(map(repr, row)) for row in block.tolist())
            yield (rows + "\n").encode("utf-8")


def to_mdf4(record: RunRecord, path: str | Path) -> None:
    """An MDF 4.10 file of the record's samples: `write_mdf4` with them as one block."""
    write_mdf4(record, [record.data], path)


def write_mdf4(record: RunRecord, blocks: Iterable[np.ndarray], path: str | Path) -> None:
    """An MDF 4.10 file: one channel group, master t_s, every other channel with its unit.

    The samples come block by block (a stored run chunk by chunk): asammdf keeps what is
    appended in its temporary file, so a run of any length is written in bounded memory.
    The run is in the header comment (HDcomment): <TX> a one-line description, and in
    <common_properties> author (operator), project (TrackBench), subject (vehicle name version)
    and a <tree name="trackbench"> with one <e> per metadata() entry (empty for none).
    """
    digest, mdf = SampleDigest(), MDF(version="4.10")
    try:
        for block in blocks:
            if len(block):
                _append(mdf, record.run_id, block, first=not digest.samples)
                digest.update(block)
        if not digest.samples:
            _append(mdf, record.run_id, np.empty((0, len(CHANNELS))), first=True)
        mdf.header.comment = _header_comment(metadata(record, digest))
        start = _parse_time(record.started_at or record.created_at)
        if start is not None:
            mdf.header.start_time = start
        mdf.save(path, overwrite=True)
    finally:
        mdf.close()


def _append(mdf: MDF, run_id: int, block: np.ndarray, first: bool) -> None:
    """The block's samples into the file's one channel group: the first block makes it."""
    block = np.asarray(block, dtype=np.float64)
    if not first:
        mdf.extend(0, [(np.ascontiguousarray(block[:, k]), None) for k in range(len(CHANNELS))])
        return
    times = np.ascontiguousarray(block[:, 0])
    signals = [
        Signal(
            samples=np.ascontiguousarray(block[:, k]),
            timestamps=times,
            name=name,
            unit=unit_of(name),
            master_metadata=(CHANNELS[0], 1),  # 1: the master is a time
        )
        for k, name in enumerate(CHANNELS)
        if k
    ]
    mdf.append(signals, acq_name=f"TrackBench run {run_id}", common_timebase=True)


def read_mdf4_metadata(path: str | Path) -> dict[str, Any]:
    """What to_mdf4 put in a file: metadata() entries (run_id, samples as int; empty → None),
    author/project/subject/description, the MDF version, the channel names and their units."""
    with MDF(path) as mdf:
        root = ET.fromstring(mdf.header.comment)
        channels = [channel for group in mdf.groups for channel in group.channels]
        info: dict[str, Any] = {
            "version": mdf.version,
            "description": root.findtext("TX") or "",
            "author": mdf.header.author,
            "project": mdf.header.project,
            "subject": mdf.header.subject,
            "channels": [channel.name for channel in channels],
            "units": {channel.name: channel.unit for channel in channels},
        }
    entries = root.findall(f"./common_properties/tree[@name='{MDF_PROPERTIES}']/e")
    for entry in entries:
        info[entry.attrib["name"]] = entry.text or None
    for key in ("run_id", "samples"):
        if info.get(key) is not None:
            info[key] = int(info[key])
    return info


def _header_comment(fields: dict[str, str]) -> str:
    """The HDcomment XML of metadata() `fields` (see write_mdf4)."""
    root = ET.Element("HDcomment")
    ET.SubElement(root, "TX").text = _xml_text(
        f"TrackBench run {fields['run_id']}: plan {fields['plan_name']}, vehicle "
        f"{fields['vehicle_name']} {fields['vehicle_version']}, bench {fields['bench_name']}"
    )
    common = ET.SubElement(root, "common_properties")
    for name, value in (
        ("author", fields["operator"]),
        ("project", "TrackBench"),
        ("subject", f"{fields['vehicle_name']} {fields['vehicle_version']}".strip()),
    ):
        ET.SubElement(common, "e", name=name).text = _xml_text(value)
    tree = ET.SubElement(common, "tree", name=MDF_PROPERTIES)
    for name, value in fields.items():
        ET.SubElement(tree, "e", name=name).text = _xml_text(value)
    return ET.tostring(root, encoding="unicode")


def _xml_text(value: str) -> str:
    """Text XML can hold: a control character in a name would make the file unreadable."""
    return _NOT_XML.sub(" ", value)


def _parse_time(value: str | None) -> datetime | None:
    """An ISO 8601 time, or None when there is none or it is not one (the header keeps now)."""
    try:
        return datetime.fromisoformat(value) if value else None
    except ValueError:
        return None
