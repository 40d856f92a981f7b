"""Models are loaded without unpickling: a crafted model.zip runs no code."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")
from baselines.learning import load_policy  # noqa: E402
from baselines.safe_load import pickled_entries  # noqa: E402

MODELS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "models"


class Payload:
    """Unpickling it creates the file ``marker``: the proof that code ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def crafted(tmp_path: Path, key: str) -> tuple[Path, Path]:
    """A copy of a committed model whose ``data`` entry ``key`` is a pickled payload."""
    marker = tmp_path / "code-ran"
    source, target = MODELS / "constrained_d.zip", tmp_path / "model.zip"
    with zipfile.ZipFile(source) as inside, zipfile.ZipFile(target, "w") as outside:
        for item in inside.namelist():
            content = inside.read(item)
            if item == "data":
                data = json.loads(content)
                blob = base64.b64encode(pickle.dumps(Payload(marker))).decode()
                data[key] = {":type:": "<class 'object'>", ":serialized:": blob}
                content = json.dumps(data).encode()
            outside.writestr(item, content)
    return target, marker


def test_the_committed_models_have_only_the_pickled_entries_the_loader_rebuilds():
    with zipfile.ZipFile(MODELS / "constrained_d.zip") as archive:
        entries = pickled_entries(json.loads(archive.read("data")))
    assert "policy_class" in entries and "observation_space" in entries
    policy = load_policy(MODELS / "constrained_d.zip")
    assert policy.recipe.algorithm == "maskable_ppo"


@pytest.mark.parametrize("key", ["policy_class", "observation_space", "_last_obs"])
def test_a_payload_in_a_known_entry_is_never_unpickled(tmp_path, key):
    path, marker = crafted(tmp_path, key)
    policy = load_policy(path)  # the entry is rebuilt from the recipe instead
    assert not marker.exists()
    assert policy.recipe.algorithm == "maskable_ppo"


def test_a_file_with_an_unknown_pickled_entry_is_refused(tmp_path):
    path, marker = crafted(tmp_path, "surprise")
    with pytest.raises(ValueError, match="pickled entries surprise"):
        load_policy(path)
    assert not marker.exists()


def test_a_file_that_is_not_a_model_gets_a_clear_error(tmp_path):
    path = tmp_path / "model.zip"
    path.write_text("not a zip")
    with pytest.raises(ValueError, match="is not a model.zip of SB3"):
        load_policy(path)
