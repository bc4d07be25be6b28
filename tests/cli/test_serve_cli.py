"""`trackbench serve` refuses unsafe settings before it starts anything."""

from __future__ import annotations

import pytest

from tests.server import Service, free_port

pytestmark = pytest.mark.system


@pytest.mark.parametrize(
    ("args", "env", "message"),
    [
        (["--host", "0.0.0.0"], {}, "host: "),
        (["--port", "70000"], {}, "port: "),
        ([], {"TRACKBENCH_ENVIRONMENT": "production"}, "cookie_secure"),
        ([], {"TRACKBENCH_ADMIN_PASSWORD": "short"}, "admin_password"),
    ],
)
def test_unsafe_or_bad_settings_exit_2_with_a_sentence(
    trackbench, monkeypatch, tmp_path, args, env, message
):
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    result = trackbench("serve", "--data-dir", str(tmp_path), *args)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and result.stdout == ""
    assert not any(tmp_path.iterdir())  # nothing created


def test_a_second_service_on_one_data_directory_exits_2_with_a_sentence(trackbench, tmp_path):
    first = Service(tmp_path).start()
    try:
        second = trackbench("serve", "--data-dir", str(tmp_path), "--port", str(free_port()))
        assert second.returncode == 2, second.stderr
        assert "another TrackBench service (pid" in second.stderr
        assert str(tmp_path.resolve()) in second.stderr
        with first.client("admin") as admin:  # the first one is untouched
            assert admin.get("/api/v1/health").status_code == 200
    finally:
        first.close()
