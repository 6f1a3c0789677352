"""Model comparison: one cross-validation + GridSearch harness for every model."""

from ._compare import compare_models
from ._result import ComparisonResult
from ._split import PaperSplit, paper_split

__all__ = ["ComparisonResult", "PaperSplit", "compare_models", "paper_split"]
