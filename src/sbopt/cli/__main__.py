"""``python -m sbopt.cli``: the command line (as ``python -m sbopt``)."""

from sbopt.cli import main

raise SystemExit(main())
