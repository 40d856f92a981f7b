"""Optional dependencies: the error that names the extra to install."""

from __future__ import annotations


class DependencyNotInstalled(ImportError):
    """An optional dependency is missing; the message says which extra brings it.

    Like Gymnasium's error of the same name: ``pip install 'ccpp-env[<extra>]'`` fixes it.
    """
