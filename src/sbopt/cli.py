"""The ``sbopt`` command line: a thin layer over the library, JSON on stdout.

Bad input (a missing file, bad JSON, a missing or invalid field, an invalid layout)
prints one line on stderr naming the problem and exits with code 2, no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence

from sbopt.errors import InputError

__all__ = ["main", "build_parser"]


def _finite(name: str):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return v

    return parse


def _read_json(path: str) -> Any:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such file")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None


def cmd_theory(args) -> dict:
    from sbopt import theory

    if (args.mu is None) == (args.stress_ratio is None):
        raise InputError("theory: give exactly one of --mu or --stress-ratio")
    mu = args.mu if args.mu is not None else theory.mu_from_stress_ratio(args.stress_ratio)
    return {
        "mu": float(mu),
        "phi_deg": math.degrees(theory.phi(mu)),
        "alpha_mc_deg": math.degrees(theory.alpha_mc(mu)),
        "stress_ratio": float(theory.stress_ratio_min(mu)),
    }


def load_layout(path: str):
    """Read ``{"scene": {...}, "bands": [...]}`` into ``(Scene, bands)``."""
    from sbopt.scene import Scene

    data = _read_json(path)
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected an object with 'scene' and 'bands'")
    for key in ("scene", "bands"):
        if key not in data:
            raise InputError(f"{path}: missing field '{key}'")
    return Scene.from_dict(data["scene"]), data["bands"]


def cmd_evaluate(args) -> dict:
    from sbopt.configuration import Configuration
    from sbopt.evaluate import evaluate

    scene, bands = load_layout(args.file)
    config = Configuration.from_bands(scene.box, bands)
    ev = evaluate(scene, config)
    out = {"scene": scene.to_dict()}
    out.update(ev.to_dict(config))
    return out


def cmd_optimize(args) -> dict:
    from sbopt.families.custom import free_vertex_family
    from sbopt.nlp import FamilySolver

    scene, bands = load_layout(args.file)
    fam = free_vertex_family(bands, scene.box)
    res = FamilySolver(fam).solve(scene, multistart=args.multistart, seed=args.seed)
    out = {"scene": scene.to_dict()}
    if res.check is not None and res.configuration is not None:
        out.update(res.check.to_dict(res.configuration))
    out["bands"] = [[list(p) for p in band] for band in fam.bands(res.theta, scene.box)]
    out["solver"] = res.to_dict()
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sbopt", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("theory", help="closed forms: phi, alpha_MC and the optimal stress ratio")
    t.add_argument("--mu", type=_finite("--mu"), help="effective bulk friction (>= 0)")
    t.add_argument("--stress-ratio", type=_finite("--stress-ratio"), help="measured constant stress ratio (>= 1)")
    t.set_defaults(func=cmd_theory)

    e = sub.add_parser("evaluate", help="evaluate a band layout (JSON file with 'scene' and 'bands')")
    e.add_argument("file")
    e.set_defaults(func=cmd_evaluate)

    o = sub.add_parser("optimize", help="minimise the dissipation over the free vertices of a layout (CasADi/IPOPT)")
    o.add_argument("file", help="like 'evaluate'; a vertex may be {\"wall\": ..., \"at\": c, \"free\": true}")
    o.add_argument("--multistart", type=int, default=0, help="extra random starts (default 0)")
    o.add_argument("--seed", type=int, default=0, help="seed of the random starts")
    o.set_defaults(func=cmd_optimize)

    from sbopt.detection.command import add_parser as add_detect

    add_detect(sub)
    from sbopt.fitting_command import add_parser as add_fit

    add_fit(sub)
    return p




def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()

    def fail(message: str) -> None:
        print(f"sbopt: error: {message}", file=sys.stderr)
        raise SystemExit(2)

    parser.error = fail  # one line, exit 2
    for action in parser._subparsers._group_actions:  # type: ignore[union-attr]
        for sp in action.choices.values():
            sp.error = fail
    args = parser.parse_args(argv)
    try:
        result = args.func(args)
    except InputError as exc:
        fail(str(exc))
    except (OSError, ValueError) as exc:
        fail(f"{type(exc).__name__}: {exc}")
    json.dump(result, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
