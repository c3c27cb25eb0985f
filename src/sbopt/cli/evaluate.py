"""``sbopt evaluate FILE.json``: the evaluator on one band layout."""

from __future__ import annotations

from sbopt.cli.validate import add_figure_args, check_bands, output_dir, read_json, write_figure
from sbopt.errors import InputError
from sbopt.resources import check_memory

__all__ = ["add_parser", "run", "load_layout", "guard_layout", "guard_configuration", "kinematics_memory"]


def add_parser(sub):
    e = sub.add_parser("evaluate", help="evaluate a band layout (JSON file with 'scene' and 'bands')")
    e.add_argument("file", help="JSON {\"scene\": {...}, \"bands\": [[[x, y], ...], ...]}; a vertex may also be "
                               "{\"wall\": W, \"at\": c}, {\"at\": [x, y]} or {\"on\": [band, segment], \"at\": t}")
    add_figure_args(e, "the layout's figure (configuration.FORMAT)")
    e.set_defaults(func=run)
    return e


def load_layout(path: str):
    """Read ``{"scene": {...}, "bands": [...]}`` into ``(Scene, bands)``, every field validated (the
    vertex forms of :mod:`sbopt.families.custom` by their keys; their values when they are placed)."""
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
    return scene, check_bands(data["bands"], "bands")


def kinematics_memory(rows: int, cols: int) -> float:
    """Bytes of the dense kinematics: ``A`` (rows x cols), the SVD's ``U`` (rows x rows) and
    ``Vt`` (cols x cols), and about as much again in LAPACK's work space and the statics."""
    return 2.0 * 8.0 * (rows * rows + rows * cols + cols * cols)


def guard_layout(bands, what: str) -> None:
    """Refuse before the arrangement when the input segments alone exceed the memory limit.

    Each input segment gives at least one band segment (one row of the kinematics) and
    closes at most one domain, so ``S`` segments need at least the SVD of an ``S x S`` block.
    """
    S = sum(len(b) - 1 for b in bands)
    check_memory(kinematics_memory(S, 0) / 2.0, f"{what}: {S} band segments", "evaluate fewer bands at once")


def guard_configuration(config, what: str) -> None:
    """Refuse before the evaluator when the noded layout's kinematics exceed the memory limit."""
    topo = config.topology
    rows, cols = len(topo.contacts) + len(topo.segments), 2 * topo.n_domains
    check_memory(kinematics_memory(rows, cols), f"{what}: {len(topo.segments)} segments, {topo.n_domains} domains",
                 "evaluate fewer bands at once")


def run(args) -> dict:
    from sbopt.configuration import Configuration
    from sbopt.evaluate import evaluate
    from sbopt.families.custom import place_vertices

    scene, layout = load_layout(args.file)
    if args.out:
        output_dir(args.out)
    guard_layout(layout, "evaluate")
    bands = place_vertices(layout, scene.box)  # wall, interior and junction vertices at their places
    config = Configuration.from_bands(scene.box, bands)
    guard_configuration(config, "evaluate")
    ev = evaluate(scene, config)
    outcome = "ok" if ev.realizable else ("not realizable" if ev.admissible else "not admissible")
    out = {"outcome": outcome, "scene": scene.to_dict()}
    out.update(ev.to_dict(config))
    out["bands"] = [[list(p) for p in band] for band in bands]
    if args.out:
        from sbopt.plot import plot_configuration

        out["figures"] = [write_figure(plot_configuration(config, scene, evaluation=ev), args, "configuration")]
    return out
