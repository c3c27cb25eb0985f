"""The NLP over a family's parameters (CasADi, IPOPT).

``problem`` (the NLP of one family, topology and mechanism), ``projection`` (the admissible
parameters nearest a start), ``optimize`` (the driver: ``FamilySolver``), ``result`` (the frozen
result object).
"""

from sbopt.nlp.optimize import FamilySolver, optimize
from sbopt.nlp.problem import FamilyNLP, Mechanism
from sbopt.nlp.result import OptimizationResult

__all__ = ["FamilyNLP", "FamilySolver", "Mechanism", "OptimizationResult", "optimize"]
