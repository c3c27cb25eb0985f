"""``sbopt evaluate FILE.json``: the evaluator on one band layout."""

from __future__ import annotations

from sbopt.cli.validate import check_bands, read_json
from sbopt.errors import InputError

__all__ = ["add_parser", "run", "load_layout"]


def add_parser(sub):
    e = sub.add_parser("evaluate", help="evaluate a band layout (JSON file with 'scene' and 'bands')")
    e.add_argument("file", help="JSON {\"scene\": {...}, \"bands\": [[[x, y], ...], ...]}")
    e.set_defaults(func=run)
    return e


def load_layout(path: str, wall_vertices: bool = False):
    """Read ``{"scene": {...}, "bands": [...]}`` into ``(Scene, bands)``, every field validated."""
    from sbopt.scene import Scene

    data = read_json(path)
    if not isinstance(data, dict):
        raise InputError(f"FILE {path}: expected an object with 'scene' and 'bands'")
    for key in ("scene", "bands"):
        if key not in data:
            raise InputError(f"FILE {path}: missing field '{key}'")
    extra = sorted(set(data) - {"scene", "bands", "description"})
    if extra:
        raise InputError(f"FILE {path}: unknown field(s) {extra}; a layout has 'scene', 'bands' "
                         "and optionally 'description'")
    if not isinstance(data["scene"], dict):
        raise InputError(f"FILE {path}: 'scene' must be an object")
    scene = Scene.from_dict(data["scene"])
    return scene, check_bands(data["bands"], "bands", wall_vertices=wall_vertices)


def run(args) -> dict:
    from sbopt.configuration import Configuration
    from sbopt.evaluate import evaluate

    scene, bands = load_layout(args.file)
    config = Configuration.from_bands(scene.box, bands)
    ev = evaluate(scene, config)
    out = {"scene": scene.to_dict()}
    out.update(ev.to_dict(config))
    return out
