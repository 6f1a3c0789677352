"""The table of edge-case poses that every backend (pipeline, compiled batch,
compiled one pose, ONNX) is run on for every layout (``test_pose_cases.py``).

A case is a list of edits to one complete pose, named by stable keypoint;
``neck`` in a layout without one (COCO-17) edits its first source, the right
shoulder, so "missing neck" still means "no neck". Confidence edits on poses
without confidences become NaN coordinates when the rule says missing.
"""

from dataclasses import dataclass

import numpy as np
from sklearn.pipeline import Pipeline

from skcross import PoseMLPClassifier, PoseNormalizer, StablePoseSelector, get_layout
from skcross.pose._rules import missing_mask


def fit_indicator_pipeline(X, y, *, layout="coco18", min_confidence=None, box=False, **normalize):
    """select -> normalize(on_invalid="nan") -> an MLP reading missing values
    itself (``missing_indicator=True``, with keypoint dropout) and standardizing
    its inputs (in float32, as the compiled and ONNX forms do too): no
    impute step."""
    pipe = Pipeline(
        [
            ("select", StablePoseSelector(layout, min_confidence=min_confidence, box=box)),
            ("normalize", PoseNormalizer(on_invalid="nan", **normalize)),
            (
                "mlp",
                PoseMLPClassifier(
                    (16, 16),
                    max_epochs=2,
                    random_state=0,
                    missing_indicator=True,
                    standardize=True,
                    keypoint_dropout=0.2,
                ),
            ),
        ]
    )
    return pipe.fit(X, y)


# a standing body in pixels (y down): x, y per keypoint; the right shoulder a
# little lower than the left, so COCO-17's mid-shoulder neck is not trivial
_BODY = {
    "nose": (300, 60), "neck": (300, 100), "r_shoulder": (260, 103), "l_shoulder": (340, 97),
    "r_elbow": (250, 160), "l_elbow": (350, 160), "r_wrist": (248, 210), "l_wrist": (352, 210),
    "r_hip": (276, 210), "l_hip": (324, 212), "mid_hip": (300, 211), "hip": (300, 211),
    "r_knee": (274, 290), "l_knee": (326, 288), "r_ankle": (272, 370), "l_ankle": (330, 368),
    "r_eye": (294, 55), "l_eye": (306, 55), "r_ear": (286, 58), "l_ear": (314, 58),
    "head": (300, 40),
}  # fmt: skip
_FEET_Y = 378  # toes and heels: below the ankles


def base_pose(layout):
    """One complete pose ``(K, 3)`` of ``layout``, confidence 0.9 everywhere."""
    names = get_layout(layout).keypoints
    xy = [_BODY.get(kp, (300 + 5 * (i % 4), _FEET_Y)) for i, kp in enumerate(names)]
    return np.column_stack([np.array(xy, dtype=float), np.full(len(names), 0.9)])


def _where(layout, keypoint):
    layout = get_layout(layout)
    if keypoint in layout.keypoints:
        return layout.index(keypoint)
    return layout.index(layout.neck_from[0])  # "neck" of COCO-17: a shoulder


def conf(value, *keypoints):
    """Edit: set the confidence of ``keypoints``."""

    def edit(cube, layout):
        for kp in keypoints:
            cube[_where(layout, kp), 2] = value

    return edit


def coords(value, *keypoints, axis=slice(0, 2)):
    """Edit: set the coordinates (or one axis) of ``keypoints``."""

    def edit(cube, layout):
        for kp in keypoints:
            cube[_where(layout, kp), axis] = value

    return edit


def flat_y(height):
    """Edit: every keypoint at the neck's height, the left ankle ``height`` below."""

    def edit(cube, layout):
        y0 = cube[_where(layout, "neck"), 1]
        cube[:, 1] = y0
        cube[_where(layout, "l_ankle"), 1] = y0 + height

    return edit


def all_conf(value):
    def edit(cube, layout):
        cube[:, 2] = value

    return edit


