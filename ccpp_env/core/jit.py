"""The numba tooling of the package: one decorator, record dtypes, and ``borrow``.

``error_model="numpy"`` drops the ZeroDivisionError checks that numba otherwise puts around
every division and modulo: their exception paths keep numba from pruning reference-count
updates of the state arrays. The configs validate every divisor on construction, so no check
is lost that could fire. ``cache=True`` stores compiled code (under ``~/.cache/ccpp_env/``, see
``source_digest``), so only the first run after a change compiles. ``borrow`` removes the
reference counting of the state arrays inside a compiled entry point (see its docstring).
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TypeVar, cast

import numba
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, overload

T = TypeVar("T")


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """A hash of every source file of the package.

    numba keys a cached function on its own file only, so a change in a function it calls
    from another file would leave stale machine code behind. Caching under a directory named
    by this hash makes any change to the package start from a clean cache.
    """
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


if not os.environ.get("NUMBA_CACHE_DIR"):  # a user's choice wins
    _cache_home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    _cache_dir = _cache_home / "ccpp_env" / f"numba-{source_digest()}"
    numba.config.CACHE_DIR = str(_cache_dir)  # type: ignore[attr-defined]  # set at import


def is_compiled() -> bool:
    """Whether numba's cache holds compiled code of these sources (a first run compiles)."""
    folder = Path(numba.config.CACHE_DIR)  # type: ignore[attr-defined]
    return folder.is_dir() and any(folder.rglob("*.nbi"))


def announce_compilation(stream: Any = None) -> bool:
    """Say once, on ``stream`` (stderr), that a first run compiles; True if it will."""
    import sys

    if is_compiled():
        return False
    print("compiling the simulation core (first run only, about a minute; later runs load it "
          f"from {numba.config.CACHE_DIR})", file=stream or sys.stderr, flush=True)  # type: ignore[attr-defined]  # fmt: skip
    return True


#: Decorator for a compiled function of the core or the planners.
kernel = njit(cache=True, error_model="numpy", nogil=True)
#: For small functions called per agent and tick: LLVM inlines them into their caller (measured
#: 20-30% faster trials than plain calls).
inline_kernel = njit(cache=True, error_model="numpy", nogil=True, forceinline=True)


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


def borrow(value: T) -> T:
    """``value`` itself in plain Python; compiled, the same value with unmanaged arrays.

    Every array handed to a compiled call costs a pair of atomic reference-count updates in
    numba, which the optimiser cannot remove across calls: with the state split into a few
    dozen arrays that is most of the time of a tick. A compiled entry point that owns its
    arguments for the whole call (``advance``) borrows them once: the borrowed arrays share
    data, shape and strides but carry no memory-manager pointer, so the updates become null
    checks. A ``np.random.Generator`` is borrowed the same way (its draws go to the same bit
    generator): it is handed to a function per agent and tick. Borrowed values must not
    outlive the call, so never return or store them.
    """
    return value


def _unmanaged(context: Any, builder: Any, ty: types.Type, value: Any) -> Any:
    if isinstance(ty, types.Array):
        source = context.make_array(ty)(context, builder, value=value)
        target = context.make_array(ty)(context, builder)
        target.meminfo = cgutils.get_null_value(target.meminfo.type)
        target.parent = cgutils.get_null_value(target.parent.type)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(target, name, getattr(source, name))
        return target._getvalue()
    if isinstance(ty, types.NumPyRandomGeneratorType):
        # The generator's state lives in its bit generator; only the meminfo is counted.
        source = cgutils.create_struct_proxy(ty)(context, builder, value=value)
        target = cgutils.create_struct_proxy(ty)(context, builder)
        target.bit_generator = source.bit_generator
        target.meminfo = cgutils.get_null_value(target.meminfo.type)
        target.parent = cgutils.get_null_value(target.parent.type)
        return target._getvalue()
    if isinstance(ty, types.BaseTuple):
        members = list(cast(Iterable[types.Type], ty))  # a tuple type iterates its members
        items = [
            _unmanaged(context, builder, item, builder.extract_value(value, k))
            for k, item in enumerate(members)
        ]
        return context.make_tuple(builder, ty, items)
    return value


@intrinsic
def _borrow(typingctx: Any, value: types.Type) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return _unmanaged(context, builder, signature.args[0], args[0])

    return value(value), codegen


@overload(borrow)
def _overload_borrow(value):  # noqa: ANN001 - numba matches the implementation's signature
    return lambda value: _borrow(value)  # type: ignore[call-arg]  # numba supplies typingctx
