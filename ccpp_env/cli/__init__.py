"""The command line: the ``ccpp`` command (``command``) and its subcommands' modules.

``args`` turns a dataclass into options (the benchmarks' scripts use it), ``options`` the
model options every subcommand shares; ``tasks``, ``sweep`` (``sweep`` and ``report``),
``record`` and ``diagnose`` each add one subcommand. ``main`` loads on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ccpp_env.extras import lazy_attributes

if TYPE_CHECKING:
    from ccpp_env.cli.command import main

__getattr__, __dir__ = lazy_attributes(__name__, {"main": "ccpp_env.cli.command"})

__all__ = ["main"]
