"""``python -m fsvs``: the same command line as the ``fsvs`` console script."""

from .cli import main

raise SystemExit(main())
