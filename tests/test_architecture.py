"""docs/architecture.md is true: its layers, its types' fields and its controllers."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from ccpp_env.controllers import registry
from ccpp_env.core.jit import kernel_sources
from ccpp_env.planning.episode import Episode, Static

REPO = Path(__file__).resolve().parents[1]
PAGE = (REPO / "docs" / "architecture.md").read_text()
MODULES = sorted(
    path.relative_to(REPO).as_posix()
    for package in ("ccpp_env", "baselines")
    for path in (REPO / package).rglob("*.py")
)


@cache
def layers() -> list[tuple[str, list[str], set[str]]]:
    """The page's layer table: (layer, its module paths or folders, its third-party modules)."""
    table = PAGE[PAGE.index("| layer | modules |") :].split("\n\n")[0].splitlines()[2:]
    rows = []
    for line in table:
        name, modules, _, imports = (cell.strip() for cell in line.strip("|").split("|"))
        rows.append(
            (name, re.findall(r"`([^`]+)`", modules), set(re.findall(r"`([^`]+)`", imports)))
        )
    return rows


def layer_of(module: str) -> int:
    """The row of ``module``: the row naming its file, else the row of its deepest folder."""
    best, depth = -1, -1
    for rank, (_, paths, _) in enumerate(layers()):
        for path in paths:
            if path == module:
                return rank
            if path.endswith("/") and module.startswith(path) and len(path) > depth:
                best, depth = rank, len(path)
    return best


def module_name(path: str) -> str:
    name = path.removesuffix(".py").replace("/", ".")
    return name.removesuffix(".__init__")


NAMES = {module_name(path): path for path in MODULES}


def runtime_imports(path: str) -> list[str]:
    """The modules ``path`` imports when it runs (deferred imports included), resolved to
    the package's own modules where they are: ``from a import b`` is ``a.b`` if that is one."""
    tree = ast.parse((REPO / path).read_text())
    skipped: set[int] = set()
    for node in ast.walk(tree):  # what only a type checker reads
        checking = ("TYPE_CHECKING", "typing.TYPE_CHECKING")
        if isinstance(node, ast.If) and ast.unparse(node.test) in checking:
            skipped.update(id(inner) for inner in ast.walk(node))
    names = []
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                inner = f"{node.module}.{alias.name}"
                names.append(inner if inner in NAMES else node.module)
    return names


def test_every_module_has_a_layer():
    missing = [module for module in MODULES if layer_of(module) < 0]
    assert not missing, f"docs/architecture.md's layer table names no layer of {missing}"


@pytest.mark.parametrize("module", MODULES)
def test_a_module_imports_only_its_layer_and_the_layers_above(module):
    rank = layer_of(module)
    third_party = set().union(*(imports for _, _, imports in layers()[: rank + 1]))
    bad = []
    for name in runtime_imports(module):
        top = name.split(".")[0]
        if name == "ccpp_env" or top in sys.stdlib_module_names:
            continue  # the package itself is the lazy face, loaded before any of its modules
        if name in NAMES:
            if layer_of(NAMES[name]) > rank:
                bad.append(f"{name} ({layers()[layer_of(NAMES[name])][0]})")
        elif top not in third_party:
            bad.append(name)
    assert not bad, f"{module} ({layers()[rank][0]}) imports {sorted(bad)}"


def test_no_module_imports_another_in_a_cycle():
    graph = {name: [n for n in runtime_imports(path) if n in NAMES and n != name]
             for name, path in NAMES.items()}  # fmt: skip
    state: dict[str, int] = {}  # 1 on the path, 2 done

    def visit(name: str, path: list[str]) -> None:
        state[name] = 1
        for other in graph[name]:
            if state.get(other) == 1:
                cycle = [*path[path.index(other) :], other]
                raise AssertionError(f"import cycle: {' -> '.join(cycle)}")
            if other not in state:
                visit(other, [*path, other])
        state[name] = 2

    for name in graph:
        if name not in state:
            visit(name, [name])


def test_the_compiled_code_imports_only_compiled_code():
    kernels = {path.relative_to(REPO).as_posix() for path in kernel_sources()}
    for path in sorted(kernels):
        own = [n for n in runtime_imports(path) if n.split(".")[0] == "ccpp_env" and n in NAMES]
        bad = sorted(n for n in own if NAMES[n] not in kernels)
        assert not bad, f"{path} is compiled code (KERNEL_PACKAGES) and imports {bad}"


