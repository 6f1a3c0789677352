"""Model comparison: one cross-validation + GridSearch harness for every model."""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_compare": ["compare_models"],
        "_result": ["ComparisonResult"],
        "_split": ["PaperSplit", "paper_split"],
    },
)

__all__ = ["ComparisonResult", "PaperSplit", "compare_models", "paper_split"]
