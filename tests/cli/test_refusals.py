"""Every bad argument or input of `trackbench model | loadsim | run`: exit 2, one sentence
on stderr naming what is wrong, nothing on stdout. Called in this process (`main(argv)`, the
console script's whole body): a refusal needs no process of its own, and each of those cost
1.5–2.5 s of start-up. One refusal per command also goes through the real console script
(test_model_cli.py, tests/loadsim/test_cli.py, test_run_cli.py; the twin's only one is in
tests/bench/test_twin_process.py)."""

from __future__ import annotations

import io
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import pytest

from trackbench.cli import main

Cli = Callable[..., "Refused"]


class Refused(NamedTuple):
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> Cli:
    """`trackbench ARGS` in this process: its exit code (argparse's own exit too) and output."""

    def run(*args: str, stdin: str | None = None) -> Refused:
        if stdin is not None:
            monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse refuses by exiting
            code = int(exc.code or 0)
        out = capsys.readouterr()
        return Refused(code, out.out, out.err)

    return run


def one_sentence(done: Refused, *words: str) -> None:
    assert done.returncode == 2 and done.stdout == "", done
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("trackbench"), done.stderr
    for word in words:
        assert word in lines[0], (word, done.stderr)


MODEL_FIELDS = [
    ({"road": {"phi": [0.0, 0.8]}}, "road.phi"),
    ({"road": {"phi": [0.45, 1.6]}}, "road.phi"),
    ({"road": {"phi": [0.8, 0.45]}}, "road.phi"),
    ({"vehicle": {"mass_kg": 0}}, "vehicle.mass_kg"),
    ({"vehicle": {"mass_kg": -3e4}}, "vehicle.mass_kg"),
    ({"vehicle": {"track_length_m": 0}}, "vehicle.track_length_m"),
    ({"road": {"alpha_deg": 45}}, "road.alpha_deg"),
    ({"road": {"beta_deg": 60}}, "road.beta_deg"),
    ({"vehicle": {"mass": 3e4}}, "vehicle.mass"),
    ({"colour": "red"}, "colour"),
    ({"speed_mps": "fast"}, "speed_mps"),
    ({"brake_force_n": [1, None]}, "brake_force_n[1]"),
    ({"brake_force_n": [1, 2, 3]}, "brake_force_n"),
    ({"vehicle": {"lateral_resistance": [0.1, True]}}, "vehicle.lateral_resistance[1]"),
    ({"speed_mps": -1}, "speed_mps"),
]


@pytest.mark.parametrize(("change", "field"), MODEL_FIELDS)
def test_model_evaluate_names_the_field(cli: Cli, change: dict[str, object], field: str) -> None:
    request = {"brake_force_n": [1e4, 1e4], "speed_mps": 1.0} | change
    one_sentence(cli("model", "evaluate", stdin=json.dumps(request)), f": {field}: ", "expected")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "not valid JSON"),
        ('{"speed_mps": NaN}', "NaN"),
        ("[1, 2]", "JSON object"),
        ('{"speed_mps": 1}', "brake_force_n"),
    ],
)
def test_model_evaluate_unreadable_input(cli: Cli, text: str, message: str) -> None:
    one_sentence(cli("model", "evaluate", stdin=text), message)


def test_model_evaluate_a_missing_file(cli: Cli, tmp_path: Path) -> None:
    one_sentence(cli("model", "evaluate", str(tmp_path / "none.json")), "cannot read")


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--pressure-mpa", "-1"], "--pressure-mpa"),
        (["--beta-deg", "50"], "--beta-deg"),
        (["--phi", "0.9", "0.3"], "--phi"),
        (["--initial-spindle-rpm", "0"], "--initial-spindle-rpm"),
        (["--dt-s", "1"], "--dt-s"),
        (["--road", "icy"], "--road"),
        (["--beta-deg", "30"], "lateral_sliding"),
    ],
)
def test_model_simulate(cli: Cli, args: list[str], option: str) -> None:
    one_sentence(cli("model", "simulate", *args), option)


@pytest.mark.parametrize(
    "args",
    [
        ("--pressure-mpa", "4"),
        ("--pressure-mpa", "x"),
        ("--variant", "e"),
        ("--input", "sine"),
        ("--input", "ramp", "--bench", "axle"),
        ("--bench", "bent"),
        ("--out", "/nonexistent-dir/run.csv"),
        ("--pressure-mpa", "1,4"),
        ("--pressure-mpa", "all", "--out", "x.csv"),
        ("--pressure-mpa", "1,2", "--input", "ramp"),
    ],
)
def test_loadsim(cli: Cli, args: tuple[str, ...]) -> None:
    one_sentence(cli("loadsim", *args))


@pytest.mark.parametrize(
    ("args", "word"),
    [
        (["--plan", "nope"], "--plan"),
        (["--plan", "paper", "--bus", "bitrate=1"], "--bus"),
        (["--plan", "paper", "--bus", "interface=socketcand", "--clock", "lockstep"], "--clock"),
        (["--plan", "paper", "--stops", "1,10"], "--stops"),
        (["--plan", "paper", "--stops", "one"], "--stops"),
        (["--plan", "paper", "--seed", "-3"], "--seed"),
        (["--plan", "paper", "--reference", "/nonexistent/none.csv"], "--reference"),
        (["--plan", "paper", "--twin-set", "pad_mu=1.1"], "--twin-set"),
        (["--plan", "paper", "--twin-set", "brake_mu_scale=9"], "--twin-set"),
        (["--plan", "paper", "--twin-set", "brake_mu_scale"], "--twin-set"),
        (["--plan", "paper", "--twin-set", "seed=1.5"], "--twin-set"),
        (["--plan", "paper", "--seed", "3", "--twin-set", "seed=4"], "twin.seed"),
        (
            ["--plan", "paper", "--bus", "interface=socketcand", "--twin-set", "seed=1"],
            "--twin-set",
        ),
    ],
)
def test_run(cli: Cli, args: list[str], word: str) -> None:
    one_sentence(cli("run", *args, "--dry-run"), word)
