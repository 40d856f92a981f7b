"""``python -m ccpp_env.cli``: the ``ccpp`` command."""

from ccpp_env.cli.command import main

raise SystemExit(main())
