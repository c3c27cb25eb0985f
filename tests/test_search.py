"""The search (sbopt.search): exact screens confirmed by brute force, every family accounted for,
the same answer for any number of workers and with the screens off, the class of reflecting paths.

Independent sources: a brute-force scan of each screened family's parameters (the geometry of every
segment, and the evaluator), the ranking with the screens off (every family through the NLP), the
paper's closed forms (theory), and a recount of the generator.
"""

import itertools
import math

import numpy as np
import pytest
from derivations import strip_times

from sbopt import theory
from sbopt.arrangement import ConfigurationError
from sbopt.cli import main
from sbopt.evaluate import evaluate
from sbopt.families import path_family, reflecting_paths
from sbopt.ranking import Ranking, rank
from sbopt.scene import Scene
from sbopt.search.generate import PATH_COUNTS, generate_families
from sbopt.search import run
from sbopt.search.run import VERDICTS

SCREEN_SCENES = [Scene.from_aspect(0.3, mu=0.2176), Scene.from_aspect(0.6, mu=0.2176),
                 Scene.from_aspect(0.4, mu=0.5, wall_friction=0.2), Scene.from_aspect(1.5, mu=0.226, wall_friction=0.12)]


def _grid(fam, n):
    """Points of a grid over the family's bounds that meet its constraints."""
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(fam.lower, fam.upper)]
    for th in itertools.product(*axes):
        if all(lo <= float(g) <= hi for g, lo, hi in fam.constraints(list(th))):
            yield np.array(th)




@pytest.mark.parametrize("scene", [pytest.param(s, marks=pytest.mark.slow) if s.wall_friction == 0.2 else s
                                   for s in SCREEN_SCENES], ids=lambda s: f"tan{s.box.aspect}-mu{s.mu}-w{s.wall_friction}")
def test_every_screen_verdict_is_confirmed_by_brute_force(scene):
    """BRUTE FORCE: for every family the screens call not realizable, no point of a grid over its
    parameters has every segment steeper than phi (measured on the built layout, not by the LP), and
    where the evaluator finds the layout realizable its mechanism leaves a segment without slip (a
    smaller layout, outside the family). For every not-admissible verdict, no grid point with the
    reference topology is admissible (evaluator)."""
    fams = {f.name: f for f in generate_families(3, 2)}
    r = rank(scene, max_cells=3, max_reflections=2, progress=False, retries=0)
    phi = math.atan(scene.mu)
    checked = 0
    for o in r.outcomes:
        if o["verdict"] not in ("not_realizable", "not_admissible"):
            continue
        fam = fams[o["family"]]
        ref = fam.configuration(fam.theta0, scene.box)
        for th in _grid(fam, 7 if fam.n_params <= 1 else (5 if fam.n_params == 2 else 3)):
            try:
                cfg = fam.configuration(th, scene.box)
            except ConfigurationError:
                continue
            ev = evaluate(scene, cfg)
            if o["verdict"] == "not_realizable":
                assert not all(a > phi for a in cfg.angles), (fam.name, th)
                if ev.realizable:
                    assert np.any(np.abs(ev.segment_slip) <= 1e-8 * scene.box.size), (fam.name, th)
            elif cfg.is_isomorphic(ref):
                assert not ev.admissible, (fam.name, th)
            checked += 1
    assert checked > 0 or scene.box.aspect >= 1.0


