"""The Python blocks of the README and of docs/rewards.md run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def python_blocks(path: Path = README) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.S)


@pytest.mark.slow  # 4-7 s: the fast tier leaves it to make test
def test_readme_has_python_examples_and_they_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # what the examples write lands here
    blocks = python_blocks()
    assert blocks
    for block in blocks:
        exec(compile(block, str(README), "exec"), {})


def test_the_rewards_document_example_runs():
    blocks = python_blocks(ROOT / "docs" / "rewards.md")
    assert len(blocks) == 1
    namespace: dict = {}
    exec(compile(blocks[0], "docs/rewards.md", "exec"), namespace)
    assert namespace["energy_share"] <= 0 and namespace["cost"] >= 0
