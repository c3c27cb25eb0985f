"""``sbopt simulate`` and ``sbopt compare``: the DEM commands.

Their arguments and runs live with the DEM package (:mod:`sbopt.dem.command`); this module
registers them on the command line like every other command.
"""

from __future__ import annotations

__all__ = ["add_parsers"]


def add_parsers(sub) -> list:
    """Register ``simulate`` and ``compare``; returns their parsers."""
    from sbopt.dem.command import add_parsers as add

    before = set(sub.choices)
    add(sub)
    return [p for name, p in sub.choices.items() if name not in before]