def test_outcomes_account_for_every_family_and_workers_do_not_change_the_answer():
    """Every family has one outcome with its reason; two processes give the same JSON as one
    (SECOND METHOD: the serial run), timings aside."""
    sc = Scene.from_aspect(0.6, mu=0.2176)
    r1 = rank(sc, max_cells=3, max_reflections=2, progress=False, workers=1)
    r2 = rank(sc, max_cells=3, max_reflections=2, progress=False, workers=2)
    assert strip_times(r1.to_dict()) == strip_times(r2.to_dict())
    counts = r1.outcome_counts()
    assert set(counts) == set(VERDICTS) and sum(counts.values()) == len(generate_families(3, 2))
    d = r1.to_dict()
    assert d["outcomes"] == counts
    assert len(d["failures"]) == counts["solver_failed"]
    assert len(d["screened"]) == counts["not_admissible"] + counts["not_realizable"]
    for f in d["failures"] + d["screened"]:
        assert f["reason"]
    assert counts["optimal"] == len(r1.configurations)
    # what "unique" rests on (an identity of the report, no grid candidate here): the undecided families
    # are counted in the optimum and, when there are any, its note says that "unique" and "margin"
    # compare the decided families only; a ranking read back keeps the count
    assert r1.classes and d["optimum"]["undecided"] == counts["solver_failed"] == len(d["failures"])
    assert ("compare the decided families only" in d["optimum"].get("note", "")) == (counts["solver_failed"] > 0)
    old = dict(d, optimum={k: v for k, v in d["optimum"].items() if k != "undecided"})  # a file from before
    assert Ranking.from_dict(old).optimum["undecided"] == counts["solver_failed"]


def test_the_pool_gets_paths_first_then_the_longest_families():
    """The order a process pool gets the families in (``run._hand_out_key``; DERIVATION, its docstring): every
    reflecting path before any mirror pair (a pair starts at its base path's optimum), and within each group
    the estimated work never rises; a lattice multiple (one evaluation with frictionless walls) comes after
    the coprime lattices of as many parameters. The answer does not depend on the order (the test above)."""
    sc = Scene.from_aspect(0.6, mu=0.2176)
    fams = generate_families(4, 3)
    order = sorted(fams, key=lambda f: run._hand_out_key(f, sc))
    kinds = [f.kind for f in order]
    n_paths = kinds.count("path")
    assert set(kinds[:n_paths]) == {"path"} and "path" not in kinds[n_paths:]
    for group in (order[:n_paths], order[n_paths:]):
        work = [-run._hand_out_key(f, sc)[1] for f in group]
        assert work == sorted(work, reverse=True)
    lat = {f.name: f for f in fams if f.kind == "lattice"}
    assert lat["lattice 2x2"].n_params == lat["lattice 2x1"].n_params + 1  # the multiple has more parameters
    assert -run._hand_out_key(lat["lattice 2x2"], sc)[1] < -run._hand_out_key(lat["lattice 2x1"], sc)[1]
    frictional = Scene.from_aspect(0.6, mu=0.2176, wall_friction=0.1)  # there a multiple is a full NLP
    assert -run._hand_out_key(lat["lattice 2x2"], frictional)[1] > -run._hand_out_key(lat["lattice 2x1"], frictional)[1]


REFERENCE = [
    # (tan(beta), mu, mu_w, families that must be in the best class, the independent value of s)
    (math.tan(theory.alpha_mc(0.2176)) / 2, 0.2176, 0.0, {"lattice 2x1", "lattice 4x2", "path BL-T-BR"},
     float(theory.stress_ratio_min(0.2176))),
    (math.tan(theory.alpha_mc(0.2176)) / 1.5, 0.2176, 0.0, {"lattice 3x2"}, float(theory.stress_ratio_min(0.2176))),
    (1.0, 0.226, 0.12, {"X"}, float(theory.x_stress_ratio(1.0, 0.226))),
    pytest.param(1.25, 0.226, 0.12, {"X"}, float(theory.x_stress_ratio(1.25, 0.226)), marks=pytest.mark.slow),
    pytest.param(1.6, 0.226, 0.12, {"X"}, float(theory.x_stress_ratio(1.6, 0.226)), marks=pytest.mark.slow),
]


