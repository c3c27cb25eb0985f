"""``python -m sbopt``: the command line."""

from sbopt.cli import main

raise SystemExit(main())
