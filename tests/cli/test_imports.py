"""What every `trackbench` process imports before its command runs (cli/lazy.py): a worker or
twin process the service spawns re-imports the console script, and paid 2.5–3.8 s of imports
for the API, the store and scipy's signal and stats it never uses (0.9–1.4 s without them). And
what a command leaves the processes it starts: BLAS on one thread."""

from __future__ import annotations

import json
import os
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
    below = {"sched_slice", "arrays", "pacing", "physics", "contracts", "loadsim", "bench"}
    assert ours <= below | {"worker", "cli"}
    heavy = {"fastapi", "starlette", "sqlalchemy", "alembic", "uvicorn", "plotly", "websockets"}
    assert not loaded & (heavy | {"scipy.signal", "scipy.stats"}), loaded & heavy


# a process the command line starts builds the shaft observer (its gain: scipy's Riccati
# solver), then sleeps: the CPU it takes asleep is what idle BLAS threads spin
OBSERVER_THEN_SLEEP = """
import resource, time
from trackbench.loadsim.axle_loop import SHAFT_MODEL, AxleLoop
from trackbench.loadsim.plant import Bench
from trackbench.physics import Vehicle
from trackbench.physics.parameters import TABLE2_ROADS
def cpu_s():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime
AxleLoop(Vehicle(), TABLE2_ROADS["horizontal"], Bench(), "d", 150.0, 0.001, 97.5, SHAFT_MODEL)
before = cpu_s()
time.sleep(0.3)
print(cpu_s() - before)
"""
STARTED_BY_A_COMMAND = f"""
import subprocess, sys
from trackbench.cli import main
main(["model", "evaluate", "/nonexistent"])  # refused: what it leaves is the environment
print(subprocess.run([sys.executable, "-c", {OBSERVER_THEN_SLEEP!r}], capture_output=True,
                     text=True, check=True).stdout)
"""


def test_a_process_a_command_starts_spins_no_idle_blas_threads():
    """OPENBLAS_NUM_THREADS=1 for what a command starts (cli/__init__.py): with OpenBLAS's own
    threads the process asleep after the observer's gain still burns ≈ 0.1 s of CPU."""
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    done = subprocess.run(
        [sys.executable, "-c", STARTED_BY_A_COMMAND],
        check=False,
        capture_output=True,
        text=True,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    assert float(done.stdout) < 0.03, done.stdout