@pytest.mark.parametrize("aspect,mu,mu_w,members,s_ref", REFERENCE)
def test_optimum_classes_against_closed_forms_and_without_the_screens(aspect, mu, mu_w, members, s_ref):
    """CLOSED FORMS: s_min(mu) at the exact frictionless ratios (the lattice whose angle is alpha_MC),
    the paper's X curve s(beta) with frictional walls (the X is the unique optimum there).
    SECOND METHOD: the same ranking with the screens off, every family through the NLP: the same
    best class and s."""
    sc = Scene.from_aspect(aspect, mu=mu, wall_friction=mu_w)
    cells = 4 if mu_w == 0 else 3  # the multiples 4x2 of 2x1 (frictionless); frictional: the X
    r = rank(sc, max_cells=cells, max_reflections=2, progress=False, workers=2)
    best = {r.configurations[i].family for i in r.classes[0].members}
    assert members <= best
    assert r.classes[0].stress_ratio == pytest.approx(s_ref, rel=1e-8)
    if mu_w > 0:
        assert r.optimum["unique"] and best == {"X"} and r.optimum["margin"] > 1e-4
    full = rank(sc, max_cells=cells, max_reflections=2, progress=False, workers=2, screen=False)
    assert {full.configurations[i].family for i in full.classes[0].members} == best
    assert full.classes[0].stress_ratio == pytest.approx(r.classes[0].stress_ratio, rel=1e-10)


@pytest.mark.parametrize("k", [0, 1, -1])
def test_a_mirror_pair_started_at_a_degenerate_base_optimum_reaches_it_at_and_beside_the_exact_ratio(k):
    """tan(alpha_MC) / tan(beta) = 3/2: path BL-T-R-B-TL reaches e_MC, and its mirror pair starts at that
    optimum, where the pair's bands meet (a degenerate point: rows dropped as dependent there are
    independent elsewhere). CLOSED FORM: both reach e_d(alpha_MC) = s_min(mu) - 1 (the paper's lower bound
    of every layout with frictionless walls, reached), at the exact ratio and 1e-12 beside it (an
    invariance: the degenerate class does not depend on round-off; before REROW_AT_END the pair was
    reported at another local optimum at the exact ratio only)."""
    from sbopt.search.generate import generate_families
    from sbopt.search.run import clear_solvers, decide

    mu = 0.2176
    sc = Scene.from_aspect(math.tan(theory.alpha_mc(mu)) / 1.5 * (1 + k * 1e-12), mu=mu)
    fams = {f.name: f for f in generate_families(4, 3)}
    clear_solvers()
    e_mc = float(theory.stress_ratio_min(mu)) - 1.0
    for name in ("path BL-T-R-B-TL", "path BL-T-R-B-TL + mirror"):
        oc = decide(fams[name], sc)
        assert oc.verdict == "solved" and oc.result.realized, (name, oc.reason)
        assert oc.result.dissipation == pytest.approx(e_mc, abs=1e-9), name


