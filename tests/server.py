"""A real `trackbench serve` process for tests: its own data directory, a free port, the
embedded twin; `client()` is an httpx client logged in as a given user."""

from __future__ import annotations

import os
import signal
import socket
import ssl
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import can
import httpx

from trackbench.bench.bus import HUB_SECRET_ENV, BusConfig, open_bus

TRACKBENCH = Path(sys.executable).with_name("trackbench")
ADMIN_PASSWORD = "admin-password-for-tests"
PASSWORDS = {
    "admin": ADMIN_PASSWORD,
    "tech": "technician-password",
    "tina": "technician-password2",  # a second technician, where a test needs two
    "boss": "manager-password1",
}
START_TIMEOUT_S = 60.0  # a loaded 2-core machine starts the twin slowly
HUB_SECRET = "the-tests-hub-secret"  # given to every test service: a test may join its bus


def rss_mb(pid: int) -> float:
    """A process's resident set (VmRSS), MB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise ValueError("no VmRSS")


def open_service_bus(config: BusConfig) -> can.BusABC:
    """A client of a test service's bench bus, knowing the hub secret the service was given."""
    previous = os.environ.get(HUB_SECRET_ENV)
    os.environ[HUB_SECRET_ENV] = HUB_SECRET
    try:
        return open_bus(config)
    finally:
        if previous is None:
            del os.environ[HUB_SECRET_ENV]
        else:
            os.environ[HUB_SECRET_ENV] = previous


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Service:
    """`start()` runs the service until `stop()` (SIGTERM, clean) or `kill()` (SIGKILL)."""

    def __init__(
        self,
        data_dir: Path,
        admin_password: str | None = ADMIN_PASSWORD,
        env: dict[str, str] | None = None,
    ) -> None:
        """`admin_password` None: the service generates the first admin's (its file); `env`:
        more TRACKBENCH_* settings."""
        self.data_dir = data_dir
        self.admin_password = admin_password
        self.env = env or {}
        self.port = free_port()
        certificate = self.env.get("TRACKBENCH_TLS_CERTFILE")
        self.url = f"{'https' if certificate else 'http'}://127.0.0.1:{self.port}"
        # a self-signed certificate is its own CA
        self.verify: ssl.SSLContext | bool = (
            ssl.create_default_context(cafile=certificate) if certificate else True
        )
        self.proc: subprocess.Popen[str] | None = None
        self._log = tempfile.TemporaryFile("w+")  # noqa: SIM115 (lives as long as the service)

    def start(self) -> Service:
        env = {k: v for k, v in os.environ.items() if k != "TRACKBENCH_ADMIN_PASSWORD"}
        if self.admin_password is not None:
            env["TRACKBENCH_ADMIN_PASSWORD"] = self.admin_password
        env[HUB_SECRET_ENV] = HUB_SECRET
        env.update(self.env)
        self.proc = subprocess.Popen(
            [str(TRACKBENCH), "serve", "--port", str(self.port), "--data-dir", str(self.data_dir)],
            stdout=self._log,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        try:
            self._wait_healthy()
        except BaseException:  # a service that did not come up must not outlive the test
            self.kill()
            raise
        return self

    def _wait_healthy(self) -> None:
        assert self.proc is not None
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the service exited: {self.output()}")
            try:
                health = httpx.get(f"{self.url}/api/v1/health", timeout=1.0, verify=self.verify)
                # a launch is refused on a bench without its link: wait for its first frames
                if health.status_code == 200 and all(health.json()["benches_connected"].values()):
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.2)
        raise RuntimeError(f"the service did not start: {self.output()}")

    def output(self) -> str:
        self._log.seek(0)
        return self._log.read()

    def client(self, user: str | None = "admin") -> httpx.Client:
        """A client logged in as `user` (bearer token); None: no credentials."""
        client = httpx.Client(base_url=self.url, timeout=30.0, verify=self.verify)
        if user is not None:
            token = self.login(user)
            client.headers["Authorization"] = f"Bearer {token}"
        return client

    def login(self, user: str) -> str:
        r = httpx.post(
            f"{self.url}/api/v1/auth/login",
            json={"username": user, "password": PASSWORDS[user]},
            timeout=30.0,
            verify=self.verify,
        )
        r.raise_for_status()
        return str(r.json()["access_token"])

    def add_users(self) -> None:
        """tech (technician) and boss (manager), created by the admin."""
        with self.client("admin") as admin:
            for name, role in (("tech", "technician"), ("boss", "manager")):
                r = admin.post(
                    "/api/v1/users",
                    json={"username": name, "password": PASSWORDS[name], "role": role},
                )
                assert r.status_code in (201, 409), r.text

    def stop(self) -> None:
        if self.proc is None or self.proc.poll() is not None:
            return
        children = descendants(self.proc.pid)
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        _wait_gone(children)

    def kill(self) -> None:
        """SIGKILL, as a crash: the twin and the worker notice their parent is gone and end."""
        assert self.proc is not None
        children = descendants(self.proc.pid)
        self.proc.kill()
        self.proc.wait()
        _wait_gone(children)

    def close(self) -> None:
        self.stop()
        self._log.close()


def descendants(pid: int) -> list[int]:
    """Every process below `pid` (its children, theirs, …), from /proc."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = [], [pid]
    while frontier:
        parent = frontier.pop()
        children = [p for p, pp in parents.items() if pp == parent]
        found += children
        frontier += children
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_gone(pids: list[int], timeout_s: float = 20.0) -> None:
    """Wait for the service's processes to leave by themselves; fail if one stays."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.1)
    left = [p for p in pids if _alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, f"processes outlived the service: {left}"


@contextmanager
def running_service(data_dir: Path, env: dict[str, str] | None = None) -> Iterator[Service]:
    """A real service started on `data_dir` with users tech and boss, closed afterwards (a test
    module's fixture)."""
    running = Service(data_dir, env=env).start()
    try:
        running.add_users()
        yield running
    finally:
        running.close()
