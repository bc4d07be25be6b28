"""The service on a network, against the real server (issue 15): HTTPS with a certificate,
no plain-HTTP bind to a network address, a CAN hub only the service's processes can drive."""

from __future__ import annotations

import socket
import subprocess

import httpx
import pytest

from tests.server import Service
from trackbench.bench.bus import BusConfig

pytestmark = pytest.mark.system


def _certificate(folder) -> tuple[str, str]:
    """A self-signed certificate for 127.0.0.1 (Debian's openssl, installed by `make test`)."""
    cert, key = folder / "cert.pem", folder / "key.pem"
    subprocess.run(
        [
            "openssl",
            "req",
            "-x509",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-days",
            "1",
            "-subj",
            "/CN=127.0.0.1",
            "-addext",
            "subjectAltName=IP:127.0.0.1",
            "-keyout",
            str(key),
            "-out",
            str(cert),
        ],
        check=True,
        capture_output=True,
    )
    return str(cert), str(key)


def test_the_service_serves_https_with_a_certificate_and_its_cookie_is_secure(tmp_path):
    cert, key = _certificate(tmp_path)
    env = {
        "TRACKBENCH_TLS_CERTFILE": cert,
        "TRACKBENCH_TLS_KEYFILE": key,
        "TRACKBENCH_COOKIE_SECURE": "true",
    }
    secure = Service(tmp_path / "tls", env=env).start()
    try:
        assert secure.url.startswith("https://")
        r = httpx.post(
            f"{secure.url}/api/v1/auth/login",
            json={"username": "admin", "password": secure.admin_password},
            headers={"Origin": secure.url},
            verify=secure.verify,
        )
        assert r.status_code == 200 and "secure" in r.headers["set-cookie"].lower()
        with pytest.raises(httpx.HTTPError):  # plain HTTP gets no answer on that port
            httpx.get(f"http://127.0.0.1:{secure.port}/api/v1/health", timeout=5.0)
    finally:
        secure.close()


@pytest.mark.parametrize(
    ("env", "says"),
    [
        ({}, "give tls_certfile and tls_keyfile, or set behind_proxy"),
        ({"TRACKBENCH_BEHIND_PROXY": "true"}, "behind_proxy needs the proxy's address"),
        ({"TRACKBENCH_TLS_CERTFILE": "/x.pem"}, "give both or neither"),
        (
            {"TRACKBENCH_BEHIND_PROXY": "true", "TRACKBENCH_PROXY_ADDRESS": "10.0.0.2"},
            "public_origins: name the address browsers use",
        ),
    ],
)
def test_a_network_bind_without_tls_is_refused_with_a_sentence(trackbench, env, says, monkeypatch):
    monkeypatch.setenv("TRACKBENCH_ENVIRONMENT", "production")
    monkeypatch.setenv("TRACKBENCH_COOKIE_SECURE", "true")
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    result = trackbench("serve", "--host", "0.0.0.0", "--port", "1")
    assert result.returncode == 2 and says in result.stderr, result.stderr


def test_another_local_process_cannot_drive_the_embedded_bench_through_its_hub(service):
    """The service's twin hub admits only the service's own processes (issue 15): a client
    that opens the bench's channel by its published name is refused, and can send nothing."""
    with service.client("boss") as boss:
        (bench,) = boss.get("/api/v1/benches").json()
    config = BusConfig.parse(bench["bus"])
    assert config.interface == "socketcand"
    with socket.create_connection(("127.0.0.1", config.options["port"]), timeout=5) as raw:
        raw.recv(64)  # < hi >
        raw.sendall(f"< open {config.channel} >".encode())
        assert raw.recv(256) == b"< error unknown channel >"
        raw.sendall(b"< send 0a0 1 01 >")  # ESTOP_RESET's id or any other: refused
        assert raw.recv(256) == b"< error open a channel first >"
    with service.client("boss") as boss:  # and the service's own link is still up
        assert boss.get("/api/v1/benches").json()[0]["status"]["connected"] is True
