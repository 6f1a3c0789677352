"""``skcross predict --smooth --smoother track``: the built-in track model."""

import numpy as np
import pandas as pd

from skcross import keypoint_columns
from skcross.cli import main
from skcross.datasets import make_crossing_poses
from skcross.pose._input import read_keypoints
from skcross.pose._layouts import layout_columns
from skcross.tracking import load_track_model

PROBA = ["p_C", "p_NC", "p_LONG"]
COCO18 = layout_columns("coco18")


def _poses(n=40, boxes=False):
    X, _, _ = make_crossing_poses(n, as_frame=False, random_state=4)
    table = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    table.insert(0, "frame", np.tile(np.arange(n // 2), 2))
    table.insert(0, "track", np.repeat([7, 3], n // 2))
    if boxes:
        boxes = read_keypoints(table, COCO18).boxes()
        table[["xtl", "ytl", "xbr", "ybr"]] = boxes + [-5, -5, 5, 5]
    return table


def _predict(table, tmp_path, *options):
    src = tmp_path / "poses.csv"
    table.to_csv(src, index=False)
    out = tmp_path / f"states{len(options)}.csv"
    assert main(["predict", str(src), "--out", str(out), "--quiet", *options]) == 0
    return pd.read_csv(out)


def _expected(result, boxes):
    model = load_track_model()
    rows = result[["track", "frame", *PROBA]].assign(
        **dict(zip(["xtl", "ytl", "xbr", "ybr"], boxes.T, strict=True))
    )
    proba = model.predict_proba(rows)
    return proba[:, [list(model.classes_).index(c) for c in ["C", "NC", "LONG"]]]


def test_smoother_track_uses_the_track_model_with_the_table_boxes(tmp_path):
    table = _poses(boxes=True)
    result = _predict(table, tmp_path, "--smooth", "--smoother", "track")
    smoothed = result[[f"{p}_smoothed" for p in PROBA]].to_numpy()
    expected = _expected(result, table[["xtl", "ytl", "xbr", "ybr"]].to_numpy())
    np.testing.assert_allclose(smoothed, expected, rtol=1e-6)
    hmm = _predict(table, tmp_path, "--smooth")  # the default: CrossingStateFilter
    assert not np.allclose(hmm[[f"{p}_smoothed" for p in PROBA]], smoothed)


def test_without_box_columns_the_keypoints_box_is_the_box(tmp_path):
    table = _poses()
    result = _predict(table, tmp_path, "--smooth", "--smoother", "track")
    smoothed = result[[f"{p}_smoothed" for p in PROBA]].to_numpy()
    np.testing.assert_allclose(
        smoothed, _expected(result, read_keypoints(table, COCO18).boxes()), rtol=1e-6
    )
    assert result["state_smoothed"].notna().all()


def test_a_model_without_the_three_classes_is_told_to_use_the_hmm(tmp_path, capsys):
    import skcross
    from skcross import make_logreg_baseline

    X, y, _ = make_crossing_poses(60, as_frame=False, random_state=0)
    two = np.isin(y, ["C", "NC"])
    path = skcross.save_model(make_logreg_baseline("coco18").fit(X[two], y[two]), tmp_path / "m")
    src = tmp_path / "poses.csv"
    _poses().to_csv(src, index=False)
    args = ["predict", str(src), "--out", str(tmp_path / "o.csv"), "--model", str(path)]
    assert main([*args, "--smooth", "--smoother", "track"]) == 2
    assert "use --smoother hmm" in capsys.readouterr().err
    assert main([*args, "--smooth"]) == 0


def test_smoothed_output_says_the_evidence_age_and_the_track_models_decision(tmp_path):
    table = _poses(boxes=True)
    table.loc[[3, 4, 5, 25], [c for c in table.columns if c.endswith("_c")]] = 0.0  # no pose
    result = _predict(table, tmp_path, "--smooth", "--smoother", "track")
    model = load_track_model()
    rows = result[["track", "frame", *PROBA]].assign(
        **{c: table[c].to_numpy() for c in ["xtl", "ytl", "xbr", "ybr"]}
    )
    rows.loc[~result["usable"].to_numpy(), PROBA] = np.nan  # no evidence
    np.testing.assert_array_equal(result["evidence_age"], model.evidence_age(rows))
    assert result["evidence_age"].max() >= 1
    expected = pd.Series(model.predict(rows)).fillna("none")
    assert (result["state_smoothed"].fillna("none") == expected).all()
    hmm = _predict(table, tmp_path, "--smooth")  # the HMM's rows have the same ages
    np.testing.assert_array_equal(hmm["evidence_age"], result["evidence_age"])
