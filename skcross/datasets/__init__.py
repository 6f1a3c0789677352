"""Pose data: synthetic generator, JAAD annotations, pose-estimator readers."""

__all__ = []
