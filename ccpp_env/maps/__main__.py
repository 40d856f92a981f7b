"""``python -m ccpp_env.maps [--check]``: rewrite (or check) the packaged map data files."""

from ccpp_env.maps.layouts import main

raise SystemExit(main())
