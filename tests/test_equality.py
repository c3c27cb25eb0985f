"""Result objects that hold arrays compare by identity: ``==`` and ``hash()`` never raise (a frozen
dataclass comparing numpy arrays field by field raises "truth value of an array is ambiguous")."""

from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.families import path_family
from sbopt.nlp import FamilySolver
from sbopt.scene import Scene


def test_evaluations_and_optimization_results_compare_by_identity():
    sc = Scene.from_aspect(0.6, mu=0.2176)
    cfg = Configuration.from_bands(sc.box, [[(0, 0), (1, 0.6)]])
    a, b = evaluate(sc, cfg), evaluate(sc, cfg)
    assert a == a and a != b and len({a, b}) == 2
    r = FamilySolver(path_family(("top",), "BL", "BR")).solve(sc)
    assert r == r and hash(r) == hash(r) and r != a
