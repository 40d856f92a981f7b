"""The numba tooling of the package: its decorators, the cache, record dtypes.

Five decorators say how a function is compiled (``docs/performance.md``, "Compiling", has
the measurements):

- ``entry``: what Python calls on a hot path (a trial's ``advance``), and
  ``allocating_entry``, one that creates arrays or reads typed lists (the env's ``run_copies``);
- ``kernel``: a compiled function of its own, without the wrapper Python would call it by
  (``Kernel``), called by compiled code. It works in the arrays it is given and creates none,
  so it is compiled without numba's reference counting (``UNCOUNTED``);
- ``inline_kernel``: a ``kernel`` that LLVM inlines into its callers (the functions called
  per robot and tick, and the steps of a decision into the decision);
- ``allocating_kernel``: a ``kernel`` that creates arrays (scratch space of a search), and so
  keeps the reference counting that frees them.

``error_model="numpy"`` drops the ZeroDivisionError checks that numba otherwise puts around
every division and modulo. The configs validate every divisor on construction, so no check
is lost that could fire. ``cache=True`` stores compiled code under ``~/.cache/ccpp_env/``, in
a folder named by ``kernel_digest``, so only the first run after a change of compiled code
compiles, and it says so (``CompileNotice``).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import logging
import os
from collections.abc import Callable, Container
from pathlib import Path
from typing import Any

import numba
import numpy as np
from numba import njit, types
from numba.core import event
from numba.core.registry import CPUDispatcher

#: What compiled code is made of: every module of these packages, and these modules (paths
#: under ``ccpp_env/``). ``tests/test_architecture.py`` checks that every module defining a
#: compiled function is here, and that these modules import no other module of the package.
KERNEL_PACKAGES = ("core", "planning", "controllers")
KERNEL_MODULES = ("envs/copies.py", "envs/observations.py", "checks.py")

_ROOT = Path(__file__).resolve().parents[1]


def kernel_sources() -> list[Path]:
    """The source files of the compiled code, in a fixed order."""
    files = [path for package in KERNEL_PACKAGES for path in (_ROOT / package).rglob("*.py")]
    return sorted({*files, *(_ROOT / module for module in KERNEL_MODULES)})


def _code_without_docstrings(source: str) -> str:
    """The module's syntax tree, docstrings left out: what an edit of code changes."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            body[0] = ast.Pass()
    return ast.dump(tree)


