"""Every backend on the shared edge-case table, for every layout.

The pipeline, the compiled predictor (batch and one-pose paths) and the ONNX
graph must agree within 1e-6 on each case of ``pose_cases.CASES``, and all
must say the same about which poses can be normalized.
"""

import warnings

import numpy as np
import onnxruntime as ort
import pytest

from skcross import available_layouts, compile_pipeline, export_onnx

from pose_cases import CASES, case_pose, expected_normalizable, fit_pipeline, make_raw_poses

pytestmark = pytest.mark.filterwarnings("ignore::skcross.InvalidPoseWarning")

CONFIGS = [
    (layout, confidence, min_confidence)
    for layout in available_layouts()
    for confidence, min_confidence in ((True, None), (True, 0.4), (False, None))
]


@pytest.fixture(scope="module", params=CONFIGS, ids=lambda c: f"{c[0]}-conf{c[1]}-min{c[2]}")
def fitted(request):
    layout, confidence, min_confidence = request.param
    X, y = make_raw_poses(150, layout, confidence=confidence, seed=5)
    pipe = fit_pipeline(X, y, layout=layout, min_confidence=min_confidence)
    model = export_onnx(pipe, input_dtype="float64")
    session = ort.InferenceSession(model.SerializeToString())
    return request.param, pipe, compile_pipeline(pipe), session


def _cases(confidence, rejected):
    return [
        case
        for case in CASES
        if case.rejected == rejected and (confidence or not case.needs_confidence)
    ]


def test_backends_agree_on_every_case(fitted):
    (layout, confidence, _), pipe, fast, session = fitted
    cases = _cases(confidence, rejected=False)
    X = np.vstack([case_pose(case, layout, confidence=confidence) for case in cases])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = pipe.predict_proba(X)
        features = pipe[:-1].transform(X)
        normalizable = ~np.isnan(pipe[:2].transform(X)).all(axis=1)
        batch = fast.predict_proba(X)
        one_by_one = np.vstack([fast.predict_proba(row) for row in X])
        one_features = np.vstack([fast.transform(row) for row in X])
        labels, onnx_proba, onnx_ok = session.run(None, {"poses": X})
    names = [case.name for case in cases]
    want = [expected_normalizable(case, layout) for case in cases]
    assert dict(zip(names, normalizable.tolist(), strict=True)) == dict(
        zip(names, want, strict=True)
    )
    np.testing.assert_array_equal(onnx_ok, normalizable)
    # the one-pose path repeats the batch rules with Python floats: same bits
    np.testing.assert_array_equal(one_features, fast.transform(X))
    np.testing.assert_allclose(fast.transform(X), features, rtol=1e-12, atol=1e-12)
    for name, got in (("compiled batch", batch), ("compiled one pose", one_by_one),
                      ("onnx", onnx_proba)):  # fmt: skip
        bad = np.abs(got - expected).max(axis=1) > 1e-6
        assert not bad.any(), (name, [n for n, b in zip(names, bad, strict=True) if b])
    np.testing.assert_array_equal(labels.astype(str), pipe.predict(X).astype(str))


def test_invalid_poses_raise_in_every_python_backend(fitted):
    (layout, confidence, _), pipe, _, _ = fitted
    strict_pipe = pipe.set_params(normalize__on_invalid="raise")
    strict = compile_pipeline(strict_pipe)
    try:
        for case in _cases(confidence, rejected=False):
            row = case_pose(case, layout, confidence=confidence)
            raises = not expected_normalizable(case, layout)
            for _name, predict in (("pipeline", strict_pipe.predict), ("compiled batch",
                                  lambda X: strict.predict(np.vstack([X, X]))),
                                  ("compiled one pose", strict.predict)):  # fmt: skip
                if raises:
                    with pytest.raises(ValueError, match="cannot be normalized"):
                        predict(row[None, :])
                else:
                    predict(row[None, :])
    finally:
        pipe.set_params(normalize__on_invalid="nan")


def test_rejected_cases_raise_in_every_python_backend(fitted):
    (layout, confidence, _), pipe, fast, _ = fitted
    for case in _cases(confidence, rejected=True):
        row = case_pose(case, layout, confidence=confidence)
        with pytest.raises(ValueError, match="infinity"):
            pipe.predict(row[None, :])
        with pytest.raises(ValueError, match="infinity"):
            fast.predict(row)
        with pytest.raises(ValueError, match="infinity"):
            fast.predict(np.vstack([row, row]))
