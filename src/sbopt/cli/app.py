"""The ``sbopt`` command line: a thin layer over the library, JSON on stdout.

Exit codes mean one thing each:

* 0: a result, printed whole on stdout. Outcomes such as "not realizable", "no band
  found" or "infeasible" are results: reported in the JSON, exit 0, in every command.
* 2: bad input, or a request larger than a resource limit: one line on stderr naming
  the field (or file) and the allowed range (or the limit and how to change it).
* 1: valid input the numerics could not finish: one line on stderr.
* 141: the reader of stdout went away (``sbopt ... | head``): nothing more is written.

Nothing is printed on stdout unless the whole result is valid JSON; no traceback is
ever shown. Warnings from the libraries are captured and logged to the ``sbopt``
logger, which ``-v`` shows on stderr.
"""

from __future__ import annotations

import argparse
import logging
import sys
import warnings
from typing import Sequence

from sbopt.cli import catalogue, dem, detect, evaluate, fit, layout, optimize, plot, rank, theory
from sbopt.cli.output import emit, render
from sbopt.cli.summary import SUMMARIES, add_summary_arg
from sbopt.errors import InputError, NumericalError

__all__ = ["main", "build_parser", "COMMANDS"]

#: The commands, in the order of the help text; each module has ``add_parser`` and ``run``.
COMMANDS = (theory, evaluate, optimize, rank, catalogue, layout, detect, fit, plot)

log = logging.getLogger("sbopt")


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as :class:`InputError` (one line, exit 2) instead of usage + exit."""

    def error(self, message):  # noqa: D102
        raise InputError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    from sbopt import __version__
    from sbopt.resources import parse_memory

    p = _Parser(prog="sbopt", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"sbopt {__version__}")
    p.add_argument("-v", "--verbose", action="count", default=0,
                   help="log caught failures and warnings on stderr (-vv: debug)")
    p.add_argument("--max-memory", type=parse_memory, default=None, metavar="SIZE",
                   help="refuse work estimated to need more memory than SIZE (e.g. 4G, 500M; "
                        "default: a quarter of the machine's memory)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    parsers = []
    for module in COMMANDS:
        sp = module.add_parser(sub)
        if sp.prog.split()[-1] in SUMMARIES:
            add_summary_arg(sp)
        parsers.append(sp)
    parsers += dem.add_parsers(sub)
    for sp in parsers:
        sp.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        sp.add_argument("--max-memory", type=parse_memory, default=argparse.SUPPRESS, metavar="SIZE",
                        help=argparse.SUPPRESS)
    return p


class _Capture(logging.Handler):
    """Keeps the run's log records quiet unless ``-v`` asked for them on stderr."""

    def __init__(self, verbose: int):
        super().__init__(logging.DEBUG if verbose > 1 else logging.INFO)
        self.verbose = verbose
        self.setFormatter(logging.Formatter("sbopt: %(levelname)s: %(message)s"))

    def emit(self, record):
        if self.verbose:
            sys.stderr.write(self.format(record) + "\n")


def _one_line(text: str) -> str:
    return " ".join(str(text).split()) or "(no message)"


def _run(argv, handler: "_Capture") -> tuple[int, str | None, str | None]:
    """``(code, stdout text, stderr line)`` of one command; raises only SystemExit(0) of --help."""
    from sbopt.resources import memory_limit, single_threaded_blas

    try:
        args = build_parser().parse_args(argv)
        handler.verbose = args.verbose
        handler.setLevel(logging.DEBUG if args.verbose > 1 else logging.INFO)
        # every command on one BLAS thread: many small BLAS calls (sbopt.resources)
        with memory_limit(args.max_memory), single_threaded_blas():
            result = args.func(args)
            if isinstance(result, dict) and "_text" in result:  # a command's own table (sbopt compare --summary)
                summary = result["_text"]
            else:
                summary = SUMMARIES[args.command](result) if getattr(args, "summary", False) else None
            return 0, render(result, summary), None
    except InputError as exc:
        log.info("input error", exc_info=True)
        return 2, None, f"sbopt: error: {_one_line(exc)}"
    except RecursionError:
        log.info("recursion", exc_info=True)
        return 2, None, "sbopt: error: the input is nested too deeply"
    except (NumericalError, RuntimeError, ArithmeticError, MemoryError) as exc:
        log.info("numerical failure", exc_info=True)
        if isinstance(exc, (NumericalError, RuntimeError)):
            msg = _one_line(exc)
        else:
            msg = f"{'out of memory' if isinstance(exc, MemoryError) else type(exc).__name__}: {_one_line(exc)}"
        return 1, None, f"sbopt: failed: {msg}"
    except KeyboardInterrupt:
        return 130, None, "sbopt: interrupted"
    except Exception as exc:  # a bug: still one line, the traceback in the log (-v)
        log.error("internal error", exc_info=True)
        return 1, None, f"sbopt: failed: internal error ({type(exc).__name__}: {_one_line(exc)}); rerun with -v"


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit code (see the module doc)."""
    handler = _Capture(0)
    saved = (log.level, log.propagate, list(log.handlers))
    log.handlers[:] = [handler]
    log.setLevel(logging.DEBUG)
    log.propagate = False
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                code, out, err = _run(argv, handler)
            except SystemExit as exc:  # --help, --version: argparse printed them
                return exc.code if isinstance(exc.code, int) else 0
            for w in caught:
                log.warning("%s: %s (%s:%s)", w.category.__name__, w.message, w.filename, w.lineno)
        if err is not None:
            try:
                sys.stderr.write(err + "\n")
                sys.stderr.flush()
            except (BrokenPipeError, OSError):
                pass
            return code
        return emit(out) or code
    finally:
        log.setLevel(saved[0])
        log.propagate = saved[1]
        log.handlers[:] = saved[2]