def test_a_family_lost_to_the_solver_from_a_realizable_start_is_reported_realizable_and_below_the_optimum(
        monkeypatch):
    """A failed family whose start the evaluator finds realizable is realizable at that e: lost to the
    solver, not unrealizable. Lattice 2x1 at tan(beta) = 0.6 is made to fail (IPOPT capped at 0 iterations)
    from its default start, the uniform cells. CLOSED FORM: there e = e_d(atan(2 tan(beta))) (the paper's
    lattice), below the diagonal's e_d(beta), the one decided family; so the ranking reports the lattice
    as undecided, realizable at that e, and below its optimum."""
    from sbopt.families import diagonal, lattice
    from sbopt.nlp import FamilySolver
    from sbopt.search import run as search_run

    mu, t = 0.2176, 0.6
    sc = Scene.from_aspect(t, mu=mu)
    lat = lattice(2, 1)
    # the search's own solver settings (search.run._solver), IPOPT capped at 0 iterations
    forced = FamilySolver(lat, options={"ipopt.max_iter": 0}, check_failed=False, rounds=search_run.SEARCH_ROUNDS)
    real = search_run._solver
    monkeypatch.setattr(search_run, "_solver", lambda fam: forced if fam.name == lat.name else real(fam))
    search_run.clear_solvers()
    try:
        r = rank(sc, families=[lat, diagonal()], workers=1, progress=False, retries=0)
    finally:
        search_run.clear_solvers()
    d = r.to_dict()
    e_lat = float(theory.diagonal_dissipation(theory.lattice_angle(2, 1, t), mu))
    e_diag = float(theory.diagonal_dissipation(math.atan(t), mu))
    assert e_lat < e_diag
    (fail,) = d["failures"]
    assert fail["family"] == lat.name and fail["realizable_e"] == pytest.approx(e_lat, rel=1e-12)
    assert "its start was realizable" in fail["reason"]
    assert fail["realizable_params"] == pytest.approx(list(lat.theta0))  # the uniform cells, its start
    ev = evaluate(sc, lat.configuration(np.asarray(fail["realizable_params"]), sc.box))
    assert ev.realizable and ev.dissipation == pytest.approx(e_lat, rel=1e-12)
    assert r.classes[0].dissipation == pytest.approx(e_diag, rel=1e-9)
    assert d["optimum"]["undecided_realizable"] == 1 and d["optimum"]["undecided_below"] == [lat.name]
    assert "the optimum is not the least e" in d["optimum"]["note"]
    back = Ranking.from_dict(d).to_dict()
    assert back["failures"] == d["failures"]


def test_a_ranking_does_not_depend_on_what_the_process_ranked_before():
    """Invariance: a frictional 3x3 / 2 ranking at tan(beta) = 1.0 is the same after a ranking at 0.8 in the
    same process as in a fresh one (SECOND METHOD: the same ranking after clear_solvers, as a new process).
    Before solve_families started fresh, the reused NLPs kept rows chosen at 0.8's starts and one family
    fewer was decided; a catalogue on a process pool changed with the order its workers took the scenes."""
    from sbopt.search.run import clear_solvers

    def ranked(aspect):
        sc = Scene.from_aspect(aspect, mu=0.226, wall_friction=0.12)
        return strip_times(rank(sc, max_cells=3, max_reflections=2, progress=False, workers=1).to_dict())

    clear_solvers()
    fresh = ranked(1.0)
    ranked(0.8)
    assert ranked(1.0) == fresh


def test_irrational_ratio_best_is_the_closed_form_lattice_minimum_or_below():
    """tan(alpha_MC)/tan(beta) = sqrt(2): no lattice reaches alpha_MC. CLOSED FORM: the best lattice
    with q, r <= 4 is min over q/r of e_d(atan(q/r tan(beta))); the optimum is that or below it, and
    never below the paper's s_min (the lower bound of every layout with frictionless walls)."""
    mu = 0.2176
    t = math.tan(theory.alpha_mc(mu)) / math.sqrt(2)
    sc = Scene.from_aspect(t, mu=mu)
    r = rank(sc, max_cells=4, max_reflections=2, progress=False, workers=2)
    lat = min(theory.diagonal_dissipation(math.atan(q / k * t), mu)
              for q in range(1, 5) for k in range(1, 5) if math.atan(q / k * t) > math.atan(mu))
    lattices = [c for c in r.configurations if c.family.startswith("lattice")]
    assert lattices[0].dissipation == pytest.approx(lat, rel=1e-8)
    assert r.classes[0].dissipation <= lat * (1 + 1e-9)
    assert r.classes[0].stress_ratio >= float(theory.stress_ratio_min(mu)) * (1 - 1e-9)


