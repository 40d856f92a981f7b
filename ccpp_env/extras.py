"""Optional dependencies: the error that names the extra to install, and lazy attributes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


class DependencyNotInstalled(ImportError):
    """An optional dependency is missing; the message says which extra brings it.

    Like Gymnasium's error of the same name: ``pip install 'ccpp-env[<extra>]'`` fixes it.
    """


def require(module: str, extra: str, purpose: str) -> None:
    """Import ``module`` or raise ``DependencyNotInstalled`` naming ``extra`` and ``purpose``.

    >>> require("json", "plot", "figures")  # present: nothing happens
    """
    import importlib

    try:
        importlib.import_module(module)
    except ImportError as error:
        raise DependencyNotInstalled(
            f"{purpose} need{'s' if not purpose.endswith('s') else ''} {module}, which is not "
            f"installed ({error}): pip install 'ccpp-env[{extra}]'"
        ) from error


def lazy_attributes(
    module: str, sources: dict[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``module``, which load its names on first use.

    Each name of ``sources`` is imported from the module it maps to when it is first read
    (PEP 562), so importing ``module`` stays cheap. A name that maps to
    ``f"{module}.{name}"`` is that submodule.

    >>> getattr_, dir_ = lazy_attributes("demo", {"dumps": "json"})
    >>> getattr_("dumps").__name__
    'dumps'
    """
    import importlib
    import sys

    def __getattr__(name: str) -> Any:
        source = sources.get(name)
        if source is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        loaded = importlib.import_module(source)
        value = loaded if source == f"{module}.{name}" else getattr(loaded, name)
        namespace = sys.modules.get(module)
        if namespace is not None:
            setattr(namespace, name, value)  # later lookups skip __getattr__
        return value

    def __dir__() -> list[str]:
        namespace = sys.modules.get(module)
        return sorted({*(vars(namespace) if namespace else ()), *sources})

    return __getattr__, __dir__
