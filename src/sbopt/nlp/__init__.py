"""The NLP over a family's parameters (CasADi, IPOPT), as three separate choices (rockit's split).

``problem`` (what is minimised: the CasADi NLP of one family, topology and mechanism, with the
scene as its parameter vector), ``method`` (from where and how: starts, projection, symmetry
reduction and its check, retries: ``FamilySolver``), ``solver`` (with what: IPOPT's options and the
compiled solvers), ``projection`` (the admissible parameters nearest a start), ``result`` (the frozen
result, queried by name).
"""

from sbopt.nlp.method import FamilySolver, optimize
from sbopt.nlp.problem import FamilyNLP, Mechanism
from sbopt.nlp.result import OptimizationResult

__all__ = ["FamilyNLP", "FamilySolver", "Mechanism", "OptimizationResult", "optimize"]
