"""The ``sbopt fit`` command: ``sbopt fit DATA.csv --model x|incomplete-x|constant``.

Prints ``{"model", "params": {"mu": {"value", "stderr"}, ...}, "residual", ...}``.
``add_parser(subparsers)`` registers ``fit`` with ``set_defaults(func=run)``; ``run(args)``
returns the JSON-able dict and raises :class:`sbopt.errors.InputError` on bad input.
"""

from __future__ import annotations

import argparse

from sbopt.cli.validate import add_figure_args, input_file, output_dir, write_figure

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``fit`` sub-command on an ``argparse`` sub-parsers object."""
    p = subparsers.add_parser(
        "fit",
        help="fit mu (and mu_w) to measured stress ratios against the aspect ratio",
        description="Weighted least squares of the X curve, the frictional incomplete-X curve, or a "
        "constant stress ratio, to a CSV with columns aspect (= tan beta), stress_ratio[, stress_ratio_err].",
    )
    p.add_argument("file", help="CSV: aspect, stress_ratio, optional stress_ratio_err; '#' lines are comments")
    p.add_argument("--model", type=model_name, required=True, metavar="{x,incomplete-x,constant}",
                   help="the curve fitted: the X (fits mu), the incomplete X with frictional walls (mu and "
                        "mu_w) or a constant stress ratio")
    p.add_argument("--errors", metavar="COLUMN", default=None,
                   help="column of measured error bars of the stress ratio (default: stress_ratio_err if present); "
                        "with error bars the fit reports chi^2, dof, reduced chi^2 and p, and warns when rejected")
    add_figure_args(p, "data, fit and residuals (fit.FORMAT)")
    p.set_defaults(func=run)
    return p


def model_name(text: str) -> str:
    """``--model``: one of :data:`sbopt.friction.fitting.MODELS` (imported here, where it is used: the
    fitting modules need scipy.optimize, which the other commands start without)."""
    from sbopt.friction.fitting import MODELS

    if text not in MODELS:
        raise argparse.ArgumentTypeError(f"must be one of {', '.join(MODELS)}, got {text!r}")
    return text


def run(args) -> dict:
    """Fit and return the JSON-able result."""
    from sbopt.friction.fitting import fit, read_measurements

    path = input_file(args.file, "FILE")
    if args.out:
        output_dir(args.out)
    data = read_measurements(path, errors=args.errors)
    result = fit(data, args.model)
    out = {"outcome": "ok", **result.to_dict()}
    out["points"] = {"aspect": data.aspect.tolist(), "stress_ratio": data.stress_ratio.tolist(),
                     "stress_ratio_err": None if data.stress_ratio_err is None else data.stress_ratio_err.tolist()}
    out["fitted"], out["residuals"] = list(result.fitted), list(result.residuals)
    if args.out:
        from sbopt.plot import plot_fit

        out["figures"] = [write_figure(plot_fit(data, result), args, "fit")]
    return out
