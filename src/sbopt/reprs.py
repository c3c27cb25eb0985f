"""Compact text, HTML and SVG representations of the results (for the REPL and Jupyter).

A repr says what the object is in one line; the HTML of a ranking is a thumbnail of its
optimum and a short table of its best configurations; the SVG of a configuration is a thumbnail of the box, its
bands and its domains, drawn without matplotlib.

Examples
--------
>>> from sbopt.scene import Box
>>> from sbopt.configuration import Configuration
>>> c = Configuration.from_bands(Box(2.0, 1.0), [[(0, 0), (2, 1)], [(0, 1), (2, 0)]])
>>> configuration_repr(c)
'Configuration(box 2 x 1, 4 domains, 4 segments, 2 bands)'
>>> configuration_svg(c).startswith("<svg")
True
"""

from __future__ import annotations

import html
import logging
import math

__all__ = ["configuration_repr", "configuration_svg", "evaluation_repr", "ranking_repr", "ranking_html",
           "catalogue_repr"]


def _n(x) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.6g}"


def configuration_repr(c) -> str:
    return (f"Configuration(box {c.box.width:g} x {c.box.height:g}, {len(c.domains)} domains, "
            f"{len(c.segments)} segments, {len(c.bands)} bands)")


def configuration_svg(c, size: int = 160) -> str:
    """A thumbnail: domains in light grey, bands in black, the box outlined."""
    W, H = c.box.width, c.box.height
    k = size / max(W, H)
    w, h = W * k, H * k
    pt = lambda x, y: f"{x * k + 2:.2f},{h - y * k + 2:.2f}"  # noqa: E731
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w + 4:.0f}" height="{h + 4:.0f}">']
    for d in c.domains:
        xs, ys = d.polygon.exterior.xy
        out.append(f'<polygon points="{" ".join(pt(x, y) for x, y in zip(xs, ys))}" fill="#eeeeee" stroke="none"/>')
    for s in c.segments:
        out.append(f'<line x1="{s.p[0] * k + 2:.2f}" y1="{h - s.p[1] * k + 2:.2f}" x2="{s.q[0] * k + 2:.2f}" '
                   f'y2="{h - s.q[1] * k + 2:.2f}" stroke="black" stroke-width="1.5"/>')
    out.append(f'<rect x="2" y="2" width="{w:.2f}" height="{h:.2f}" fill="none" stroke="black" stroke-width="2"/>')
    return "".join(out) + "</svg>"


def evaluation_repr(e) -> str:
    state = "realizable" if e.realizable else ("not realizable" if e.admissible else "not admissible")
    return f"Evaluation({state}, e={_n(e.dissipation)}, s={_n(e.stress_ratio)}, dof={e.kinematic_dof})"


def _scene(s) -> str:
    return f"tan(beta)={s.box.aspect:.4g}, mu={s.mu:.4g}, mu_w={s.wall_friction:.4g}"


def _failed(r) -> int:
    return sum(1 for o in getattr(r, "outcomes", ()) if o.get("verdict") == "solver_failed")


def ranking_repr(r) -> str:
    if not r.configurations:
        return f"Ranking({_scene(r.scene)}: no realizable configuration, {_failed(r)} failed in the solver)"
    c = r.configurations[0]
    return (f"Ranking({_scene(r.scene)}: {len(r.configurations)} configurations, {len(r.classes)} classes, "
            f"{_failed(r)} failed; best s={_n(c.stress_ratio)} {c.label!r}, unique={r.optimum.get('unique')})")


def ranking_html(r, top: int = 10) -> str:
    rows = "".join(f"<tr><td>{k}</td><td>{c.class_id}</td><td>{_n(c.dissipation)}</td><td>{_n(c.stress_ratio)}</td>"
                   f"<td>{html.escape(c.label)}</td></tr>" for k, c in enumerate(r.configurations[:top]))
    more = len(r.configurations) - top
    tail = f"<tr><td colspan='5'>... {more} more (to_frame() has all)</td></tr>" if more > 0 else ""
    thumb = ""
    if r.configurations:
        try:
            from sbopt.catalogue import rebuild

            thumb = configuration_svg(rebuild(r.configurations[0], r.scene), size=120)
        except (KeyError, ValueError) as exc:  # a spec that no longer builds: the table alone, and say why
            logging.getLogger("sbopt").info("ranking thumbnail not drawn: %s", exc)
    return (f"<p><b>Ranking</b> {html.escape(_scene(r.scene))}: {len(r.configurations)} configurations, "
            f"unique optimum: {r.optimum.get('unique')}</p>{thumb}<table><tr><th>rank</th><th>class</th><th>e</th><th>s</th>"
            f"<th>layout</th></tr>{rows}{tail}</table>")


def catalogue_repr(cat) -> str:
    if not cat.rankings:
        return "Catalogue(0 scenes)"
    a = sorted({r.scene.box.aspect for r in cat.rankings})
    mu = sorted({r.scene.mu for r in cat.rankings})
    mw = sorted({r.scene.wall_friction for r in cat.rankings})
    rng = lambda v: f"{v[0]:.4g}" if len(v) == 1 else f"{v[0]:.4g}..{v[-1]:.4g} ({len(v)})"  # noqa: E731
    return f"Catalogue({len(cat.rankings)} scenes: tan(beta) {rng(a)}, mu {rng(mu)}, mu_w {rng(mw)})"
