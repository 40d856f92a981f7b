"""Optional dependencies: the error that names the extra to install."""

from __future__ import annotations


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
