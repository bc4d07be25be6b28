"""All service settings in one pydantic-settings class (environment variables TRACKBENCH_*).

Outside development the service refuses settings that would be unsafe on a lab network: session
cookies without `Secure`, or a weak first admin password.
"""

from __future__ import annotations

import ipaddress
from pathlib import Path
from typing import Literal

from pydantic import Field, SecretStr, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from trackbench.service.admission import Caps
from trackbench.service.logins import BASE_DELAY_S, MAX_DELAY_S

MIN_PASSWORD_LENGTH = 12  # assumption: NIST SP 800-63B asks at least 8; a shared lab account more


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="TRACKBENCH_", extra="forbid")

    environment: Literal["development", "production"] = "development"
    data_dir: Path = Field(Path("data"), description="database file, exports")
    host: str = "127.0.0.1"
    port: int = Field(8000, ge=1, le=65535)
    bus: str | None = Field(
        None, description="the bench's bus (key=value,… or JSON); unset: start the embedded twin"
    )
    axle: Literal["rigid", "independent"] = "rigid"
    # issue 17: a lab's benches on one service; 8 twins already share 2 cores in lockstep; 0: none
    # of its own, every bench an agent's
    benches: int = Field(
        1, ge=0, le=8, description="embedded twins, one bench each (bench-1 … bench-N)"
    )
    database_url: str | None = Field(None, description="SQLAlchemy URL; default SQLite in data_dir")
    admin_password: SecretStr | None = Field(
        None, description="the first admin's password; generated and printed once if unset"
    )
    public_origins: list[str] = Field(
        default_factory=list,
        description="the origins (scheme://host:port) browsers reach the service at; unset: "
        "http://host:port, and its localhost / 127.0.0.1 forms on loopback (issue 15: CSRF)",
    )
    session_hours: float = Field(12.0, gt=0, le=24 * 30)  # one lab shift, assumption
    # assumption: a shift's break; a console left open longer asks for the password again
    session_idle_minutes: float = Field(60.0, gt=0, le=24 * 60)
    cookie_secure: bool = False
    # issue 15: the longest back-off after failed logins (service/logins.py)
    login_max_wait_s: float = Field(
        MAX_DELAY_S, ge=BASE_DELAY_S, le=86400, description="the longest wait after failed logins"
    )
    # issue 15: HTTPS by uvicorn itself, or behind a TLS proxy whose forwarded headers are
    # trusted from its address only
    tls_certfile: Path | None = Field(None, description="PEM certificate: serve HTTPS")
    tls_keyfile: Path | None = Field(None, description="its PEM private key")
    behind_proxy: bool = Field(False, description="a TLS proxy in front terminates HTTPS")
    proxy_address: str | None = Field(None, description="the proxy's address (its headers only)")
    # issue 12: what one request may make the service do (service.admission.Caps)
    max_plan_s: float = Field(Caps.plan_s, gt=0, le=7 * 86400, description="a plan's time")
    max_plan_steps: int = Field(Caps.plan_steps, ge=1, le=10_000)
    max_dry_runs: int = Field(Caps.dry_runs, ge=1, le=16, description="at a time, in all")
    # issue 15: ≈ 60 MB of the service's memory while such an answer is built (Python floats,
    # then JSON); a 14 s stop of every channel is 0.38 M values, a minute of them 1.6 M
    max_full_values: int = Field(
        2_000_000, ge=10_000, le=50_000_000, description="/data at full resolution, at most"
    )

    @property
    def caps(self) -> Caps:
        return Caps(self.max_plan_s, self.max_plan_steps, self.max_dry_runs)

    @model_validator(mode="after")
    def _safe(self) -> Settings:
        password = self.admin_password.get_secret_value() if self.admin_password else None
        if password is not None and len(password) < MIN_PASSWORD_LENGTH:
            raise ValueError(f"admin_password: at least {MIN_PASSWORD_LENGTH} characters")
        if (self.tls_certfile is None) != (self.tls_keyfile is None):
            raise ValueError("tls_certfile, tls_keyfile: give both or neither")
        if self.bus and self.benches != 1:
            raise ValueError("benches: one bench per bus; more benches are embedded twins")
        if self.behind_proxy and not self.proxy_address:
            raise ValueError("proxy_address: behind_proxy needs the proxy's address")
        if self.environment != "development":
            if not self.cookie_secure:
                raise ValueError("cookie_secure: must be true outside development (HTTPS only)")
            if not _loopback(self.host) and not (self.tls or self.behind_proxy):
                raise ValueError(
                    f"host: {self.host!r} is a network address: give tls_certfile and "
                    "tls_keyfile, or set behind_proxy with proxy_address (a TLS proxy)"
                )
            if not _loopback(self.host) and not self.public_origins:
                raise ValueError(
                    "public_origins: name the address browsers use (a JSON list such as "
                    '["https://bench.lab.example"]), or every change from a browser is refused'
                )
        elif not _loopback(self.host):
            raise ValueError(
                f"host: development binds loopback only, got {self.host!r}; "
                "set environment=production (behind HTTPS) to serve a network"
            )
        return self

    @property
    def tls(self) -> bool:
        return self.tls_certfile is not None

    @property
    def origins(self) -> list[str]:
        """Where browser requests that change something may come from (api.security)."""
        if self.public_origins:
            return [o.rstrip("/").lower() for o in self.public_origins]
        scheme = "https" if self.tls or self.cookie_secure else "http"
        hosts = [self.host]
        if _loopback(self.host):
            hosts += ["127.0.0.1", "localhost", "[::1]"]
        return sorted({f"{scheme}://{h}:{self.port}".lower() for h in hosts})

    @property
    def url(self) -> str:
        return self.database_url or f"sqlite:///{self.data_dir.resolve() / 'trackbench.db'}"


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
