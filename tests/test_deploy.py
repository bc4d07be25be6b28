"""The deployment is tested (issue 17): docker-compose.yml as Compose resolves it (Debian's
docker-compose `config`: no engine needed), and the systemd units of docs/deploy.md, whose
real-time settings must match what the worker asks for."""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from tests.conftest import missing
from trackbench.worker.run import WORKER_PRIORITY

ROOT = Path(__file__).resolve().parents[1]
ENV = {
    "POSTGRES_PASSWORD": "pg-secret",
    "TRACKBENCH_ADMIN_PASSWORD": "a-long-admin-password",
    "TRACKBENCH_PUBLIC_ORIGIN": "https://lab.example:8443",
    "TRACKBENCH_AGENT_TOKEN": "the-bench-token",
}


def compose_config(env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    tool = shutil.which("docker-compose")
    if tool is None:
        missing("docker-compose is not installed: apt-get install docker-compose")
    return subprocess.run(
        [str(tool), "-f", str(ROOT / "docker-compose.yml"), "config"],
        env={"PATH": os.environ["PATH"], **env},
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def test_compose_runs_the_service_on_postgresql_and_one_agent_beside_its_twin():
    done = compose_config(ENV)
    assert done.returncode == 0, done.stderr
    services = yaml.safe_load(done.stdout)["services"]
    assert set(services) == {"postgres", "service", "agent"}
    service = services["service"]
    assert service["command"] == ["trackbench", "serve", "--benches", "0"]
    url = service["environment"]["TRACKBENCH_DATABASE_URL"]
    assert url == "postgresql+psycopg://trackbench:pg-secret@postgres:5432/trackbench"
    assert service["depends_on"]["postgres"]["condition"] == "service_healthy"
    agent = services["agent"]
    assert agent["command"][:4] == ["trackbench", "agent", "--service", "https://service:8000"]
    assert "--bus" not in agent["command"]  # its twin embedded beside it
    assert agent["environment"]["TRACKBENCH_AGENT_TOKEN"] == "the-bench-token"


@pytest.mark.parametrize("unset", sorted(ENV))
def test_compose_names_each_secret_it_lacks(unset):
    done = compose_config({k: v for k, v in ENV.items() if k != unset})
    assert done.returncode != 0 and unset in done.stderr


def unit(name: str) -> configparser.ConfigParser:
    parser = configparser.ConfigParser(interpolation=None, strict=True)
    parser.optionxform = str  # type: ignore[assignment,method-assign]  # systemd keys keep their case
    parser.read(ROOT / "deploy" / name)
    return parser


def test_the_agents_unit_gives_the_loop_its_priority_and_a_cpu_of_its_own():
    service = unit("trackbench-agent.service")["Service"]
    assert "trackbench agent --service" in service["ExecStart"]
    assert service["AmbientCapabilities"] == "CAP_SYS_NICE"
    assert int(service["LimitRTPRIO"]) == WORKER_PRIORITY  # what worker/run.py asks for
    assert service["CPUAffinity"] and service["Restart"] == "always"
    assert int(service["TimeoutStopSec"]) >= 40  # the safe state's bound, and its slack


def test_the_services_unit_serves_agents_only():
    service = unit("trackbench.service")["Service"]
    assert "trackbench serve --benches 0" in service["ExecStart"]
    assert unit("trackbench.service")["Install"]["WantedBy"] == "multi-user.target"
