"""`trackbench serve` refuses unsafe settings before it starts anything."""

from __future__ import annotations

import pytest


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
