"""``sbopt plot RESULT.json --out DIR``: draw a saved result of another command.

It recognises the JSON of ``evaluate`` and ``optimize`` (the layout), ``layout`` (the
mechanism), ``rank`` (its optimum), ``fit`` (data, fit and residuals) and a catalogue's
``catalogue.json`` (its three figures), a ``detect`` result (its C_I(alpha); the intensity map
needs the fields: ``sbopt detect ... --out DIR``).
"""

from __future__ import annotations

from types import SimpleNamespace

from sbopt.cli.validate import add_figure_args, output_dir, read_json, write_figure
from sbopt.errors import InputError

__all__ = ["add_parser", "run", "kind_of"]


def add_parser(sub):
    p = sub.add_parser("plot", help="draw a saved result (evaluate, optimize, layout, rank, fit, catalogue JSON)")
    p.add_argument("file", help="a JSON result written by another sbopt command")
    add_figure_args(p, "the figures")
    p.set_defaults(func=run)
    return p


def kind_of(d) -> str:
    """Which command wrote ``d``."""
    if not isinstance(d, dict):
        raise InputError("RESULT: expected a JSON object written by an sbopt command")
    if str(d.get("schema", "")).startswith("sbopt.catalogue"):
        return "catalogue"
    if "lp" in d and "wall_slips" in d:
        return "layout"
    if "model" in d and "params" in d:
        return "fit"
    if "configurations" in d and "classes" in d:
        return "rank"
    if "scene" in d and "bands" in d and "segments" in d:
        return "layout-evaluation"
    if "angle_deg" in d:
        if "correlation" not in d:
            raise InputError("RESULT: this detect result keeps no correlation to draw (written by an older sbopt); "
                             "use sbopt detect FILE ... --out DIR")
        return "detect"
    raise InputError("RESULT: not a result of evaluate, optimize, layout, rank, fit or catalogue")


def _layout_result(d):
    bands = [SimpleNamespace(start=tuple(b["from"]), end=tuple(b["to"]), slip=b["slip"]) for b in d["bands"]]
    walls = [SimpleNamespace(start=tuple(w["from"]), end=tuple(w["to"]), slip=w["slip"]) for w in d["wall_slips"]]
    return SimpleNamespace(nodes=tuple(d["lp"]["nodes"]), bands=bands, wall_slips=walls, stress_ratio=d["stress_ratio"])


def run(args) -> dict:
    from sbopt import plot
    from sbopt.scene import Scene

    d = read_json(args.file, "RESULT")
    kind = kind_of(d)
    if not args.out:
        raise InputError("plot: give --out DIR (the directory for the figures)")
    output_dir(args.out)
    files = []
    try:
        if kind == "layout-evaluation":
            from sbopt.configuration import Configuration

            scene = Scene.from_dict(d["scene"])
            files.append(write_figure(plot.plot_configuration(Configuration.from_bands(scene.box, d["bands"]), scene),
                                      args, "configuration"))
        elif kind == "detect":
            from sbopt.plot.detection import plot_saved_correlation

            files.append(write_figure(plot_saved_correlation(d), args, "correlation"))
        elif kind == "layout":
            scene = Scene.from_dict(d["scene"])
            files.append(write_figure(plot.plot_layout(_layout_result(d), scene), args, "layout"))
        elif kind == "rank":
            from sbopt.catalogue import rebuild
            from sbopt.ranking import Ranking

            r = Ranking.from_dict(d)
            if not r.configurations:
                raise InputError("RESULT: the ranking holds no realizable configuration to draw")
            c0 = r.configurations[0]
            files.append(write_figure(plot.plot_configuration(rebuild(c0, r.scene), r.scene, title=c0.label), args,
                                      "optimum"))
        elif kind == "fit":
            from sbopt.friction.fitting import FitResult, Measurements

            pts = d.get("points")
            if not pts:
                raise InputError("RESULT: this fit result holds no 'points'; rerun sbopt fit")
            data = Measurements(pts["aspect"], pts["stress_ratio"], pts.get("stress_ratio_err"))
            res = FitResult(d["model"], {k: (v["value"], v["stderr"]) for k, v in d["params"].items()}, d["residual"],
                            d["residual_kind"], d["stderr_from"], d["n_points"], d["dof"], tuple(d.get("fitted", ())),
                            tuple(d["residuals"]) if d.get("residuals") else tuple(
                                s - f for s, f in zip(pts["stress_ratio"], d.get("fitted", pts["stress_ratio"]))))
            files.append(write_figure(plot.plot_fit(data, res), args, "fit"))
        else:
            from sbopt.catalogue import Catalogue
            from sbopt.cli.catalogue import _figures

            files += list(_figures(Catalogue.from_dict(d), args).values())
    except (KeyError, TypeError, IndexError) as exc:
        raise InputError(f"RESULT {args.file}: not a complete {kind} result (missing or malformed {exc})") from None
    return {"outcome": "ok", "kind": kind, "figures": files}
