"""The layers of docs/architecture.md: what each package of the library may import."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "ccpp_env"

#: Layer -> the top-level modules and ccpp_env parts its files may import.
ALLOWED = {
    "core": {"numpy", "numba", "ccpp_env.core"},
    "planning": {"numpy", "numba", "ccpp_env.core", "ccpp_env.planning"},
}
UTILITIES = ("checks.py", "extras.py", "cli_args.py")


def imports_of(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def allowed(name: str, prefixes: set[str]) -> bool:
    stdlib = name.split(".")[0] in sys.stdlib_module_names
    return stdlib or any(name == p or name.startswith(p + ".") for p in prefixes)


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_a_layer_imports_only_the_layers_below_it(layer):
    for path in sorted((ROOT / layer).glob("*.py")):
        bad = sorted(n for n in imports_of(path) if not allowed(n, ALLOWED[layer]))
        assert not bad, f"{path.name} imports {bad}"


@pytest.mark.parametrize("name", UTILITIES)
def test_the_utilities_import_only_the_standard_library(name):
    bad = sorted(n for n in imports_of(ROOT / name) if not allowed(n, set()))
    assert not bad, f"{name} imports {bad}"
