"""The one numba decorator of the package.

``error_model="numpy"`` drops the ZeroDivisionError checks that numba otherwise puts around
every division and modulo: their exception paths keep numba from pruning reference-count
updates of the state arrays, which then cost more than the work of a tick. The configs
validate every divisor on construction, so no check is lost that could fire.
``cache=True`` stores compiled code next to the sources, so only the first run compiles.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Decorator for a compiled function of the core or the planners.
kernel = njit(cache=True, error_model="numpy", nogil=True)
#: For small functions called in per-tick loops: LLVM inlines them into the caller, where the
#: reference-count updates of the arrays they are given can be pruned.
inline_kernel = njit(cache=True, error_model="numpy", nogil=True, forceinline=True)


def record_dtype(fields: list[tuple[str, type]]) -> np.dtype:
    """An aligned structured dtype whose elements are ``np.record``.

    ``a[i].field`` then reads and writes the same way compiled and in plain Python
    (``NUMBA_DISABLE_JIT=1``).
    """
    return np.dtype((np.record, fields), align=True)
