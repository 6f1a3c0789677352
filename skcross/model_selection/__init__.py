"""Model comparison: one cross-validation + GridSearch harness for every model."""

__all__ = []
