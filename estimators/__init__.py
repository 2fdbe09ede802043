"""Estimator plug-ins: predict where unseen objects really are (DESIGN.md section 7)."""

from .base import REGISTRY, Estimator, Observation, WorldEstimate, make_estimator, register

__all__ = ["REGISTRY", "Estimator", "Observation", "WorldEstimate", "make_estimator", "register"]
