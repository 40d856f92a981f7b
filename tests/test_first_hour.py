"""What a new user meets first: install lines, extras, licence, citation, missing extras."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from ccpp_env.extras import DependencyNotInstalled, require

ROOT = Path(__file__).resolve().parents[1]
tomllib = pytest.importorskip("tomllib")  # Python >= 3.11


def test_the_readme_lists_every_extra_of_pyproject_with_its_install_line():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    readme = (ROOT / "README.md").read_text()
    assert "pip install -e ." in readme and "pip install torch==2.13.0" in readme
    listed = set(re.findall(r"^\| `(\w+)` \|", readme, flags=re.MULTILINE))
    assert listed == set(extras)


def test_the_licence_and_the_citation_are_there_and_agree_with_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    citation = (ROOT / "CITATION.cff").read_text()
    assert f"version: {project['version']}" in citation
    assert "Strategies for Energy-Efficient Multi-Agent Continuous Patrolling Tasks" in citation
    assert {"Wu", "Sugiyama", "Sugawara"} <= set(re.findall(r"family-names: (\w+)", citation))


def test_require_names_the_extra_to_install(monkeypatch):
    require("json", "plot", "figures")
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now fails
    with pytest.raises(DependencyNotInstalled, match=r"pip install 'ccpp-env\[plot\]'"):
        require("matplotlib", "plot", "the report's figures")


def test_a_report_without_matplotlib_exits_2_naming_the_plot_extra(monkeypatch, capsys, tmp_path):
    from ccpp_env.cli import main
    from ccpp_env.sweep import expand_grid, run_sweep

    db = tmp_path / "r.sqlite"
    run_sweep(expand_grid("d", "pgs", "usual", seeds=1, ticks=300), db, workers=1)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    assert main(["report", "--db", str(db), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ccpp: error:") and "pip install 'ccpp-env[plot]'" in err


def test_the_ray_backend_without_ray_names_the_ray_extra(monkeypatch, tmp_path):
    from ccpp_env.sweep import expand_grid, run_sweep

    monkeypatch.setitem(sys.modules, "ray", None)
    specs = expand_grid("d", "pgs", "usual", seeds=1, ticks=300)
    with pytest.raises(DependencyNotInstalled, match=r"ccpp-env\[ray\]"):
        run_sweep(specs, tmp_path / "r.sqlite", workers=1, backend="ray")
