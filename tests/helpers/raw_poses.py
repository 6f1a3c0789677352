"""Random raw poses with missing keypoints, and the tiny pipelines fitted on them.

For the tests that hold a deployment backend (compiled predictor, ONNX) to the
fitted pipeline: the poses are not meant to be learnable, only to exercise
every input path (NaN and zero-confidence keypoints, each layout).
"""

import numpy as np

from skcross import get_layout, make_paper_pipeline

LABELS = np.array(["C", "LONG", "NC"])

#: (layout, confidences in the input, pipeline parameters) to check against
PIPELINE_CONFIGS = [
    ("coco18", True, {}),
    ("coco18", False, {}),
    ("coco18", True, {"min_confidence": 0.4}),
    ("coco17", True, {}),
    ("body25", True, {"min_confidence": 0.2}),
]


def make_raw_poses(n, layout="coco18", *, confidence=True, seed=0):
    """Random raw poses with missing keypoints of both kinds (NaN and conf 0)."""
    rng = np.random.RandomState(seed)
    k = get_layout(layout).n_keypoints
    xy = rng.uniform(0, 400, size=(n, k, 2))
    missing_nan = rng.rand(n, k) < 0.08
    xy[missing_nan] = np.nan
    if not confidence:
        return xy.reshape(n, 2 * k), LABELS[rng.randint(0, 3, n)]
    conf = rng.uniform(0.05, 1.0, size=(n, k, 1))
    conf[rng.rand(n, k) < 0.1] = 0.0  # OpenPose's "not detected"
    return np.concatenate([xy, conf], axis=2).reshape(n, 3 * k), LABELS[rng.randint(0, 3, n)]


def fit_pipeline(X, y, **params):
    """A tiny paper pipeline (2 epochs) that imputes non-normalizable poses."""
    pipe = make_paper_pipeline(hidden_layer_sizes=(16, 16), max_epochs=2, random_state=0, **params)
    pipe.set_params(normalize__on_invalid="nan")
    return pipe.fit(X, y)
