"""Estimator plug-ins: predict where unseen objects really are (DESIGN.md section 7)."""

from .base import (
    COUNT_MAX,
    ENTRY_POINT_GROUP,
    REGISTRY,
    Estimator,
    EstimatorEntry,
    Observation,
    WorldEstimate,
    check_online_estimator,
    known_estimators,
    learned_estimators,
    make_estimator,
    online_estimators,
    register,
)

__all__ = ["COUNT_MAX", "ENTRY_POINT_GROUP", "REGISTRY", "Estimator", "EstimatorEntry", "Observation", "WorldEstimate",
           "check_online_estimator", "known_estimators", "learned_estimators", "make_estimator", "online_estimators",
           "register"]
