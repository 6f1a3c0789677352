"""Every backend on the shared edge-case table, for every layout.

The pipeline, the compiled predictor (batch and one-pose paths) and the ONNX
graph must agree within 1e-6 on each case of ``pose_cases.CASES``, and all
must say the same about which poses are usable (and so normalized).
"""

import re
import warnings

import numpy as np
import onnxruntime as ort
import pandas as pd
import pytest
from sklearn.base import clone

from skcross import (
    available_layouts,
    compile_pipeline,
    export_onnx,
    get_layout,
    keypoint_columns,
    usable_mask,
)
from skcross.pose._input import model_input, read_keypoints
from skcross.pose._layouts import layout_columns

from helpers import (
    BOX,
    BOX_CASES,
    CASES,
    case_pose,
    expected_normalizable,
    fit_indicator_pipeline,
    fit_pipeline,
    make_raw_poses,
    with_box,
)

pytestmark = pytest.mark.filterwarnings("ignore::skcross.InvalidPoseWarning")

#: (confidences in the input, min_confidence, normalizer's scale, center, the
#: MLP reads missing values itself instead of an impute step)
_VARIANTS = (
    (True, None, "yrange", "neck", False),
    (True, 0.4, "yrange", "neck", False),
    (False, None, "yrange", "neck", False),
    (True, None, "body", "neck", False),
    (True, 0.4, "yrange", "neck_or_hips", False),
    (False, None, "body", "neck_or_hips", False),
    (True, None, "body", "neck_or_hips", True),
    (False, None, "yrange", "neck", True),
    (True, None, "box", "neck", False),
    (False, 0.4, "box", "neck_or_hips", True),
)
CONFIGS = [(layout, *variant) for layout in available_layouts() for variant in _VARIANTS]


@pytest.fixture(scope="module", params=CONFIGS, ids=lambda c: "-".join(map(str, c)))
def fitted(request):
    layout, confidence, min_confidence, scale, center, indicator = request.param
    X, y = make_raw_poses(150, layout, confidence=confidence, seed=5)
    box = scale == "box"
    if box:  # boxes of random heights, some degenerate
        tops = np.random.RandomState(6).uniform(0, 100, len(X))
        heights = np.random.RandomState(7).choice([0.0, 150.0, 300.0], len(X))
        X = with_box(X, layout, confidence=confidence, boxes=np.c_[tops, tops + heights])
    if indicator:
        pipe = fit_indicator_pipeline(
            X, y, layout=layout, min_confidence=min_confidence, box=box, scale=scale, center=center
        )
    else:
        pipe = fit_pipeline(X, y, layout=layout, min_confidence=min_confidence)
        pipe.set_params(normalize__scale=scale, normalize__center=center, select__box=box)
        pipe.fit(X, y)
    model = export_onnx(pipe, input_dtype="float64")
    session = ort.InferenceSession(model.SerializeToString())
    return request.param, pipe, compile_pipeline(pipe), session


def _cases(confidence, rejected):
    return [
        case
        for case in CASES
        if case.rejected == rejected and (confidence or not case.needs_confidence)
    ]


def _inputs(fitted):
    """The non-rejected cases as the pipeline takes them, their numeric rows
    (the ONNX input), names and whether each can be normalized."""
    (layout, confidence, _, scale, center, _), pipe, _, _ = fitted
    cases = _cases(confidence, rejected=False)
    rows = np.vstack([case_pose(case, layout, confidence=confidence) for case in cases])
    names = [case.name for case in cases]
    want = [
        expected_normalizable(case, layout, scale, center, confidence=confidence) for case in cases
    ]
    if scale != "box":
        return rows, rows, names, want
    boxes = [BOX] * len(rows) + [(top, bottom) for _, top, bottom, _ in BOX_CASES]
    complete = case_pose(CASES[0], layout, confidence=confidence)
    rows = np.vstack([rows] + [complete] * len(BOX_CASES))
    names += [name for name, *_ in BOX_CASES]
    want += [ok for *_, ok in BOX_CASES]
    X = with_box(rows, layout, confidence=confidence, boxes=boxes)
    return X, X[pipe.feature_names_in_].to_numpy(), names, want


