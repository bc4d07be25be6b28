"""Bad input on every endpoint: schemathesis generates requests from the OpenAPI schema (valid
and invalid), the real server answers each; none may be a 5xx."""

from __future__ import annotations

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings

pytestmark = pytest.mark.system

# what the fuzzer must not do to the service it runs against: start runs (minutes of bench
# time), log itself out, or lock its own admin out
SKIPPED = {
    ("POST", "/api/v1/runs/{run_id}/launch"),
    ("POST", "/api/v1/runs/{run_id}/dry-run"),
    ("POST", "/api/v1/auth/logout"),
    ("PATCH", "/api/v1/users/{user_id}"),
}
EXAMPLES = 40  # per operation: ≈ 1 000 requests in all


def test_no_operation_answers_a_5xx(service):
    raw = httpx.get(f"{service.url}/openapi.json").json()
    schema = schemathesis.openapi.from_dict(raw)
    token = service.login("admin")
    failures: list[str] = []
    calls = 0
    headers = {"Authorization": f"Bearer {token}"}
    for result in schema.get_all_operations():
        operation = result.ok()
        if (operation.method.upper(), operation.path) in SKIPPED:
            continue

        @settings(
            max_examples=EXAMPLES,
            deadline=None,
            suppress_health_check=list(HealthCheck),
            database=None,
        )
        @given(case=operation.as_strategy())
        def check(case):
            nonlocal calls
            response = case.call(base_url=service.url, headers=headers, timeout=30)
            calls += 1
            if response.status_code >= 500:
                failures.append(f"{case.method} {case.formatted_path}: {response.status_code}")

        check()
    assert calls > 200
    assert not failures, failures[:5]
