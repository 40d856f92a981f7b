"""The one numba decorator of the package.

``error_model="numpy"`` drops the ZeroDivisionError checks that numba otherwise puts around
every division and modulo: their exception paths keep numba from pruning reference-count
updates of the state arrays, which then cost more than the work of a tick. The configs
validate every divisor on construction, so no check is lost that could fire.
``cache=True`` stores compiled code (under ``~/.cache/ccpp_env/``, see ``_source_digest``), so
only the first run after a change compiles.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
import numpy as np
from numba import njit


def _source_digest() -> str:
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
    _cache_dir = _cache_home / "ccpp_env" / f"numba-{_source_digest()}"
    numba.config.CACHE_DIR = str(_cache_dir)  # type: ignore[attr-defined]  # set at import

#: Decorator for a compiled function of the core or the planners.
kernel = njit(cache=True, error_model="numpy", nogil=True)
#: For small functions called in per-tick loops: LLVM inlines them into the caller, where the
#: reference-count updates of the arrays they are given can be pruned.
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
