"""The solver choice of the NLP: IPOPT's options and the compiled solvers of one problem.

The problem (:mod:`sbopt.nlp.problem`) says what is minimised; the method
(:mod:`sbopt.nlp.method`) says from where and in how many passes; this module says with what:
IPOPT through CasADi, a quasi-Newton first pass (the exact Hessian first where the method asks for
it) and an exact-Hessian polish. A problem is
compiled once and the compiled solvers serve every scene of a sweep (the scene enters as the
parameter vector ``p``, as cvxpy's ``Parameter`` does).
"""

from __future__ import annotations

import re

import time

import casadi as ca
import numpy as np

__all__ = ["IPOPT_OPTIONS", "LBFGS", "CompiledSolvers"]

#: IPOPT's own options (its convergence and warm-start settings are the solver's, not the package's
#: tolerances: :mod:`sbopt.tolerances` decides what a solution is, e.g. ``nlp_violation``).
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.tol": 1e-12,
    "ipopt.constr_viol_tol": 1e-12,
    "ipopt.max_iter": 1000,
    "show_eval_warnings": False,
    # no parameter multipliers (lam_p) and so no Lagrangian-gradient function made for computing them after
    # each solve: nothing reads lam_p, and making that function was most of a solver's creation (a mirror
    # pair's 200-variable NLP: 13.2 -> 1.5 ms with the derivatives shared); lam_x stays IPOPT's own
    "calc_lam_p": False,
    "no_nlp_grad": True,
}

#: The NLP's first pass uses a quasi-Newton Hessian (robust on these degenerate problems: flat
#: directions such as a lattice's offset, statically indeterminate forces); a pass that does not
#: converge is followed by an exact-Hessian one, and a quasi-Newton pass that converges is polished with
#: the exact Hessian, warm-started (see :meth:`CompiledSolvers.solve`).
LBFGS = {"ipopt.hessian_approximation": "limited-memory"}

_WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-10, "ipopt.warm_start_bound_push": 1e-12,
         "ipopt.warm_start_mult_bound_push": 1e-12}


#: CasADi's IPOPT options that take a derivative function, and the name of the one a solver makes.
_DERIVATIVES = {"grad_f": "nlp_grad_f", "jac_g": "nlp_jac_g", "hess_lag": "nlp_hess_l"}


