"""The evaluator: a layout and a scene in; velocities, forces, dissipation and stress ratio out.

Steps: solve the kinematics (admissible? free modes?); enumerate the slip-sign
patterns the free modes allow (:mod:`sbopt.mechanisms`); for each, the
realizability LP (:mod:`sbopt.statics`); keep the realizable mechanism of least
dissipation. The dissipation is computed from the forces and slips,
``Edot = sum mu N |dv| + sum mu_w N |slip|``, and the stress ratio twice: from the
compressing-wall forces (``sigma_yy = (F_bottom + F_top) / (2 Lx)``) and from the
energy balance ``s = 1 + e``; they agree for every realizable mechanism.

Examples
--------
>>> from sbopt.scene import Scene
>>> from sbopt.configuration import Configuration
>>> from sbopt import theory
>>> import math
>>> sc = Scene.from_aspect(1.2, mu=0.3)
>>> cfg = Configuration.from_bands(sc.box, [[(0, 0), (1, 1.2)]])
>>> ev = evaluate(sc, cfg)
>>> ev.realizable, math.isclose(ev.dissipation, theory.diagonal_dissipation(math.atan(1.2), 0.3))
(True, True)
"""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sbopt.configuration import Configuration, centroid
from sbopt.kinematics import kinematic_system, slip_system, solve_kinematics, wall_slip_system
from sbopt.mechanisms import faces, slip_signs
from sbopt.scene import COMPRESSING_WALLS, Scene
from sbopt.statics import SlidingStatics, is_determinate, least_norm_forces, realize, statics_system
from sbopt.statics import least_violation as least_violation_lp
from sbopt.tolerances import DEFAULT, Tolerances

__all__ = ["Evaluation", "evaluate", "slip_signs", "CERTIFICATES", "RAY_WARMUP"]

log = logging.getLogger("sbopt")

#: Farkas certificates of unrealizable slip-sign faces the evaluator keeps and tries on the next faces
#: before it solves their statics LP (most recently useful first; while they pay, RAY_WARMUP).
#: Neighbouring faces differ in a few friction directions, and one obstruction often rules out many of
#: them: measured on an 8x8 / 6 mirror pair's 1649 unrealizable faces, 4 certificates decided 1187
#: without an LP. 0 solves every LP.
CERTIFICATES = 4

