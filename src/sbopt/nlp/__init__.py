"""The NLP over a family's parameters (CasADi, IPOPT)."""

from sbopt.nlp.optimize import FamilySolver, OptimizationResult, optimize
from sbopt.nlp.problem import FamilyNLP, Mechanism

__all__ = ["FamilyNLP", "FamilySolver", "Mechanism", "OptimizationResult", "optimize"]
