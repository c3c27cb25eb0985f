"""Deprecated location: the fits moved to :mod:`sbopt.friction.fitting`; this re-exports them."""

from sbopt.friction.fitting import MODELS, FitResult, Measurements, fit, model_curve, read_measurements

__all__ = ["MODELS", "Measurements", "FitResult", "read_measurements", "fit", "model_curve"]