def test_folded_wall_sequences_are_not_realizable_brute_force():
    """The class: every vertex reflects the band (families.paths.reflection_directions). BRUTE FORCE
    for the sequences left out (folding back at a wall), up to two reflections, in frictionless and
    frictional scenes: the evaluator finds no grid point where the layout is realizable with every
    segment sliding. (This is the evidence that leaving them out loses no layout there.)"""
    walls4 = ("bottom", "right", "top", "left")
    folded = []
    for k in (1, 2):
        for start, end in itertools.product(("BL", "BR", "TL", "TR"), repeat=2):
            for ws in itertools.product(walls4, repeat=k):
                try:
                    path_family(ws, start, end)
                except ValueError as exc:
                    if "folds back" in str(exc):
                        folded.append(path_family(ws, start, end, folded=True))
    assert len(folded) > 20
    n_eval = 0
    for sc in (Scene.from_aspect(0.6, mu=0.2176), Scene.from_aspect(1.3, mu=0.226, wall_friction=0.12)):
        for fam in folded:
            for th in _grid(fam, 7):
                try:
                    ev = evaluate(sc, fam.configuration(th, sc.box))
                except ConfigurationError:
                    continue
                n_eval += 1
                if ev.realizable:
                    assert np.any(np.abs(ev.segment_slip) <= 1e-8 * sc.box.size), (fam.name, th)
    assert n_eval > 500


def test_path_counts_table_is_a_recount():
    """RECOUNT: the table the size estimate uses is what the generator makes."""
    for k in range(0, 6):
        paths = list(reflecting_paths(k))
        assert PATH_COUNTS[k] == (len(paths), sum(1 for p in paths if dict(p.meta)["start"] is not None and p.n_params))


@pytest.mark.parametrize("argv,needle", [
    (["--workers", "0"], "--workers"), (["--workers", "-2"], "--workers"),
    (["--max-cells", "17"], "--max-cells"), (["--max-reflections", "8"], "--max-reflections"),
    (["--retries", "-1"], "--retries"),
])
def test_rank_bad_limits_exit_2_with_one_line(argv, needle, capsys):
    try:
        code = main(["rank", "--aspect", "0.6", "--mu", "0.2176"] + argv)
    except SystemExit as exc:  # argparse's own exit for bad input
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and needle in err