def test_every_module_that_compiles_is_in_the_cache_key():
    kernels = {path.relative_to(REPO).as_posix() for path in kernel_sources()}
    pattern = re.compile(r"^@(\w*kernel|\w*entry|njit|jit)\b", re.MULTILINE)
    compiling = {module for module in MODULES if pattern.search((REPO / module).read_text())}
    assert compiling - kernels == set(), "compiled outside KERNEL_PACKAGES / KERNEL_MODULES"


def _block_fields(name: str) -> list[str]:
    line = re.search(rf"^{name} +=\s*\(([^)]*)\)", PAGE, re.MULTILINE)
    assert line, f"docs/architecture.md shows no {name} = (...)"
    return [field.strip() for field in line.group(1).split(",")]


@pytest.mark.parametrize("kind", [Static, Episode], ids=lambda kind: kind.__name__)
def test_the_page_shows_the_episode_types_fields(kind):
    assert _block_fields(kind.__name__) == list(kind._fields)


def test_the_page_lists_every_controller_with_its_names():
    table = PAGE[PAGE.index("| controller | module |") :].split("\n\n")[0]
    listed = {}
    for line in table.splitlines()[2:]:
        _, module, names, _ = (cell.strip() for cell in line.strip("|").split("|"))
        listed[module.strip("`")] = re.findall(r"`([^`]+)`", names)
    assert list(listed) == list(registry.MODULES)
    for name, unit in zip(registry.MODULES, registry.CONTROLLERS, strict=True):
        modes = [unit.action_mode] if unit.action_mode is not None else []
        assert listed[name] == [*unit.names, *modes], name


@pytest.mark.parametrize("module", registry.MODULES)
def test_a_controller_is_named_in_its_module_and_the_registry_only(module):
    """A controller's strategy names appear in no library file but its own and the registry
    (the docs and the tests aside); its options too are its own (``Unit.options``)."""
    unit = registry.CONTROLLERS[registry.MODULES.index(module)]
    own = (f"ccpp_env/controllers/{module}.py", f"ccpp_env/controllers/{module}/")
    allowed = {"ccpp_env/controllers/registry.py"}
    for name in unit.names if module != "scripted" else ():  # the paper's names are everywhere
        pattern = re.compile(rf"(?<![\w-]){re.escape(name)}(?![\w-])")
        naming = {
            path for path in MODULES
            if not path.startswith(own) and pattern.search((REPO / path).read_text())
        }  # fmt: skip
        assert naming <= allowed, f"{name!r} named in {sorted(naming - allowed)}"


def test_the_face_is_light_and_a_trial_loads_no_pettingzoo(compiled_core):
    code = (
        "import sys, ccpp_env\n"
        "heavy = ('numba', 'pettingzoo', 'gymnasium', 'ccpp_env.core')\n"
        "assert not [m for m in heavy if m in sys.modules], sorted(sys.modules)\n"
        "ccpp_env.run_trial('d', 'r', 'usual', ticks=20, seed=0)\n"
        "loaded = [m for m in ('pettingzoo', 'gymnasium') if m in sys.modules]\n"
        "assert not loaded, loaded\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ})


@pytest.mark.parametrize("first", ["ccpp_env", "pettingzoo"])
def test_the_env_and_tasks_are_registered_whichever_is_imported_first(first):
    second = "pettingzoo" if first == "ccpp_env" else "ccpp_env"
    code = (
        f"import {first}, {second}\n"
        "import pettingzoo\n"
        "if hasattr(pettingzoo, 'register'):\n"
        "    for kind in ('parallel', 'aec'):\n"
        "        for env_id in ('ccpp/CCPP-v0', 'ccpp/tiny-v0'):\n"
        "            pettingzoo.spec(kind, env_id)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_static_and_episode_are_read_by_name_never_unpacked():
    unpacked = []
    for module in MODULES:
        for node in ast.walk(ast.parse((REPO / module).read_text())):
            if (
                isinstance(node, ast.Assign)
                and isinstance(node.targets[0], ast.Tuple)
                and re.search(r"(^|\.)(static|episode|sim)$", ast.unparse(node.value))
            ):
                unpacked.append(f"{module}:{node.lineno}")
    assert not unpacked, f"Static or Episode unpacked by position at {unpacked}"