#: HiGHS is asked for an infeasible face's certificate, and the kept ones are tried on the next face,
#: while the kept ones have decided at least as many faces as were asked for, or for the first RAY_WARMUP
#: (the verdicts are the same either way: a certificate only spares an LP). A certificate costs a solve and
#: more on a large LP, and pays only where one obstruction rules out many faces: measured, the 9x9
#: lattice's 511 faces (324 segments) asked 423 certificates at 3.3 ms each, 1.4 s of a 3.3 s evaluation,
#: to spare 86 LPs of 0.5 ms; the mirror pair above needed 462 for its 1187. Trying the kept ones costs
#: two dense products with the face's LP matrix (the 12x12 lattice at its uniform cells: 3.9 s of a
#: 12.7 s evaluation when they were tried on every face). Once both stop they do not resume, so a layout
#: whose certificates pay only late is solved LP by LP; what that costs, and the rules tried instead:
#: docs/evaluator.md, "Trying the kept ones (session 13)".
RAY_WARMUP = 8


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class Evaluation:
    """Everything the evaluator found for one layout in one scene.

    ``dissipation`` is the normalised ``e = Edot / (|eps| sigma_xx V)``;
    ``stress_ratio`` comes from the wall forces, ``stress_ratio_energy = 1 + e``.
    Quantities that do not exist (an inadmissible or unrealizable layout) are None.
    """

    admissible: bool
    realizable: bool
    kinematic_residual: float
    kinematic_dof: int
    violation: float | None
    dissipation: float | None
    dissipation_rate: float | None
    stress_ratio: float | None
    stress_ratio_energy: float | None
    sigma_yy: float | None
    velocities: np.ndarray | None
    segment_slip: np.ndarray | None
    segment_force: np.ndarray | None
    contact_slip: np.ndarray | None
    contact_normal_force: np.ndarray | None
    contact_friction: np.ndarray | None
    mechanisms_examined: int
    statically_determinate: bool | None
    notes: tuple[str, ...] = field(default=())
    #: the reported mechanism's slip signs (-1, 0, +1; zero within the evaluator's tolerance) of the
    #: band segments and the wall contacts, and where each unknown force sits: what the NLP driver
    #: starts from, so that it never re-derives them with another tolerance (None: not admissible)
    segment_signs: tuple[int, ...] | None = field(default=None, repr=False)
    contact_signs: tuple[int, ...] | None = field(default=None, repr=False)
    force_layout: object = field(default=None, repr=False, compare=False)

    def __repr__(self) -> str:
        from sbopt.reprs import evaluation_repr

        return evaluation_repr(self)

    def to_dict(self, config: Configuration | None = None) -> dict[str, Any]:
        """JSON-ready summary; with ``config``, per-domain and per-segment details."""
        def num(x):
            return None if x is None else float(x)

        out: dict[str, Any] = {
            "admissible": self.admissible,
            "realizable": self.realizable,
            "dissipation": num(self.dissipation),
            "stress_ratio": num(self.stress_ratio),
            "stress_ratio_energy": num(self.stress_ratio_energy),
            "sigma_yy": num(self.sigma_yy),
            "kinematic_dof": self.kinematic_dof,
            "kinematic_residual": self.kinematic_residual,
            "violation": num(self.violation),
            "mechanisms_examined": self.mechanisms_examined,
            "statically_determinate": self.statically_determinate,
            "notes": list(self.notes),
        }
        if config is not None:
            out["domains"] = [
                {
                    "index": d.index,
                    "area": d.area,
                    "centroid": list(centroid(d.polygon, config.box)),
                    "contacts": dict(d.contacts),
                    "velocity": None if self.velocities is None else self.velocities[d.index].tolist(),
                }
                for d in config.domains
            ]
            out["segments"] = [
                {
                    "index": s.index,
                    "p": list(s.p),
                    "q": list(s.q),
                    "domains": [s.a, s.b],
                    "length": s.length,
                    "angle_deg": float(np.degrees(s.alpha)),
                    "slip": None if self.segment_slip is None else float(self.segment_slip[s.index]),
                    "normal_force": None if self.segment_force is None else float(self.segment_force[s.index]),
                }
                for s in config.segments
            ]
            out["contacts"] = [
                {
                    "domain": c.domain,
                    "wall": c.wall,
                    "length": c.length,
                    "slip": None if self.contact_slip is None else float(self.contact_slip[c.index]),
                    "normal_force": None if self.contact_normal_force is None else float(self.contact_normal_force[c.index]),
                    "friction": None if self.contact_friction is None else float(self.contact_friction[c.index]),
                }
                for c in config.contacts
            ]
        return out


