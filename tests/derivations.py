"""Derivations and helpers shared by several test modules (so that test modules never import each other)."""

from __future__ import annotations

import math

import numpy as np


def diagonal_with_wall_friction(t, mu, mw, sxx=1.0, eps=1.0):
    """Derivation (this test): lower-right triangle of the rising diagonal, velocity (u_x, u_y).

    Forces on it: right wall (-sxx Ly, -mw sxx Ly) [it slides up along the wall];
    bottom wall (-mw Nb, Nb) [it slides right]; band N (sin b - mu cos b, -(cos b + mu sin b)).
    x: -sxx Ly - mw Nb + N (sin b - mu cos b) = 0;  y: -mw sxx Ly + Nb - N (cos b + mu sin b) = 0.
    The upper-left triangle is its half-turn image. Edot = mu N dv + 2 mw (Nb u_x + sxx Ly u_y).
    """
    Lx, Ly = 1.0, t
    b = math.atan(t)
    A = np.array([[math.sin(b) - mu * math.cos(b), -mw], [-(math.cos(b) + mu * math.sin(b)), 1.0]])
    N, Nb = np.linalg.solve(A, [sxx * Ly, mw * sxx * Ly])
    ux, uy = Lx * eps / 2, Ly * eps / 2
    dv = 2 * math.hypot(ux, uy)
    edot = mu * N * dv + 2 * mw * (Nb * ux + sxx * Ly * uy)
    return edot / (eps * sxx * Lx * Ly), Nb / (Lx * sxx)


def strip_times(d):
    """A JSON-like structure without its ``time_s`` entries (timings differ between identical runs)."""
    if isinstance(d, dict):
        return {k: strip_times(v) for k, v in d.items() if k != "time_s"}
    if isinstance(d, list):
        return [strip_times(v) for v in d]
    return d


def cli_run(capsys, *argv):
    """``sbopt ARGV`` in process: its exit code, stdout and stderr (argparse's own exit counts as a code)."""
    from sbopt.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def vf2(a, b, wall_sets: bool = False) -> bool:
    """Whether two layouts are isomorphic, by networkx's VF2 search on their graphs (the second method
    against ``Configuration.is_isomorphic`` and the canonical keys): domains matched by their wall
    initials in contact order (``is_isomorphic``'s labels) or, ``wall_sets``, by the set of walls they touch
    (the keys' labels; the initials b, r, t, l are distinct), domain pairs by the sorted slope signs of
    the segments between them."""
    import networkx as nx

    if wall_sets:
        nm = lambda u, v: set(u["walls"]) == set(v["walls"])  # noqa: E731
    else:
        nm = lambda u, v: u["walls"] == v["walls"]  # noqa: E731
    em = lambda u, v: sorted(e["slope"] for e in u.values()) == sorted(e["slope"] for e in v.values())  # noqa: E731
    return nx.is_isomorphic(a.graph, b.graph, node_match=nm, edge_match=em)
