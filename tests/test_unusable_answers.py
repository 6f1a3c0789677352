"""An unusable pose gets one answer everywhere: the model's label, flagged as not
usable, in predict, predict_proba, the compiled predictor, ONNX and the CLI, with one
warning per call that says exactly that."""

import warnings

import numpy as np
import pandas as pd
import pytest

from skcross import InvalidPoseWarning, export_onnx, load_model, usable_mask
from skcross.cli import main
from skcross.datasets import make_crossing_poses
from skcross.pose._invalid import NAN_ROWS_NOTE

PROBA = ["p_C", "p_NC", "p_LONG"]


@pytest.fixture(scope="module")
def table():
    """Ten COCO-18 poses of one track; the third has no neck, shoulders or hips."""
    poses = make_crossing_poses(10, random_state=3, as_frame=True).data
    gone = [f"{kp}_{a}" for kp in ("neck", "r_shoulder", "l_shoulder", "r_hip", "l_hip")
            for a in "xyc"]  # fmt: skip
    poses.loc[2, gone] = np.nan
    return poses


def _one_warning(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = call()
    said = [w for w in caught if issubclass(w.category, InvalidPoseWarning)]
    assert len(said) == 1, [str(w.message) for w in said]
    assert str(said[0].message).endswith(NAN_ROWS_NOTE)
    assert "at row(s) 2." in str(said[0].message)
    return result


def test_every_backend_gives_the_same_label_and_says_it_is_not_usable(table, tmp_path):
    pipe, fast = load_model(kind="pipeline"), load_model()
    assert usable_mask(pipe, table).tolist() == [True, True, False] + [True] * 7
    assert (fast.usable_mask(table) == usable_mask(pipe, table)).all()
    labels = _one_warning(lambda: pipe.predict(table))  # once per call, not per step
    proba = _one_warning(lambda: pipe.predict_proba(table))
    assert labels[2] in pipe.classes_ and np.isfinite(proba[2]).all()
    assert (_one_warning(lambda: fast.predict(table)) == labels).all()
    np.testing.assert_allclose(_one_warning(lambda: fast.predict_proba(table)), proba, atol=1e-6)

    ort = pytest.importorskip("onnxruntime")
    graph = export_onnx(pipe).SerializeToString()
    assert export_onnx(fast).SerializeToString() == graph  # load_model()'s predictor exports
    session = ort.InferenceSession(graph)
    X = table[list(pipe.feature_names_in_)].to_numpy(np.float32)
    label, onnx_proba, normalizable = session.run(None, {"poses": X})
    assert (
        label.tolist() == labels.tolist()
        and normalizable.tolist() == usable_mask(pipe, table).tolist()
    )
    np.testing.assert_allclose(onnx_proba, proba, atol=1e-5)

    src = tmp_path / "poses.csv"
    table.assign(video="v", frame=range(len(table)), track=0).to_csv(src, index=False)
    out = tmp_path / "states.csv"
    assert main(["predict", str(src), "--out", str(out), "--quiet"]) == 0
    cli = pd.read_csv(out)
    assert cli["state"].tolist() == labels.tolist()
    assert cli["usable"].tolist() == usable_mask(pipe, table).tolist()
    order = [list(pipe.classes_).index(c) for c in ("C", "NC", "LONG")]
    np.testing.assert_allclose(cli[PROBA].to_numpy(), proba[:, order], atol=1e-6)


def test_the_filter_takes_no_evidence_from_an_unusable_pose(table, tmp_path):
    src = tmp_path / "poses.csv"
    table.assign(video="v", frame=range(len(table)), track=0).to_csv(src, index=False)
    out = tmp_path / "states.csv"
    args = ["predict", str(src), "--out", str(out), "--quiet", "--smooth", "--smoother", "hmm"]
    assert main(args) == 0
    smoothed = pd.read_csv(out)[[f"{c}_smoothed" for c in PROBA]].to_numpy()
    from skcross.tracking import CrossingStateFilter

    pipe = load_model()
    proba = pipe.predict_proba(table)
    proba[2] = np.nan  # no evidence: the belief carries over
    expected = CrossingStateFilter(classes=list(pipe.classes_)).filter(proba, tracks=[0] * 10)
    order = [list(pipe.classes_).index(c) for c in ("C", "NC", "LONG")]
    np.testing.assert_allclose(smoothed, expected[:, order], atol=1e-6)