def test_backends_agree_on_every_case(fitted):
    pipe, fast, session = fitted[1:]
    X, rows, names, want = _inputs(fitted)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = pipe.predict_proba(X)
        features = pipe[:-1].transform(X)  # NaN left for an MLP that reads them
        normalizable = ~np.isnan(pipe[:2].transform(X)).all(axis=1)
        batch = fast.predict_proba(X)
        one_by_one = np.vstack([fast.predict_proba(row) for row in rows])
        one_features = np.vstack([fast.transform(row) for row in rows])
        labels, onnx_proba, onnx_ok = session.run(None, {"poses": rows})
    assert dict(zip(names, normalizable.tolist(), strict=True)) == dict(
        zip(names, want, strict=True)
    )
    np.testing.assert_array_equal(onnx_ok, normalizable)
    # the one-pose path repeats the batch rules with Python floats: same bits
    np.testing.assert_array_equal(one_features, fast.transform(rows))
    np.testing.assert_allclose(fast.transform(X), features, rtol=1e-12, atol=1e-12)
    assert not np.isnan(expected).any()
    for name, got in (("compiled batch", batch), ("compiled one pose", one_by_one),
                      ("onnx", onnx_proba)):  # fmt: skip
        bad = np.abs(got - expected).max(axis=1) > 1e-6
        assert not bad.any(), (name, [n for n, b in zip(names, bad, strict=True) if b])
    np.testing.assert_array_equal(labels.astype(str), pipe.predict(X).astype(str))


def test_invalid_poses_raise_in_every_python_backend(fitted):
    pipe = fitted[1]
    X, rows, names, want = _inputs(fitted)
    strict_pipe = pipe.set_params(normalize__on_invalid="raise")
    strict = compile_pipeline(strict_pipe)
    try:
        for i, ok in enumerate(want):
            row = X.iloc[i : i + 1] if hasattr(X, "iloc") else X[i : i + 1]
            one = rows[i]
            reasons = set()
            for predict in (
                strict_pipe.predict,
                lambda _, one=one: strict.predict(np.vstack([one, one])),
                lambda _, one=one: strict.predict(one),
            ):
                if not ok:
                    with pytest.raises(ValueError, match="cannot be normalized") as error:
                        predict(row)
                    # "... cannot be normalized -- 2 flat (...) -- at row(s) 0, 1."
                    reasons.add(re.search(r" -- \d+ (.*) -- ", str(error.value)).group(1))
                else:
                    predict(row)
            # every backend gives the same reason: the first rule the pose breaks
            assert len(reasons) == (0 if ok else 1), (names[i], reasons)
    finally:
        pipe.set_params(normalize__on_invalid="nan")


def test_rejected_cases_raise_in_every_python_backend(fitted):
    (layout, confidence, _, scale, *_), pipe, fast, _ = fitted
    for case in _cases(confidence, rejected=True):
        row = case_pose(case, layout, confidence=confidence)
        if scale == "box":
            frame = with_box(row[None, :], layout, confidence=confidence)
            row = frame[pipe.feature_names_in_].to_numpy()[0]
        else:
            frame = row[None, :]
        with pytest.raises(ValueError, match="infinity"):
            pipe.predict(frame)
        with pytest.raises(ValueError, match="infinity"):
            fast.predict(row)
        with pytest.raises(ValueError, match="infinity"):
            fast.predict(np.vstack([row, row]))


def test_usable_mask_is_the_same_everywhere(fitted):
    # one rule: the usable poses are exactly the ones the normalizer normalizes
    (layout, _, _, scale, center, _), pipe, fast, _ = fitted
    X, rows, names, want = _inputs(fitted)
    mask = usable_mask(pipe, X)
    np.testing.assert_array_equal(usable_mask(fast, X), mask)
    # the normalizer's own account, unfitted, of the selector's output
    stable = pipe.named_steps["select"].transform(X)
    reasons = clone(pipe.named_steps["normalize"]).unusable_reasons(stable)
    np.testing.assert_array_equal(reasons == 0, mask)
    np.testing.assert_array_equal(usable_mask(fast, rows), mask)
    assert dict(zip(names, mask.tolist(), strict=True)) == dict(zip(names, want, strict=True))
    if (scale, center) == ("yrange", "neck"):
        np.testing.assert_array_equal(usable_mask(layout, X), mask)


