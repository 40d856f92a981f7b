"""The client libraries' examples, each run in its client's own venv (``make test-clients``).

The venvs are ``.venv-<name>`` at the repository's root, built by ``make test-clients`` from
``requirements/<name>.txt`` (``CCPP_CLIENT_VENVS=DIR`` looks for ``DIR/<name>`` instead). Each
example asserts what it shows (a specs check, legal actions only, a rollout across a window
boundary, a loss that changes) and exits non-zero when an assertion fails.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: (venv, example, arguments): every client of docs/ecosystem.md.
EXAMPLES = [
    ("clients", "torchrl_mappo.py", ["--quick"]),
    ("clients", "tianshou_collector.py", ["--quick"]),
    ("benchmarl", "benchmarl_task.py", []),
    ("agilerl", "agilerl_ippo.py", []),
]


def client_python(name: str) -> Path:
    folder = os.environ.get("CCPP_CLIENT_VENVS")
    venv = Path(folder) / name if folder else ROOT / f".venv-{name}"
    python = venv / "bin" / "python"
    if not python.exists():
        pytest.fail(f"no venv {venv}: `make test-clients` builds it from requirements/{name}.txt")
    return python


@pytest.mark.clients
@pytest.mark.parametrize(("venv", "example", "arguments"), EXAMPLES)
def test_the_client_example_runs_and_its_checks_pass(venv, example, arguments):
    python = client_python(venv)
    done = subprocess.run(
        [str(python), str(ROOT / "examples" / example), *arguments], cwd=ROOT,
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert done.returncode == 0, f"{example}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    print(done.stdout)
