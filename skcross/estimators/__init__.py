"""Estimators on poses: the paper's MLP classifier and Fang & Lopez's features.

Its public names are also re-exported by :mod:`skcross`.
"""

import lazy_loader as _lazy

# names load on first use (PEP 562): torch loads only with PoseMLPClassifier
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_fang": ["FangFeatures"],
        "_mlp": ["PoseMLP", "PoseMLPClassifier"],
    },
)

__all__ = ["FangFeatures", "PoseMLP", "PoseMLPClassifier"]