@dataclass(frozen=True)
class PoseCase:
    """One edge case: its edits, whether it is usable and so normalized (with
    a neck keypoint, with COCO-17's mid-shoulder neck), and whether input
    validation rejects it outright."""

    name: str
    edits: tuple
    normalizable: tuple = (True, True)
    rejected: bool = False
    needs_confidence: bool = False
    #: normalizable with center="neck_or_hips" (default: as ``normalizable``)
    hip_center: tuple = None
    #: has a body segment for scale="body" (shoulder-hip, hip-knee, knee-ankle)
    body_segment: bool = True
    #: a keypoint at exactly (0, 0): missing without confidences, present with
    #: its confidence 0.9 (pose._rules.missing_keypoints)
    at_origin: bool = False
    #: normalizable when the input has no confidences (default: as ``normalizable``)
    without_confidence: tuple = None


NOT = (False, False)
YES = (True, True)
_LEGS = ("r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle")
CASES = [
    PoseCase("complete", ()),
    PoseCase("neck missing (confidence 0)", (conf(0.0, "neck"),), NOT, hip_center=YES),
    PoseCase("neck coordinates NaN", (coords(np.nan, "neck"),), NOT, hip_center=YES),
    PoseCase("neck x NaN only", (coords(np.nan, "neck", axis=0),), NOT, hip_center=YES),
    PoseCase("neck and hips missing", (conf(0.0, "neck", "r_hip", "l_hip"),), NOT),
    PoseCase("neck and one hip missing", (conf(0.0, "neck", "l_hip"),), NOT),
    PoseCase("one shoulder missing", (conf(0.0, "l_shoulder"),), (True, False), hip_center=YES),
    PoseCase(
        "both shoulders missing",
        (conf(0.0, "r_shoulder", "l_shoulder"),),
        (True, False),
        hip_center=YES,
    ),
    PoseCase("r_hip coordinates NaN", (coords(np.nan, "r_hip"),)),
    PoseCase("hips missing", (conf(0.0, "r_hip", "l_hip"),)),
    PoseCase("r_knee missing", (conf(0.0, "r_knee"),)),
    PoseCase("ankles missing", (conf(0.0, "r_ankle", "l_ankle"),)),
    PoseCase("lower body missing", (conf(0.0, "r_knee", "l_knee", "r_ankle", "l_ankle"),)),
    PoseCase("zero height", (flat_y(0.0),), NOT),
    PoseCase("near-zero height (0.001 px)", (flat_y(1e-3),), NOT),
    PoseCase("flat: height under 1 % of the width", (flat_y(0.5),), NOT),
    PoseCase("low but not flat: height 2 % of the width", (flat_y(1.7),)),
    PoseCase("all keypoints missing", (all_conf(0.0),), NOT, body_segment=False),
    # 3 keypoints: too few, whatever their height
    PoseCase("only neck and shoulders", (conf(0.0, *_LEGS),), NOT, body_segment=False),
    # load_synthetic()'s top-down poses that blew the paper MLP up: the neck
    # the shoulders' midpoint, a 1 px y-range, x normalized to +-40 (+-1000 at 0.04 px)
    PoseCase(
        "only neck and shoulders, nearly level",
        (
            conf(0.0, *_LEGS),
            coords(99.5, "r_shoulder", axis=1),
            coords(100.5, "l_shoulder", axis=1),
        ),
        NOT,
        body_segment=False,
    ),
    PoseCase(
        "3 keypoints: neck, a shoulder, a hip",
        (conf(0.0, "l_shoulder", *_LEGS), conf(0.9, "r_hip")),
        NOT,
    ),
    PoseCase(
        "exactly 4 keypoints: neck, shoulders, a hip", (conf(0.0, *_LEGS), conf(0.9, "r_hip"))
    ),
    PoseCase(
        "4 keypoints, but the hip's x NaN",
        (conf(0.0, *_LEGS), conf(0.9, "r_hip"), coords(np.nan, "r_hip", axis=0)),
        NOT,
    ),
    PoseCase(
        "exactly 4 keypoints without a neck: shoulders, hips",
        (conf(0.0, "neck", *_LEGS), conf(0.9, "r_hip", "l_hip")),
        NOT,
        hip_center=(True, False),
    ),
    PoseCase(
        "only the neck",
        (conf(0.0, "r_shoulder", "l_shoulder", *_LEGS), conf(0.9, "neck")),
        NOT,
        body_segment=False,
    ),
    PoseCase(
        "only hips and knees",
        (conf(0.0, "neck", "r_shoulder", "l_shoulder", "r_ankle", "l_ankle"),),
        NOT,
        hip_center=YES,
    ),
    PoseCase("one leg only", (conf(0.0, "r_hip", "r_knee", "r_ankle"),)),
    PoseCase("confidence NaN", (conf(np.nan, "r_ankle"),)),
    PoseCase("confidence negative", (conf(-1.0, "l_knee"),)),
    PoseCase("confidence just above 0", (conf(1e-9, "l_knee"),)),
    PoseCase("confidence 0.3 (below a 0.4 threshold)", (conf(0.3, "r_knee", "l_hip"),)),
    PoseCase("confidence at the threshold", (conf(0.4, "r_knee"), conf(0.2, "l_hip"))),
    PoseCase(
        "a shoulder NaN with confidence",
        (coords(np.nan, "r_shoulder"),),
        (True, False),
        hip_center=YES,
    ),
    PoseCase("r_knee at (0, 0)", (coords(0.0, "r_knee"),), at_origin=True),
    PoseCase(
        "neck at (0, 0)",
        (coords(0.0, "neck"),),
        at_origin=True,
        hip_center=YES,
        without_confidence=NOT,
    ),
    PoseCase("r_knee at x = 0 only", (coords(0.0, "r_knee", axis=0),)),
    PoseCase("infinite coordinate", (coords(np.inf, "r_knee"),), rejected=True),
    PoseCase(
        "infinite coordinate outside the stable ones", (coords(-np.inf, "nose"),), rejected=True
    ),  # fmt: skip
    PoseCase("infinite confidence", (conf(np.inf, "r_hip"),), rejected=True, needs_confidence=True),
]


