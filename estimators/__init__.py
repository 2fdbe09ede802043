"""Estimator plug-ins: predict where unseen objects really are (docs/estimators.md)."""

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
    trainable_estimators,
)

__all__ = ["COUNT_MAX", "ENTRY_POINT_GROUP", "REGISTRY", "Estimator", "EstimatorEntry", "Observation", "WorldEstimate",
           "check_online_estimator", "known_estimators", "learned_estimators", "make_estimator", "online_estimators",
           "register", "trainable_estimators"]
