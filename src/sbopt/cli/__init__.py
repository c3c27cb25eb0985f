"""The ``sbopt`` command line: one module per command, shared validators, one output path.

Each command module (``theory``, ``evaluate``, ``optimize``, ``rank``, ``catalogue``,
``layout``, ``detect``, ``fit``) has ``add_parser(subparsers)`` and ``run(args) -> dict``.
:mod:`sbopt.cli.validate` holds the validators, :mod:`sbopt.cli.output` the one path to
stdout, and :mod:`sbopt.cli.app` the parser and :func:`main` with its exit codes.
"""

from sbopt.cli.app import build_parser, main

__all__ = ["main", "build_parser"]
