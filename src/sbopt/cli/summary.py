"""``--summary``: a short aligned table instead of the JSON, built from the JSON result.

The tables are made from the same dictionary the JSON would print, so the two never
disagree. Numbers are printed with 6 significant digits.

Examples
--------
>>> print(table([["a", 1.0], ["bb", 2.5e-9]], ["name", "value"]), end="")
name  value
----  -------
a     1
bb    2.5e-09
"""

from __future__ import annotations

from typing import Any, Sequence

__all__ = ["table", "fmt", "SUMMARIES", "add_summary_arg"]


def fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def table(rows: Sequence[Sequence[Any]], headers: Sequence[str]) -> str:
    """Columns aligned on the left, a rule under the header."""
    cells = [[fmt(c) for c in r] for r in rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]
    line = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa: E731
    return "\n".join([line(headers), line(["-" * w for w in widths])] + [line(r) for r in cells]) + "\n"


def _pairs(d: dict, keys) -> str:
    return table([[k, d.get(k)] for k in keys if k in d], ["quantity", "value"])


def evaluate(d: dict) -> str:
    head = _pairs(d, ["outcome", "admissible", "realizable", "dissipation", "stress_ratio", "stress_ratio_energy",
                      "kinematic_dof", "mechanisms_examined"])
    segs = [[s["index"], s["angle_deg"], s["length"], s.get("slip"), s.get("normal_force")] for s in d.get("segments", [])]
    return head + "\n" + table(segs, ["segment", "angle_deg", "length", "slip", "normal_force"])


def _short(text: str, n: int) -> str:
    """``text`` cut to ``n`` characters, with an ellipsis when cut."""
    return text if len(text) <= n else text[: n - 3] + "..."


def rank(d: dict) -> str:
    rows = [[k, c["class"], c["dissipation"], c["stress_ratio"], _short(c["label"], 60)]
            for k, c in enumerate(d.get("configurations", []))]
    opt = d.get("optimum", {})
    counts = d.get("outcomes", {})
    g = opt.get("global_check")
    grid = ([[f"grid {g['grid']} layout s", g.get("polished_stress_ratio") or g.get("grid_stress_ratio")],
             ["grid below best family", g.get("below_best")]] if g else [])
    head = table([["outcome", d.get("outcome")], ["space searched", opt.get("space")],
                  ["unique (in that space)", opt.get("unique")], ["margin (e to the next class)", opt.get("margin")],
                  ["undecided (failed in the solver)", opt.get("undecided")]] + grid
                 + [[f"families {k}", v] for k, v in counts.items()], ["quantity", "value"])
    note = f"\nnote: {opt['note']}" if opt.get("note") else ""
    failed = [f["family"] for f in d.get("failures", [])]
    if failed:  # the names here; each one's reason and IPOPT statuses are in the JSON's "failures"
        more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
        note += f"\nfailed in the solver: {', '.join(failed[:5])}{more} (reasons: the JSON's \"failures\")"
    return head + "\n" + table(rows, ["rank", "class", "e", "s", "layout"]) + note


def catalogue(d: dict) -> str:
    rows = [[o["aspect"], o["mu"], o["wall_friction"], ", ".join(o["optimum"].get("labels", [])[:1])[:50] or "-",
             o["optimum"].get("unique"), o["optimum"].get("margin"), o["optimum"].get("undecided")]
            for o in d.get("optima", [])]
    out = table(rows, ["aspect", "mu", "mu_w", "best layout", "unique", "margin", "undecided"])
    spaces = sorted({str(o["optimum"].get("space")) for o in d.get("optima", []) if o["optimum"].get("space")})
    if spaces:
        out += f"\nnote: unique and margin are within the space searched ({', '.join(spaces)})"
    if any(o["optimum"].get("undecided") for o in d.get("optima", [])):
        out += ("\nnote: unique and margin compare the decided families only; where undecided > 0, one of the "
                "families that failed in the solver may reach the optimum's e or a lower one (catalogue.json lists "
                "them with their reasons)")
    return out


def fit(d: dict) -> str:
    rows = [[k, v["value"], v["stderr"]] for k, v in d["params"].items()]
    out = table(rows, ["param", "value", "stderr"]) + "\n"
    out += _pairs(d, ["model", "n_points", "dof", "residual_kind", "residual", "chi2", "reduced_chi2", "p_value"])
    for w in d.get("warnings", []):
        out += f"warning: {w}\n"
    return out


def detect(d: dict) -> str:
    return _pairs(d, ["outcome", "angle_deg", "angle_err_deg", "width", "n_points"])


#: The commands with ``--summary``.
SUMMARIES = {"evaluate": evaluate, "rank": rank, "catalogue": catalogue, "fit": fit, "detect": detect}


def add_summary_arg(p) -> None:
    p.add_argument("--summary", action="store_true", help="print a short aligned table instead of the JSON")