@functools.lru_cache(maxsize=1)
def kernel_digest() -> str:
    """A hash of the code of ``kernel_sources()``: the numba cache's folder name.

    numba keys a cached function on its own file only, so a change in a function it calls
    from another file would leave stale machine code behind. Caching under a folder named by
    this hash makes a change to any compiled code start from a clean cache, while an edit of
    the env's Python side, the CLI, the sweeps, the baselines or any docstring or comment
    keeps it.
    """
    digest = hashlib.sha256()
    for path in kernel_sources():
        digest.update(path.relative_to(_ROOT).as_posix().encode())
        digest.update(_code_without_docstrings(path.read_text()).encode())
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """A hash of every source file of the package: the code a trial ran (``code_version``)."""
    digest = hashlib.sha256()
    for path in sorted(_ROOT.rglob("*.py")):
        digest.update(path.relative_to(_ROOT).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


if not os.environ.get("NUMBA_CACHE_DIR"):  # a user's choice wins
    _cache_home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    _cache_dir = _cache_home / "ccpp_env" / f"numba-{kernel_digest()}"
    numba.config.CACHE_DIR = str(_cache_dir)  # type: ignore[attr-defined]  # set at import


#: The functions Python calls first, what each is, and the seconds each adds on 2 cores to
#: compiling the tick loop of the controller it plays (``benchmarks/compile_time.py``).
ANNOUNCED = {
    "advance": ("the simulation's tick loop", 0),
    "run_copies": ("the env's reset and step", 10),
}

#: Per controller, by the class of its constants: its name and about how many seconds its
#: tick loop takes to compile from an empty cache on 2 cores (``Unit.compile_seconds``;
#: ``ccpp_env.controllers.registry`` fills it).
COMPILE_SECONDS: dict[type, tuple[str, int]] = {}


def classes_in(numba_type: Any, wanted: Container[type]) -> list[type]:
    """The NamedTuple classes of ``wanted`` in a numba type or a signature, outermost first.

    Walks tuples' members and containers' item types.
    """
    cls: type | None = getattr(numba_type, "instance_class", None)  # a NamedTuple type's class
    if isinstance(numba_type, types.BaseNamedTuple) and cls is not None and cls in wanted:
        return [cls]
    if isinstance(numba_type, tuple):
        inner: list[Any] = list(numba_type)
    else:
        inner = list(getattr(numba_type, "types", None) or [getattr(numba_type, "dtype", None)])
    return [found for item in inner if item is not None for found in classes_in(item, wanted)]


class CompileNotice(event.Listener):
    """One line on the ``ccpp_env`` logger when a function of ``ANNOUNCED`` compiles.

    The line names the controller whose tick loop compiles (each compiles its own) and the
    seconds it takes, from ``COMPILE_SECONDS``.

    numba reports a compile only on a cache miss, so the line appears on the first run after
    an install or a change of the compiled code, whichever call started it (a library call,
    the env, the CLI), and never when the cache is loaded. ``logging`` shows it on stderr
    unless the application configures the ``ccpp_env`` logger otherwise.
    """

    def __init__(self) -> None:
        self.depth = 0
        self.announced: list[str] = []  # the functions announced in this process

    def on_start(self, event_: event.Event) -> None:
        """Announce an outermost compile of an announced function."""
        self.depth += 1
        function = getattr(event_.data["dispatcher"], "py_func", None)
        name = getattr(function, "__name__", "")
        if self.depth == 1 and name in ANNOUNCED and function.__module__.startswith("ccpp_env"):
            what, extra = ANNOUNCED[name]
            found = classes_in(event_.data.get("args", ()), COMPILE_SECONDS)
            slowest = max((s for _, s in COMPILE_SECONDS.values()), default=30)
            unknown = ("its controller", slowest)
            controller, seconds = COMPILE_SECONDS[found[0]] if found else unknown
            self.announced.append(name)
            logging.getLogger("ccpp_env").warning(
                "ccpp_env: compiling %s (%s) for %s, once per version of the code: "
                "about %d s on 2 cores; later runs load it from %s", what, name, controller,
                seconds + extra, numba.config.CACHE_DIR,  # type: ignore[attr-defined]
            )  # fmt: skip

    def on_end(self, event_: event.Event) -> None:
        """Close one level of a (nested) compile."""
        self.depth -= 1


NOTICE = CompileNotice()
event.register("numba:compile", NOTICE)


#: The options of every compiled function of the package besides caching (numpy's error
#: model: a division by zero gives inf or NaN, with no test and no exception path).
OPTIONS: dict[str, Any] = {"error_model": "numpy", "nogil": True}
_OPTIONS: dict[str, Any] = {"cache": True, **OPTIONS}

#: The options of a function that creates no array: no reference counting. numba otherwise
#: counts a reference to every array of a tuple each time the code takes the tuple apart
#: (``episode.world``), and a function of ``(static, episode)`` holds some sixty arrays:
#: with the counting, the scripted agents' tick loop took 2.3 times as long to compile and
#: a trial of ``r`` ran 20-40 % slower (``docs/performance.md``). Without it, an array
#: created in the function, or returned to it by a call, is never freed: numba refuses the
#: first when it compiles, and the second is what ``allocating_kernel`` is for
#: (``tests/test_compiling.py`` checks that only such functions pass arrays back).
UNCOUNTED: dict[str, Any] = {"_nrt": False}


class Kernel(CPUDispatcher):
    """A compiled function without a CPython wrapper, called directly by compiled callers.

    numba gives every compiled function a wrapper that unboxes its arguments from Python
    objects, whether Python ever calls it or not. For a function of ``(static, episode)``
    that is some 120 arrays to unbox: about 2 s of code generation a function, most of a cold
    compile of the whole core (measured by ``benchmarks/compile_time.py``). A kernel has no
    wrapper; a call from Python goes through a small entry function compiled (and cached) on
    the first such call, so every kernel can still be called and tested from Python.
    Functions that Python calls on a hot path are declared with ``entry`` instead.
    """

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        """Call the kernel from Python (through its entry function)."""
        caller = self.__dict__.get("_python_entry")
        if caller is None:
            caller = self.__dict__["_python_entry"] = _python_entry(self)
        if kwargs or len(args) != self.py_func.__code__.co_argcount:
            bound = inspect.signature(self.py_func).bind(*args, **kwargs)
            bound.apply_defaults()  # the same argument types however the call is spelled
            args = bound.args
        return caller(*args)


def _python_entry(kernel: Kernel) -> Any:
    """A compiled function with a CPython wrapper that calls ``kernel``.

    It is defined as if in the kernel's own source file (same module, a line of its own), so
    numba caches it beside the kernel and drops it when that file changes.
    """
    function = kernel.py_func
    name = f"{function.__name__}__from_python"
    source = "\n" * (function.__code__.co_firstlineno - 1)
    source += f"def {name}(*args):\n    return KERNEL(*args)\n"
    namespace: dict[str, Any] = {"KERNEL": kernel, "__name__": function.__module__}
    exec(compile(source, inspect.getsourcefile(function) or "<kernel>", "exec"), namespace)
    return njit(**_OPTIONS)(namespace[name])


def _kernel(function: Callable[..., Any], **options: Any) -> Any:
    wrapperless: dict[str, Any] = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
    dispatcher = njit(**{**wrapperless, **_OPTIONS, **UNCOUNTED, **options})(function)
    if isinstance(dispatcher, CPUDispatcher):  # not so under NUMBA_DISABLE_JIT=1
        dispatcher.__class__ = Kernel
    return dispatcher


def kernel(function: Callable[..., Any]) -> Any:
    """Decorator for a compiled function of the core or the planners (a ``Kernel``).

    It is never inlined, even into an ``inline_kernel``: numba hands a caller's
    ``forceinline`` on to every callee that does not set its own, which had inlined the
    whole planner into the tick loop, and every compiled level above a function optimises
    and emits it again (``docs/performance.md``, "Compiling").
    """
    return _kernel(function, forceinline=False)


def inline_kernel(function: Callable[..., Any]) -> Any:
    """A ``kernel`` LLVM inlines into its callers.

    For the functions called per agent and tick, and for the steps of a decision: a call
    hands on the state tuples as hundreds of scalars, so the core runs many times faster
    with them inlined. A decision itself (the scripted agents' ``_decide``) is a ``kernel``:
    called once per trip, it is compiled once instead of at every level above it.
    """
    return _kernel(function, forceinline=True)


def allocating_kernel(function: Callable[..., Any]) -> Any:
    """A ``kernel`` that creates arrays: compiled with numba's reference counting.

    Its own scratch arrays are freed when it returns. An array it returns must be taken
    by an ``allocating_kernel`` (or Python), which frees it in turn.
    """
    return _kernel(function, forceinline=False, _nrt=True)


#: Decorator for a compiled function that Python calls on a hot path (a trial's ``advance``):
#: a plain numba function, with its CPython wrapper, that creates no array (``UNCOUNTED``).
entry = njit(**_OPTIONS, **UNCOUNTED)

#: An ``entry`` that creates arrays or reads numba's typed containers (the env's
#: ``run_copies``, which holds its copies in typed lists): with reference counting.
allocating_entry = njit(**_OPTIONS)


def record_dtype(fields: list[tuple[str, type]]) -> np.dtype:
    """An aligned structured dtype whose elements are ``np.record``.

    ``a[i].field`` then reads and writes the same way compiled and in plain Python
    (``NUMBA_DISABLE_JIT=1``). A field may not shadow an attribute of numpy scalars (such as
    ``size``): plain Python would read the attribute instead of the field.

    Raises:
        ValueError: if a field name shadows such an attribute.
    """
    shadowed = sorted({name for name, _ in fields} & set(dir(np.record)))
    if shadowed:
        raise ValueError(f"record fields {shadowed} shadow attributes of np.record; rename them")
    return np.dtype((np.record, fields), align=True)