def test_rank_that_cannot_fit_in_memory_is_refused_before_any_work(capsys):
    """The estimate (search.generate.estimate_memory, lines through the measured peak RSS) against the
    limit: 16 x 16 lattices on two processes need about 1.8 GiB (derivation: min(16 * 256 - 80,
    400 + 2 * 256) MB * 2 = 912 MB * 2), refused under a 1 GiB limit at once, with one line naming the
    limit; 4 x 4 needs 176 MB a process (the first line: 16 * 16 - 80)."""
    import time

    from sbopt.search.generate import estimate_memory

    assert estimate_memory(16, 2) == (400 + 2 * 256) * 2**20 * 2
    assert estimate_memory(4, 1) == (16 * 16 - 80) * 2**20
    t0 = time.perf_counter()
    code = main(["rank", "--aspect", "0.6", "--mu", "0.2176", "--max-cells", "16", "--workers", "2",
                 "--max-memory", "1G"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--max-memory" in err and "--max-cells" in err and time.perf_counter() - t0 < 5


def test_a_dropped_solver_is_freed_without_a_garbage_collection(monkeypatch):
    """The memory budget drops kept solvers and runs no ``gc.collect`` (it cost 73 ms a time): that is
    sound only if nothing keeps a dropped solver alive in a reference cycle. The SECOND METHOD is
    Python's own bookkeeping: with the cyclic collector off, a weak reference to every dropped solver
    and to each of its compiled NLPs is dead as soon as the solver leaves the process's store."""
    import gc
    import weakref

    import sbopt.search.run as run
    from sbopt.search.generate import generate_families

    sc = Scene.from_aspect(0.6, mu=0.2176)
    fams = [f for f in generate_families(2, 1) if f.kind in ("lattice", "mirrored", "x")]
    run.clear_solvers()
    monkeypatch.setattr(run, "SOLVER_MEMORY", -2**62)  # always over: every family drops the one before
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        refs = []
        for fam in fams:
            run._decide(fam, sc, 0, 0)
            solver = run.solvers().get(fam.name)  # none when a screen or one evaluation decided it
            if solver is None:
                continue
            refs.append((fam.name, weakref.ref(solver), [weakref.ref(n) for n in solver._nlps.values()]))
            del solver
        run.clear_solvers()
        alive = [(name, s() is not None, sum(n() is not None for n in nlps)) for name, s, nlps in refs]
    finally:
        if was_enabled:
            gc.enable()
    assert len(refs) >= 3 and all(nlps for _, _, nlps in refs)  # solvers that compiled NLPs were dropped
    assert all(not s and n == 0 for _, s, n in alive), alive


def test_the_solver_memory_budget_drops_solvers_and_changes_no_result(monkeypatch):
    """With a budget that is always exceeded (negative: resident memory may even shrink in a long test
    session) every process keeps only the solver in use (the others are dropped and rebuilt from the
    on-disk cache when needed): the ranking is the same, number for number (the SECOND METHOD: the same
    ranking with every solver kept, under a budget never reached)."""
    import sbopt.search.run as run

    sc = Scene.from_aspect(0.6, mu=0.2176)
    run.clear_solvers()
    monkeypatch.setattr(run, "SOLVER_MEMORY", 2**62)
    kept = rank(sc, max_cells=2, max_reflections=1, progress=False, workers=1)
    assert len(run.solvers()) > 1
    run.clear_solvers()
    monkeypatch.setattr(run, "SOLVER_MEMORY", -2**62)
    lean = rank(sc, max_cells=2, max_reflections=1, progress=False, workers=1)
    assert len(run.solvers()) == 1
    assert strip_times(lean.to_dict()) == strip_times(kept.to_dict())
    run.clear_solvers()


@pytest.mark.parametrize("workers", [1, 2])
def test_the_search_runs_with_single_threaded_blas_and_restores_the_users_threads(monkeypatch, workers):
    """Inside the search (in this process or a worker) every BLAS library numpy and scipy load runs on one
    thread, read back with threadpoolctl's own inspection (a second method: the libraries' reported thread
    counts); afterwards the user's setting (2 threads where the library allows it) is back."""
    import scipy.linalg  # noqa: F401 - scipy's BLAS loaded, as in a search
    from threadpoolctl import threadpool_limits

    from sbopt.search import run

    def spy(family, scene, retries, seed, screen=True):
        return run.Outcome(family.name, "not_admissible", f"blas threads {sorted(set(_blas_by_library().values()))}")

    monkeypatch.setattr(run, "_decide", spy)
    fams = [path_family(("top",), "BL", "BR"), path_family(("right",), "BL", "TL")]
    with threadpool_limits(limits=2, user_api="blas"):   # the user's own setting
        user = _blas_by_library()   # what it gives (a library loaded with one thread keeps one)
        outs = run.solve_families(Scene.from_aspect(0.6, mu=0.2176), fams, workers=workers, progress=False)
        assert _blas_by_library() == user
    assert [o.reason for o in outs] == ["blas threads [1]"] * 2


def _blas_by_library(info=None) -> dict:
    """Each BLAS library's thread count, from threadpoolctl's ``threadpool_info`` (this process's, or ``info``)."""
    from threadpoolctl import threadpool_info

    return {i["filepath"]: i["num_threads"] for i in (threadpool_info() if info is None else info)
            if i["user_api"] == "blas"}


def test_a_search_worker_started_afresh_limits_its_own_blas():
    """A worker process that does not inherit the parent's limit (the spawn start method) sets it itself:
    the search pool's initializer (``limit_blas_for_process``), read back in the worker with threadpoolctl."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from threadpoolctl import threadpool_info

    from sbopt.resources import limit_blas_for_process

    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"), initializer=limit_blas_for_process) as pool:
        assert sorted(set(_blas_by_library(pool.submit(threadpool_info).result()).values())) == [1]


def test_overlapping_limits_in_threads_restore_the_users_setting():
    """Two threads whose limits overlap (A enters, B enters, A leaves, B leaves) leave the process with the
    setting from before, not with the one B saw when it entered."""
    import threading

    from threadpoolctl import threadpool_limits

    from sbopt.resources import single_threaded_blas

    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()

    def a():
        with single_threaded_blas():
            a_in.set()
            b_in.wait(5)
        a_out.set()

    def b():
        a_in.wait(5)
        with single_threaded_blas():
            b_in.set()
            a_out.wait(5)

    with threadpool_limits(limits=2, user_api="blas"):
        user = _blas_by_library()
        ts = [threading.Thread(target=a), threading.Thread(target=b)]
        for t in ts:
            t.start()
        for t in ts:
            t.join(10)
        assert _blas_by_library() == user


def test_a_mirror_pair_whose_first_face_fails_is_decided_from_its_face_of_least_violation():
    """``path BL-R-T-BL + mirror`` at tan(beta) = 0.6, mu = 0.2176: its default start is not realizable and
    has 3 faces; from the first one enumerated the NLP failed from every start (sessions 8-12), from the
    face of least violation (``nlp.method.START_FACES``) it reaches an optimum. Independent source: the
    evaluator at the optimum's parameters (realizable, the same e)."""
    from sbopt.families import mirrored
    from sbopt.search.run import decide

    sc = Scene.from_aspect(0.6, mu=0.2176)
    fam = mirrored(path_family(("right", "top"), "BL", "BL"))
    oc = decide(fam, sc)
    assert oc.verdict == "solved", oc.reason
    check = evaluate(sc, fam.configuration(oc.result.theta, sc.box))
    assert check.realizable
    assert oc.result.dissipation == pytest.approx(check.dissipation, rel=1e-8)


def test_a_mirror_pair_is_started_at_its_base_patterns_optimum(monkeypatch):
    """At tan(beta) = 2 (mu = 0.2176) the default start and the two random retries of
    `path BL-R-T-L-BR + mirror` all fail; started first at its base pattern's optimum (the pair has the
    base's parameters) it is decided there. Checked by the EVALUATOR at the optimum (realizable), the
    ENERGY IDENTITY s_walls = 1 + e, and the paper's lower bound s >= s_min(mu) (CLOSED FORM)."""
    import sbopt.search.run as run

    sc = Scene.from_aspect(2.0, mu=0.2176)
    fam = {f.name: f for f in generate_families(4, 3)}["path BL-R-T-L-BR + mirror"]
    monkeypatch.setattr(run, "BASE_START", False)
    run.clear_solvers()
    assert run._decide(fam, sc, 2, 0).verdict == "solver_failed"
    monkeypatch.setattr(run, "BASE_START", True)
    run.clear_solvers()
    oc = run._decide(fam, sc, 2, 0)
    assert oc.verdict == "solved" and oc.attempts == 1
    res = oc.result
    assert res.check.realizable
    assert res.check.dissipation == pytest.approx(res.dissipation, rel=1e-7)
    assert res.stress_ratio_walls == pytest.approx(1.0 + res.dissipation, rel=1e-7)
    assert res.stress_ratio >= float(theory.stress_ratio_min(0.2176)) - 1e-9
    # the start it came from lies inside the bounds by the inset, whatever the base's optimum
    start = run._base_optimum(fam, sc, 2, 0, True)
    assert np.all(start >= np.asarray(fam.lower) + run.BASE_START_INSET - 1e-15)
    assert np.all(start <= np.asarray(fam.upper) - run.BASE_START_INSET + 1e-15)


def test_no_base_start_where_the_base_optimum_is_its_own_mirror_image():
    """The Lambda `path BL-T-BR` has its apex at t = 1/2 at its optimum (the box's mirror symmetry: the
    family's e is even about t = 1/2, a DERIVATION, and the optimum is unique), so with its mirror image it
    makes no layout there: the pair gets no start at its base's optimum, and its starts are the default
    one and the seeded retries."""
    import sbopt.search.run as run
    from sbopt.families import mirrored

    sc = Scene.from_aspect(0.6, mu=0.2176)
    lam = path_family(("top",), "BL", "BR")
    base = run.decide(lam, sc, 2, 0)
    assert base.verdict == "solved" and base.result.theta[0] == pytest.approx(0.5, abs=1e-6)
    pair = mirrored(lam)
    assert run._base_optimum(pair, sc, 2, 0, True) is None
    oc = run._decide(pair, sc, 2, 0)
    assert "base pattern" not in oc.reason


def test_random_starts_are_drawn_when_reached_and_are_the_documented_ones(monkeypatch):
    """The search's starts (module docstring of sbopt.search.run): the default start, then ``retries``
    random ones from ``default_rng([seed, crc32(name)])``, drawn in order. A family that fails at every
    start is tried at exactly those (drawn here all first, the written-out rule); a family decided at its
    first start draws none; a mirror pair with a solved base starts at the base's optimum."""
    import zlib

    from sbopt.search import run as search_run

    fam = path_family(("right", "top", "left"), "BL", "BR")
    scene = Scene.from_aspect(0.6, mu=0.2176)
    tried, draws = [], []
    real_retry = type(fam).retry_theta

    def counting_retry(self, rng):
        draws.append(1)
        return real_retry(self, rng)

    def attempts_giving(outcome):  # _attempt's 4-tuple for every start, each start recorded
        return lambda f, s, th0: (tried.append(th0), outcome)[1]

    failing = (None, "failed", "x", None)
    monkeypatch.setattr(type(fam), "retry_theta", counting_retry)
    monkeypatch.setattr(search_run, "_attempt", attempts_giving(failing))
    oc = search_run._decide_once(fam, scene, retries=3, seed=7, screen=False)
    rng = np.random.default_rng([7, zlib.crc32(fam.name.encode())])
    expected = [real_retry(fam, rng) for _ in range(3)]
    assert oc.verdict == "solver_failed" and oc.attempts == 4 and tried[0] is None
    assert all(np.array_equal(a, b) for a, b in zip(tried[1:], expected)) and len(tried) == 4
    tried.clear()
    draws.clear()
    solved = type("Result", (), {"status": "Solve_Succeeded"})()
    monkeypatch.setattr(search_run, "_attempt", attempts_giving((solved, "", "ok", None)))
    monkeypatch.setattr(search_run, "result_keys", lambda res: None)
    oc = search_run._decide_once(fam, scene, retries=3, seed=7, screen=False)
    assert oc.verdict == "solved" and tried == [None] and draws == []
    # a mirror pair whose base pattern is solved (module docstring, BASE_START): the base's optimum first,
    # then the default start, then the retries but the last (the same number of starts), drawn in order
    from sbopt.families import mirrored

    pair = mirrored(fam)
    based = np.full(pair.n_params, 0.4)
    tried.clear()
    monkeypatch.setattr(search_run, "_base_optimum", lambda f, *a: based if f is pair else None)
    monkeypatch.setattr(search_run, "_attempt", attempts_giving(failing))
    oc = search_run._decide_once(pair, scene, retries=3, seed=7, screen=False)
    rng = np.random.default_rng([7, zlib.crc32(pair.name.encode())])
    expected = [real_retry(pair, rng) for _ in range(2)]
    assert oc.verdict == "solver_failed" and oc.attempts == 4 and len(tried) == 4
    assert tried[0] is based and tried[1] is None
    assert all(np.array_equal(a, b) for a, b in zip(tried[2:], expected))
    assert "start 1 (the base pattern's optimum)" in oc.reason
