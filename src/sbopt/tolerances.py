"""The package's tolerances, in one frozen dataclass.

Geometric tolerances are relative to the box (multiply by :attr:`sbopt.scene.Box.size`,
the diagonal, with :meth:`Tolerances.length`); the others are relative to the scale
named beside each field. Functions take a ``tol`` (or ``tolerances``) argument whose
default comes from :data:`DEFAULT`, so a caller can pass other values explicitly.

Numbers that are not tolerances stay where they are used: solver options
(:data:`sbopt.nlp.solver.IPOPT_OPTIONS`), step sizes, regularisation weights, physical
ranges. :data:`TINY` is the one floor that keeps a division by a possibly zero number
finite (the quotient is masked or irrelevant where it acts).

Examples
--------
>>> from sbopt.scene import Box
>>> DEFAULT.length(Box(3.0, 4.0))   # 1e-9 of the diagonal 5
5e-09
>>> Tolerances(geometry=1e-6).geometry
1e-06
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "DEFAULT", "TINY"]


@dataclass(frozen=True)
class Tolerances:
    """Tolerances of the package (dimensionless unless a field says otherwise).

    Attributes
    ----------
    geometry : points closer than this times the box diagonal are one point (noding, snapping,
        a vertex on a wall, segments of a rebuilt layout that coincide, the endpoints compared by
        :func:`sbopt.families.symmetry.verify`).
    area : relative mismatch of the domains' total area and the box's.
    kinematics : residual of the kinematics relative to the velocity scale ``|eps| * diagonal``.
    slip : a slip below this times the largest slip is no slip (a band that does not move).
    angle_deg : angles closer than this (in degrees) are equal (uniform angle grids, mirror lines).
    strict : the margin that turns a strict inequality into a closed bound (``x > a`` as
        ``x >= a + strict * scale``), e.g. the X curve's ``tan(beta) > mu``.
    roundoff : a difference below this times the scale of the quantities compared is round-off
        (the scale is named at each use: the box diagonal for two boxes, ``sigma_xx * diagonal``
        for two mechanisms' compressing-wall forces, a row's norm for a row of a linear map, the
        box area for a sliver polygon, the longer side for an affine check, in the evaluator, the
        mechanisms, the screen and the synthetic fields; ``|a| |b|`` for two collinear edges of a
        polyline and a candidate's length for the capacity floor of the layout LP's pricing; 1 for
        ``cos(alpha)`` at a vertical band in the theory and for the entries of a symmetry reduction's
        affine map).
    slip_sign : the evaluator's zero slip, relative to the velocity scale ``|eps| * diagonal``: a
        band or wall slip at most this is zero (its sign 0) when slip-sign patterns are enumerated
        and the mechanism's signs are read.
    balance : the realizability LP's force balance and ``N >= 0``, relative to the force scale
        ``sigma_xx * diagonal`` (:func:`sbopt.statics.realize`).
    hyperplane : two slip hyperplanes of the free kinematic modes are one when their unit normals
        and offsets (relative to ``max(1, |offset|)``) agree to this (:func:`sbopt.mechanisms.sign_patterns`).
    rank : a pivot of the equality Jacobian's QR below this times ``max(1, largest pivot)`` is a
        dependent row (the NLP's independent equalities, :func:`sbopt.nlp.problem.independent_rows`).
    angle_margin : the NLP's ``sin(alpha) - mu cos(alpha) >= angle_margin`` on sliding segments
        (dimensionless: the margin of ``alpha > phi``); part of the compiled problem's cache key.
    nlp_violation : the largest constraint violation of an NLP solution that counts as feasible.
        Absolute, in the NLP's units (box lengths, velocities at unit strain rate, forces in units
        of ``sigma_xx`` times a length): not rescaled with the box.
    at_bound : a family parameter (a wall fraction, dimensionless) within this of its bound sits
        at the bound (a vertex ran into a corner); the incomplete X's ``alpha2`` within this (in
        radians) of ``beta`` has joined the X.
    merge : segments of an optimum closer than this times the box diagonal have merged (a pattern and
        its mirror image meeting): the layout they became is reported.
    agreement : the NLP's ``e`` and the evaluator's at the same vertices agree when they differ by at
        most this times ``max(1, |e|)`` (otherwise a note; ``optimize`` exits 1 when they differ by
        more than this times ``1 + |e|``).
    resume : the tighter agreement, relative to ``max(1, |e|)``, that lets a sweep keep the
        neighbouring scene's mechanism (the evaluator at the resumed optimum picks the same one).
    e_rtol, e_atol : two dissipations ``e`` are equal within ``e_atol + e_rtol * |e|`` (the ranking's
        classes, a symmetry-breaking check's improvement); ``e`` is dimensionless.
    grid : a position in grid steps (cells of a velocity field, steps of an angle grid, blocks of a
        DEM strain series) within this
        of an integer is that integer; positions are kept this far inside the last cell.
    density : a coarse-grained mass density below this times its maximum is empty (its velocity is
        the momentum over this floor).
    uniform_grid : the spacings of a uniform grid are equal within this relative to the first spacing.
    sliding : a segment whose slip is below this times the mechanism's largest slip does not slide
        (the ranking's mechanism skeleton; the NLP's slips are accurate to about 1e-8 of the
        largest, and the idle lenses of a branched layout that collapsed onto the X slip 1e-10 to
        4e-9 of it).
    min_length : in an NLP that keeps its topology (:attr:`sbopt.families.base.Family.keep_topology`),
        every band segment and wall contact edge ``u -> v`` of the reference layout keeps
        ``(P[v] - P[u]) . t_ref >= min_length * diagonal``: no segment shrinks to zero or flips,
        so crossings stay inside the segments they lie on and the vertices on a wall keep their
        order. Small against any segment of a useful layout, large against the NLP's accuracy.
    fixed_point : a symmetry fixes a family's parameters when their image is within this of them
        (absolute, in the parameters' units: wall fractions; :func:`sbopt.families.symmetry.reduction`).
    kinematic_rank : a singular value of the kinematic matrix at most this times ``max(rows, columns)``
        times the machine epsilon times the largest singular value is zero (numpy's ``matrix_rank`` cut,
        this many times looser; :func:`sbopt.kinematics.solve_kinematics`).
    lp_feasibility : a point an LP backend calls optimal is accepted when it satisfies the rows and
        bounds to this times ``max(1, |bounds|)`` (or the backend's own accuracy if larger;
        :func:`sbopt.lp.solve`).
    lp_cost_slack : the least-norm point of an LP's optimal face may cost this much more than the
        optimum, relative to ``max(1, |optimum|)``: the face thickened so that an interior-point method
        has room inside it (:func:`sbopt.lp.least_norm`).
    lp_active : an inequality is active at an interior-point answer when its slack is at most this times
        ``max(1, |bounds|)``; the active set fixes the polished least-norm point (:func:`sbopt.lp.least_norm`).
    certificate_gap : a Farkas certificate proves an LP infeasible when it rules out every point that
        misses the rows and bounds by at most this (in the LP's units; HiGHS's default feasibility
        tolerance is the same number, on its internally scaled model) (:func:`sbopt.lp.proves_infeasible`).
    pricing : the layout LP's member adding: a candidate is violated when its dual constraint
        ``|dy . t|`` exceeds its capacity ``a + lambda c`` by more than this, relative
        (:func:`sbopt.layout.search.layout_search`).
    fit_rank : a least-squares fit does not determine its parameters when the Jacobian's smallest
        singular value is at most this times its largest (:mod:`sbopt.friction.fitting`).
    angle_edge : the incomplete X's NLP keeps the second band's angle ``alpha2`` this far (in radians)
        inside ``(0, pi/2)``: the strict bounds as closed ones, away from a vertical band.
    model_agreement : the incomplete X's NLP stress ratio and the force balance at its angle agree to
        this, relative to the stress ratio (otherwise a numerical error).
    float_rounding : a difference below this times the magnitude compared (1 for an angle) is the
        rounding of a few float operations: an angle up to ``pi/2 + float_rounding`` is ``pi/2``
        (:mod:`sbopt.theory`); an MSER statistic is a new minimum only when below the best by more
        than this relative (:func:`sbopt.dem.steady.mser_truncation`).
    time : a DEM stage ends when the simulation time is within this (absolute, in the run's time
        units) of the stage's end: the time is a sum of time steps (:mod:`sbopt.dem.driver`).
    """

    geometry: float = 1e-9
    area: float = 1e-9
    kinematics: float = 1e-9
    slip: float = 1e-9
    angle_deg: float = 1e-9
    strict: float = 1e-9
    roundoff: float = 1e-12
    slip_sign: float = 1e-8
    balance: float = 1e-8
    hyperplane: float = 1e-10
    rank: float = 1e-9
    angle_margin: float = 1e-6
    nlp_violation: float = 1e-8
    at_bound: float = 1e-7
    merge: float = 1e-5
    agreement: float = 1e-6
    resume: float = 1e-9
    e_rtol: float = 1e-7
    e_atol: float = 1e-10
    grid: float = 1e-9
    density: float = 1e-9
    uniform_grid: float = 1e-6
    sliding: float = 1e-6
    min_length: float = 1e-4
    fixed_point: float = 1e-9
    kinematic_rank: float = 1e3
    lp_feasibility: float = 1e-9
    lp_cost_slack: float = 1e-11
    lp_active: float = 1e-7
    certificate_gap: float = 1e-7
    pricing: float = 1e-6
    fit_rank: float = 1e-10
    angle_edge: float = 1e-6
    model_agreement: float = 1e-8
    float_rounding: float = 1e-15
    time: float = 1e-9

    def length(self, box) -> float:
        """The geometric tolerance as a length in ``box`` (anything with a ``size``, the diagonal)."""
        return self.geometry * box.size


#: The tolerances used when none are passed.
DEFAULT = Tolerances()

#: Not a tolerance: the floor of a divisor that may be zero (where it acts, the quotient is masked
#: or multiplied by zero), so that no division raises or warns.
TINY = 1e-300
