"""What every `trackbench` process imports before its command runs (cli/lazy.py): a worker or
twin process the service spawns re-imports the console script, and paid 2.5–3.8 s of imports
for the API, the store and scipy's signal and stats it never uses (0.9–1.4 s without them)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.system

LIST_IMPORTS = (
    "import json, sys, trackbench.cli; "
    "print(json.dumps(sorted({'.'.join(m.split('.')[:2]) for m in sys.modules})))"
)


def test_the_command_line_imports_no_layer_above_the_worker_until_a_command_runs():
    done = subprocess.run(
        [sys.executable, "-c", LIST_IMPORTS], capture_output=True, text=True, check=True
    )
    loaded = set(json.loads(done.stdout))
    ours = {m.split(".")[1] for m in loaded if m.startswith("trackbench.")}
    assert ours <= {"arrays", "pacing", "physics", "contracts", "loadsim", "bench", "worker", "cli"}
    heavy = {"fastapi", "starlette", "sqlalchemy", "alembic", "uvicorn", "plotly", "websockets"}
    assert not loaded & (heavy | {"scipy.signal", "scipy.stats"}), loaded & heavy