def case_pose(case, layout, *, confidence=True):
    """The flat raw row of ``case`` in ``layout`` (x, y[, c] per keypoint)."""
    cube = base_pose(layout)
    for edit in case.edits:
        edit(cube, get_layout(layout))
    if not confidence:
        xy = cube[:, :2].copy()
        xy[missing_mask(cube[:, 2])] = np.nan
        return xy.ravel()
    return cube.ravel()


def expected_normalizable(case, layout, scale="yrange", center="neck", *, confidence=True):
    """Whether ``case`` can be normalized in ``layout`` with the normalizer's
    ``scale`` and ``center``, given poses with or without ``confidence``."""
    derived = get_layout(layout).neck_from is not None
    normalizable = case.normalizable
    if not confidence and case.without_confidence is not None:
        normalizable = case.without_confidence
    ok = normalizable if center == "neck" else case.hip_center or normalizable
    return ok[derived] and (scale != "body" or case.body_segment)


#: the box around :func:`base_pose` (``ytl``, ``ybr``), and box edge cases:
#: (name, ytl, ybr, normalizable with scale="box")
BOX = (30.0, 390.0)
BOX_CASES = [
    ("box of zero height", 200.0, 200.0, False),
    ("box NaN", np.nan, 390.0, False),
    ("box upside down", 390.0, 30.0, False),
    ("box much taller than the pose", 0.0, 2000.0, True),
]


def with_box(rows, layout, *, confidence=True, boxes=None):
    """``rows`` as a pose table with ``xtl, ytl, xbr, ybr`` columns (box
    ``BOX`` unless ``boxes`` gives ``(ytl, ybr)`` per row)."""
    import pandas as pd

    from skcross import keypoint_columns

    frame = pd.DataFrame(rows, columns=keypoint_columns(layout, confidence=confidence))
    ytl, ybr = np.transpose(boxes) if boxes is not None else BOX
    return frame.assign(xtl=200.0, ytl=ytl, xbr=400.0, ybr=ybr)