def evaluate(scene: Scene, config: Configuration, tolerances: Tolerances = DEFAULT, max_mechanisms: int = 4096,
             least_violation: bool | int | None = True) -> Evaluation:
    """Evaluate ``config`` in ``scene`` (see the module docstring).

    Parameters
    ----------
    tolerances : the tolerances (:class:`sbopt.tolerances.Tolerances`): ``kinematics`` for admissibility,
        ``slip_sign`` for zero slips, ``balance`` for the force balance, ``roundoff`` for equal boxes
        and equal mechanisms; each relative to the box's velocity or force scale.
    max_mechanisms : cap on the slip-sign patterns examined when velocities are not unique.
    least_violation : compute a layout's least violation when it is not realizable (an LP per
        slip-sign pattern) and report the pattern that attains it (the first of those within round-off
        of the least): the mechanism closest to realizable. False leaves ``violation`` None there and
        reports the first pattern enumerated (so does None); an integer ``n`` computes it only when at
        most ``n`` patterns were examined (the NLP driver's start, which needs a mechanism and bounds the
        LPs; ``True`` and ``numpy.True_`` mean every pattern, the integer 1 only one).
    """
    tol = tolerances
    same = tol.roundoff * scene.box.size
    if abs(config.box.width - scene.box.width) > same or abs(config.box.height - scene.box.height) > same:
        raise ValueError("configuration box and scene box differ")
    topo = config.topology
    vscale = scene.loading.strain_rate * scene.box.size
    fscale = scene.sigma_xx * scene.box.size
    kin = solve_kinematics(kinematic_system(topo, config.normals, scene.u_x, scene.u_y), vscale, tol.kinematics)
    blank = dict(
        violation=None, dissipation=None, dissipation_rate=None, stress_ratio=None, stress_ratio_energy=None,
        sigma_yy=None, segment_force=None, contact_normal_force=None, contact_friction=None,
        statically_determinate=None,
    )
    if not kin.admissible:
        return Evaluation(False, False, kin.residual, kin.dof, velocities=None, segment_slip=None,
                          contact_slip=None, mechanisms_examined=0,
                          notes=("no domain velocities satisfy the wall and band conditions",), **blank)
    D = slip_system(topo, config.tangents).matrix()
    W = wall_slip_system(topo).matrix()
    frictional = scene.walls.frictional
    zero = vscale * tol.slip_sign
    fs = faces(kin.v0, kin.null, D, W if frictional else np.zeros((0, D.shape[1])), zero, max_mechanisms,
               tolerances=tol)
    best: tuple | None = None
    unrealized = []
    certs: deque = deque(maxlen=CERTIFICATES)  # maxlen 0 keeps none
    rays = proved = 0  # certificates asked of HiGHS, and faces the kept ones decided (RAY_WARMUP)
    sliding = None  # the systems of the faces where every band slides (statics.SlidingStatics), made once
    for i in range(len(fs)):
        # a face's signs are those of its margin point; the velocities reported are its central point,
        # computed below for the one face reported
        seg_slip, wall_slip = fs.slips(i)
        seg_s = slip_signs(seg_slip, zero)
        con_s = slip_signs(wall_slip, zero) if frictional else np.zeros(len(topo.contacts), int)
        if not frictional and seg_s.all():  # every band slides: the faces differ in friction directions only
            if sliding is None:
                sliding = SlidingStatics(topo, config.normals, config.tangents, config.contact_lengths, scene.mu,
                                         scene.wall_friction, scene.sigma_xx)
            system, layout = sliding.system(seg_s)
        else:
            system, layout = statics_system(topo, config.normals, config.tangents, config.contact_lengths,
                                            seg_s, con_s, scene.mu, scene.wall_friction, scene.sigma_xx, frictional)
        # the rank of the balance and the least violation matter only for the mechanism reported
        # the kept certificates are tried, and HiGHS asked for new ones, only while they pay (RAY_WARMUP)
        paying = bool(CERTIFICATES) and (rays < RAY_WARMUP or proved >= rays)
        sol = realize(system, layout, fscale, tol.balance, determinacy=False, violation=False,
                      certificates=certs if paying else (), ray=paying)
        if sol.certificate is not None:
            for k, old in enumerate(certs):  # most recently useful first
                if old is sol.certificate:
                    del certs[k]
                    proved += 1
                    break
            else:
                rays += 1
            certs.appendleft(sol.certificate)
        if sol.realizable:
            if best is None or sol.objective < best[0].objective - tol.roundoff * fscale:
                best = (sol, i, layout, seg_s, con_s, system)
        else:
            unrealized.append((i, system, layout))
    notes = []
    if kin.dof:
        notes.append(f"domain velocities not unique ({kin.dof} free mode(s)); examined {len(fs)} "
                     "slip-sign pattern(s) and kept the realizable mechanism of least dissipation")
    if best is None:
        pick, violation = 0, None
        if least_violation is None or isinstance(least_violation, (bool, np.bool_)):
            cap = len(fs) if least_violation else -1
        else:
            cap = int(least_violation)
        if len(fs) <= cap:
            viols = [least_violation_lp(system.matrix(), np.asarray(system.rhs, float) / fscale, layout, fscale)
                     for _, system, layout in unrealized]
            violation = float(min(viols))
            # the first pattern within round-off of the least: the same choice wherever the LPs' last bits differ
            near = [k for k, x in enumerate(viols) if x <= violation + tol.roundoff * max(1.0, violation)]
            pick = unrealized[near[0] if near else 0][0]  # none near: a NaN violation, reported as it is
        v = fs.central(pick)
        seg_slip, wall_slip = fs.slips(pick)
        return Evaluation(True, False, kin.residual, kin.dof, velocities=v.reshape(-1, 2),
                          segment_slip=D @ v, contact_slip=W @ v, mechanisms_examined=len(fs),
                          notes=tuple(notes + ["no balanced forces with N >= 0 inside the friction cones"]),
                          segment_signs=tuple(int(x) for x in slip_signs(seg_slip, zero)),
                          contact_signs=tuple(int(x) for x in slip_signs(W @ v if not frictional else wall_slip, zero)),
                          **{**blank, "violation": violation})
    sol, i_best, layout, seg_s, con_s, system = best
    v = fs.central(i_best)
    determinate = is_determinate(system, layout)
    canon = None
    if not determinate:  # a face of optimal forces: report its least-norm point, not the LP's vertex
        canon = least_norm_forces(system, layout, fscale, sol, tol.balance)
        if canon is None:
            log.info("evaluate: no least-norm point of the optimal forces; the LP's vertex is reported")
        else:
            sol = canon
    f = sol.forces
    slip = D @ v
    wslip = W @ v
    K = len(topo.segments)
    Nseg = f[:K]
    Ncon = np.zeros(len(topo.contacts))
    fric = np.zeros(len(topo.contacts))
    for i, c in enumerate(layout.comp):
        Ncon[c] = f[K + i]
    for c, (d, wall) in enumerate(topo.contacts):
        if wall not in COMPRESSING_WALLS:
            Ncon[c] = scene.sigma_xx * config.contacts[c].length
        if frictional and con_s[c] != 0:
            fric[c] = -scene.wall_friction * con_s[c] * Ncon[c]
    for j, (kind, idx) in enumerate(layout.static):
        if kind == "contact":
            fric[idx] = f[K + len(layout.comp) + j]
    # e = Edot / (|eps| sigma_xx V) from forces and slips in units of fscale and vscale, whose product over
    # the power scale is the diagonal^2 / V = Lx / Ly + Ly / Lx: no product of two box-sized numbers (a box
    # 1e154 wide has Edot ~ 1e308); the rate itself is e times the power scale (inf where that overflows)
    work = scene.mu * np.sum((Nseg / fscale) * np.abs(slip / vscale))
    work += scene.wall_friction * np.sum((Ncon / fscale) * np.abs(wslip / vscale))
    e = float(work) * (scene.box.width / scene.box.height + scene.box.height / scene.box.width)
    edot = e * scene.power_scale
    F = sum(Ncon[c] for c, (_, w) in enumerate(topo.contacts) if w in COMPRESSING_WALLS)
    sigma_yy = F / (2 * scene.box.width)
    if not determinate:
        notes.append("forces not unique (statically indeterminate); reported the balanced forces of least "
                     "dissipation, and of those " + ("the least-norm ones" if canon is not None else
                                                     "an LP vertex (the least-norm point was not found)"))
    return Evaluation(
        admissible=True, realizable=True, kinematic_residual=kin.residual, kinematic_dof=kin.dof,
        violation=0.0, dissipation=e, dissipation_rate=edot, stress_ratio=sigma_yy / scene.sigma_xx,
        stress_ratio_energy=1.0 + e, sigma_yy=sigma_yy, velocities=v.reshape(-1, 2), segment_slip=slip,
        segment_force=Nseg, contact_slip=wslip, contact_normal_force=Ncon, contact_friction=fric,
        mechanisms_examined=len(fs), statically_determinate=determinate, notes=tuple(notes),
        segment_signs=tuple(int(x) for x in seg_s),
        contact_signs=tuple(int(x) for x in (con_s if frictional else slip_signs(wslip, zero))), force_layout=layout,
    )
