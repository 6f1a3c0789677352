"""The paper's pipeline: select -> normalize -> impute -> mlp."""

from sklearn.impute import SimpleImputer
from sklearn.pipeline import Pipeline

from ._mlp import PoseMLPClassifier
from ._normalization import PoseNormalizer
from ._selection import StablePoseSelector

__all__ = ["make_paper_pipeline"]


def pose_steps(layout, min_confidence):
    """The ``select`` and ``normalize`` steps every skcross model starts with."""
    return [
        ("select", StablePoseSelector(layout=layout, min_confidence=min_confidence)),
        ("normalize", PoseNormalizer()),
    ]


def impute_step():
    """Mean imputation of missing normalized values, keeping every column."""
    return ("impute", SimpleImputer(strategy="mean", keep_empty_features=True))


def make_paper_pipeline(layout="coco18", *, min_confidence=None, **mlp_params):
    """Build the paper's classifier as a scikit-learn :class:`~sklearn.pipeline.Pipeline`.

    Steps, by name:

    - ``select``: :class:`StablePoseSelector` keeps the 9 stable keypoints;
    - ``normalize``: :class:`PoseNormalizer` centres at the neck and scales
      by the pose height;
    - ``impute``: :class:`~sklearn.impute.SimpleImputer` fills missing
      normalized coordinates with their training mean, so a pose with a
      missing knee still gets a prediction (a pose without a neck cannot be
      normalized; see ``normalize__on_invalid``);
    - ``mlp``: :class:`PoseMLPClassifier`.

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **mlp_params
        Passed to :class:`PoseMLPClassifier` (``hidden_layer_sizes``,
        ``max_epochs``, ``random_state``, ...).

    Returns
    -------
    Pipeline

    Examples
    --------
    >>> from skcross import make_paper_pipeline
    >>> pipe = make_paper_pipeline(max_epochs=5, random_state=0)
    >>> list(pipe.named_steps)
    ['select', 'normalize', 'impute', 'mlp']
    >>> pipe.get_params()["mlp__lr"]
    0.2
    """
    return Pipeline(
        pose_steps(layout, min_confidence)
        + [impute_step(), ("mlp", PoseMLPClassifier(**mlp_params))]
    )
