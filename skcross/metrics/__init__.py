"""Evaluation: the paper's per-class table, confusion matrices, the TTE test."""

__all__ = []
