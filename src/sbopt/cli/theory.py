"""``sbopt theory --mu M | --stress-ratio S``: the paper's closed forms for one mu.

Examples
--------
>>> from sbopt.cli import main
>>> main(["theory", "--mu", "0"])  # doctest: +ELLIPSIS
{
  "outcome": "ok",
  ...
0
"""

from __future__ import annotations

import math

from sbopt.cli.validate import number
from sbopt.errors import InputError

__all__ = ["add_parser", "run"]


def add_parser(sub):
    t = sub.add_parser("theory", help="closed forms: phi, alpha_MC and the optimal stress ratio")
    t.add_argument("--mu", type=number("--mu", low=0), help="effective bulk friction (>= 0)")
    t.add_argument("--stress-ratio", type=number("--stress-ratio", low=1), help="measured constant stress ratio (>= 1)")
    t.set_defaults(func=run)
    return t


def run(args) -> dict:
    from sbopt import theory

    if (args.mu is None) == (args.stress_ratio is None):
        raise InputError("theory: give exactly one of --mu or --stress-ratio")
    mu = args.mu if args.mu is not None else theory.mu_from_stress_ratio(args.stress_ratio)
    return {
        "outcome": "ok",
        "mu": float(mu),
        "phi_deg": math.degrees(theory.phi(mu)),
        "alpha_mc_deg": math.degrees(theory.alpha_mc(mu)),
        "stress_ratio": float(theory.stress_ratio_min(mu)),
    }
