"""skcross: pedestrian crossing states (C / NC / LONG) from a single 2D pose.

Implements Wang & Papanikolopoulos, "Estimating Pedestrian Crossing States
Based on Single 2D Body Pose", as scikit-learn estimators.

The public names below load on first use (PEP 562, via ``lazy_loader``), so
``import skcross`` and ``skcross --version`` do not import torch or skorch.
"""

import lazy_loader as _lazy

from . import deploy, estimators, pose  # their own lazy name tables, re-exported here
from ._version import __version__ as __version__

# public name -> the module (relative to this package) that defines it: the top
# level's own names, the model-file functions of skcross.models (their home), and
# every name of skcross.pose, skcross.estimators and skcross.deploy (theirs)
_SUBMODULE_ATTRS = {
    "_version": ["InconsistentSkcrossVersionWarning"],
    "_pipelines": [
        "available_models",
        "default_param_grid",
        "make_logreg_baseline",
        "make_model",
        "make_paper_pipeline",
        "make_robust_pipeline",
        "make_svm_baseline",
    ],
    "models._files": ["load_model", "read_model_metadata", "save_model"],
    **{
        package.__name__[len("skcross.") :]: package.__all__
        for package in (deploy, estimators, pose)
    },
}

__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submodules=["datasets", "metrics", "model_selection", "models", "tracking"],
    submod_attrs=_SUBMODULE_ATTRS,
)

__all__ = sorted(["__version__", *(name for names in _SUBMODULE_ATTRS.values() for name in names)])
