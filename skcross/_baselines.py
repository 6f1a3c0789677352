"""The paper's baselines: Fang features + SVM, and logistic regression."""

from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from ._fang import FangFeatures
from ._pipeline import impute_step, pose_steps

__all__ = ["make_logreg_baseline", "make_svm_baseline"]


def make_svm_baseline(layout="coco18", *, min_confidence=None, **svc_params):
    """The SVM on Fang & Lopez's pose features, as a :class:`~sklearn.pipeline.Pipeline`.

    The paper cites this as the earlier single-frame approach (Sec. III-A):
    396 handcrafted features of the 9 stable keypoints fed to an SVM.
    Steps, by name:

    - ``select``: :class:`StablePoseSelector`;
    - ``normalize``: :class:`PoseNormalizer`;
    - ``fang``: :class:`FangFeatures` (396 features);
    - ``impute``: :class:`~sklearn.impute.SimpleImputer` (training mean), for
      the features of missing keypoints;
    - ``scale``: :class:`~sklearn.preprocessing.StandardScaler`;
    - ``svm``: :class:`~sklearn.svm.SVC` (RBF kernel by default).

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **svc_params
        Passed to :class:`~sklearn.svm.SVC` (``C``, ``gamma``, ``kernel``, ...).

    Returns
    -------
    Pipeline

    See Also
    --------
    default_param_grid : The grid the comparison harness searches for ``"svm"``.

    Examples
    --------
    >>> from skcross import make_svm_baseline
    >>> pipe = make_svm_baseline(C=10.0)
    >>> list(pipe.named_steps)
    ['select', 'normalize', 'fang', 'impute', 'scale', 'svm']
    >>> pipe.get_params()["svm__C"]
    10.0
    """
    return Pipeline(
        pose_steps(layout, min_confidence)
        + [
            ("fang", FangFeatures()),
            impute_step(),
            ("scale", StandardScaler()),
            ("svm", SVC(**svc_params)),
        ]
    )


def make_logreg_baseline(layout="coco18", *, min_confidence=None, **logreg_params):
    """Logistic regression on the normalized 18 coordinates, as a Pipeline.

    A linear reference with the paper MLP's input: how much do the hidden
    layers add? Steps, by name: ``select``, ``normalize``, ``impute``,
    ``scale`` (:class:`~sklearn.preprocessing.StandardScaler`) and
    ``logreg`` (:class:`~sklearn.linear_model.LogisticRegression`,
    multinomial).

    Parameters
    ----------
    layout : str, default="coco18"
        Keypoint layout of the raw poses.
    min_confidence : float or None, default=None
        Keypoints below this confidence count as missing.
    **logreg_params
        Passed to :class:`~sklearn.linear_model.LogisticRegression`;
        ``max_iter`` defaults to 1000 here.

    Returns
    -------
    Pipeline

    Examples
    --------
    >>> from skcross import make_logreg_baseline
    >>> list(make_logreg_baseline().named_steps)
    ['select', 'normalize', 'impute', 'scale', 'logreg']
    """
    logreg_params.setdefault("max_iter", 1000)
    return Pipeline(
        pose_steps(layout, min_confidence)
        + [
            impute_step(),
            ("scale", StandardScaler()),
            ("logreg", LogisticRegression(**logreg_params)),
        ]
    )