#: the setups whose model reads confidences only as present / missing
UNIT_CONFIDENCE_CONFIGS = [
    config for config in CONFIGS if config[1] and config[2] is None and config[3] != "box"
]


@pytest.mark.parametrize(
    "fitted", UNIT_CONFIDENCE_CONFIGS, indirect=True, ids=lambda c: "-".join(map(str, c))
)
def test_unit_confidences_read_every_case_as_its_confidences_do(fitted):
    """A model fitted with confidences, given the x, y of each case with confidence
    1 where present and 0 where NaN (what ``skcross predict`` fills in for a table
    without ``<kp>_c`` columns): every backend answers as for the case's own
    confidences, when no ``min_confidence`` reads their values."""
    (layout, *_), pipe, fast, session = fitted
    # a keypoint at (0, 0) with confidence 0.9 is present; without it, missing
    cases = [
        case
        for case in _cases(True, rejected=False)
        if not case.needs_confidence and not case.at_origin
    ]
    own = np.vstack([case_pose(case, layout) for case in cases])
    xy = pd.DataFrame(
        np.vstack([case_pose(case, layout, confidence=False) for case in cases]),
        columns=keypoint_columns(layout),
    )
    columns = keypoint_columns(layout, confidence=True)
    # the confidences skcross predict fills in
    rows, added = model_input(
        read_keypoints(xy, layout_columns(layout)), xy, None, len(columns), source="cases"
    )
    assert len(added) == get_layout(layout).n_keypoints
    filled = pd.DataFrame(rows, columns=columns)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = pipe.predict_proba(own)
        got = {
            "pipeline": pipe.predict_proba(rows),
            "compiled": fast.predict_proba(filled),
            "onnx": session.run(None, {"poses": rows})[1],
        }
    for name, proba in got.items():
        np.testing.assert_allclose(proba, expected, atol=1e-6, err_msg=name)


#: the setups whose model reads x, y alone (fitted without confidences)
XY_ONLY_CONFIGS = [config for config in CONFIGS if not config[1] and config[3] != "box"]


@pytest.mark.parametrize(
    "fitted", XY_ONLY_CONFIGS, indirect=True, ids=lambda c: "-".join(map(str, c))
)
def test_confidence_0_is_missing_for_a_model_without_confidences(fitted):
    """Each case as a DataFrame with its confidences, to a model fitted on x, y alone:
    a keypoint of confidence 0 (``neck_c = 0``) is missing, and a keypoint at (0, 0)
    whose confidence says present is present, as in every other path ("(0, 0) is
    missing wherever no confidence says otherwise"); every backend answers as for the
    case's x, y with NaN where it is missing, moved 10 px right and down so that no
    present keypoint lies at (0, 0) (the answers do not depend on where the pose is;
    what the ONNX graph, which takes the fitted columns only, is given)."""
    (layout, *_), pipe, fast, session = fitted
    cases = _cases(True, rejected=False)
    frame = pd.DataFrame(
        np.vstack([case_pose(case, layout) for case in cases]),
        columns=keypoint_columns(layout, confidence=True),
    )
    rows = np.vstack([case_pose(case, layout, confidence=False) for case in cases]) + 10.0
    assert any(case.at_origin for case in cases)
    names = [case.name for case in cases]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = pipe.predict_proba(rows)
        got = {
            "pipeline": pipe.predict_proba(frame),
            "compiled": fast.predict_proba(frame),
            "compiled one pose": np.vstack(
                [fast.predict_proba(frame.iloc[i]) for i in range(len(frame))]
            ),
            "onnx": session.run(None, {"poses": rows})[1],
        }
    for name, proba in got.items():
        bad = np.abs(proba - expected).max(axis=1) > 1e-6
        assert not bad.any(), (name, [n for n, b in zip(names, bad, strict=True) if b])
    # a table's confidences say what is missing (the x, y alone would read (0, 0) so)
    want = [expected_normalizable(case, layout, *fitted[0][3:5]) for case in cases]
    for model in (pipe, fast):
        assert usable_mask(model, frame).tolist() == want
