"""Bench agents for the tests and benchmarks (issue 17): a real `trackbench agent` process
with its embedded twin, its bench token, and the wait for its bench to connect."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx

from tests.server import Service

API = "/api/v1"
TRACKBENCH = Path(sys.executable).with_name("trackbench")


class AgentProcess:
    """`trackbench agent` with its own embedded twin, served to `url`."""

    def __init__(self, url: str, token: str, spool: Path) -> None:
        self.spool = spool
        env = os.environ | {"TRACKBENCH_AGENT_TOKEN": token}
        self.proc = subprocess.Popen(
            [str(TRACKBENCH), "agent", "--service", url, "--spool-dir", str(spool)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )

    def stop(self) -> str:
        """SIGTERM (a run still going stops safely first); its log."""
        self.proc.send_signal(signal.SIGTERM)
        try:
            _, log = self.proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, log = self.proc.communicate()
        assert self.proc.returncode == 0, log[-2000:]
        return log


def bench_token(service: Service, name: str) -> str:
    with service.client("admin") as admin:
        r = admin.post(f"{API}/tokens", json={"name": name, "role": "bench"})
        assert r.status_code == 201, r.text
        return str(r.json()["token"])


def wait_bench(client: httpx.Client, name: str, timeout_s: float = 60.0) -> dict:
    """The bench `name` once its agent has reported it connected."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = [b for b in client.get(f"{API}/benches").json() if b["name"] == name]
        if found and found[0]["status"]["connected"]:
            return dict(found[0])
        time.sleep(0.25)
    raise AssertionError(f"bench {name} never connected: {found}")