class CompiledSolvers:
    """IPOPT solvers of one problem ``{"x", "p", "f", "g"}`` (CasADi SX), compiled on demand and kept.

    ``name`` labels the CasADi functions; ``options`` are added to :data:`IPOPT_OPTIONS`. ``derivatives``:
    IPOPT's derivative functions of the problem made already (``{"jac_g": f}`` with ``f(x, p) = (g, dg/dx)``),
    handed to every solver; the others are made by the first solver that needs them.
    """

    def __init__(self, problem: dict, name: str, options: dict | None = None, derivatives: dict | None = None):
        self.problem = problem
        self.name = name
        self.options = {**IPOPT_OPTIONS, **(options or {})}
        self._solvers: dict = {}
        # IPOPT's derivative functions of this problem: given, or made by the first solver that needs them
        self._derivatives: dict = {k: v for k, v in (derivatives or {}).items() if k in _DERIVATIVES}

    def get(self, exact: bool = False, warm: bool = False, max_iter: int | None = None,
            max_resto_iter: int | None = None):
        """The solver with the exact Hessian or L-BFGS, warm-started or not, with an iteration cap and
        a cap on successive restoration-phase iterations (IPOPT's ``max_resto_iter``; exceeding it ends
        the pass as ``Maximum_Iterations_Exceeded``)."""
        key = (exact, warm, max_iter, max_resto_iter)
        if key not in self._solvers:
            opts = dict(self.options)
            if not exact:
                opts.update(LBFGS)
            if warm:
                opts.update(_WARM)
            if max_iter is not None:
                opts["ipopt.max_iter"] = int(max_iter)
            if max_resto_iter is not None:
                opts["ipopt.max_resto_iter"] = int(max_resto_iter)
            tag = (f"{'exact' if exact else 'lbfgs'}{'_warm' if warm else ''}{'' if max_iter is None else max_iter}"
                   f"{'' if max_resto_iter is None else f'_resto{max_resto_iter}'}")
            # the gradient, the constraint Jacobian and (exact) the Lagrangian's Hessian are the same functions
            # for every solver of the problem: made once by CasADi and handed to the next solvers, which then
            # skip their generation (the options differ, the derivatives do not)
            used = [k for k in _DERIVATIVES if exact or k != "hess_lag"]  # L-BFGS has no Hessian
            opts.update({k: self._derivatives[k] for k in used if k in self._derivatives})
            name = "sbopt_" + re.sub(r"[^A-Za-z0-9]+", "_", f"{self.name}_{tag}")
            solver = ca.nlpsol(name, "ipopt", self.problem, opts)
            for k in used:
                if k not in self._derivatives:
                    self._derivatives[k] = solver.get_function(_DERIVATIVES[k])
            self._solvers[key] = solver
        return self._solvers[key]

    def solve(self, x0, p, lbx, ubx, lbg, ubg, rounds: int = 3, polish: bool = True,
              max_iter: int | None = None, max_resto_iter: int | None = None,
              exact_first: bool = False) -> tuple[np.ndarray, dict]:
        """Up to ``rounds`` passes (quasi-Newton, exact Hessian, ...; ``exact_first``: exact Hessian,
        quasi-Newton, ...) until IPOPT reports full convergence, then (``polish``) a warm exact-Hessian
        Newton polish from the converged point when the last pass was a quasi-Newton one (flat minima such
        as a lattice's cell heights are resolved to the angle accuracy the tests ask for). ``max_iter`` and
        ``max_resto_iter`` cap each pass (not the polish). Returns the point and IPOPT's statistics of the
        last pass, with the totals ``iter_count`` and ``t_wall_total``, the passes run (``rounds``), whether
        the last was an exact-Hessian one (``exact_last``) and its multipliers (``lam``, what
        :meth:`polish` starts from)."""
        x = np.clip(np.asarray(x0, float), lbx, ubx)
        iters, t0 = 0, time.perf_counter()
        lam: dict = {}
        stats: dict = {}
        k, exact = 0, False
        for k in range(rounds):
            exact = (k % 2 == 1) != bool(exact_first)
            solver = self.get(exact=exact, max_iter=max_iter, max_resto_iter=max_resto_iter)
            sol = solver(x0=x, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **lam)
            stats = solver.stats()
            iters += int(stats.get("iter_count", 0))
            x = np.asarray(sol["x"]).ravel()
            lam = {"lam_x0": sol["lam_x"], "lam_g0": sol["lam_g"]}
            if stats.get("return_status") == "Solve_Succeeded":
                break
        out = dict(stats, iter_count=iters, t_wall_total=time.perf_counter() - t0, rounds=k + 1, lam=lam,
                   exact_last=exact)
        return self.polish(x, p, lbx, ubx, lbg, ubg, out) if polish else (x, out)

    def polish(self, x, p, lbx, ubx, lbg, ubg, stats: dict) -> tuple[np.ndarray, dict]:
        """The polish of :meth:`solve` on its unpolished result ``(x, stats)`` (``polish=False``): the point
        and statistics that :meth:`solve` with the polish gives from the same start, without its passes
        again. Nothing is done unless the last pass was a quasi-Newton one that converged fully."""
        if stats.get("return_status") != "Solve_Succeeded" or stats["exact_last"]:
            return x, stats
        t0 = time.perf_counter()
        solver = self.get(exact=True, warm=True)
        sol = solver(x0=x, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **stats["lam"])
        st = solver.stats()
        if st.get("return_status") == "Solve_Succeeded":
            x = np.asarray(sol["x"]).ravel()
        return x, dict(stats, iter_count=stats["iter_count"] + int(st.get("iter_count", 0)),
                       t_wall_total=stats["t_wall_total"] + time.perf_counter() - t0)
