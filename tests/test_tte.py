"""TTE test logic on hand-built label / prediction sequences with known answers."""

import numpy as np
import pandas as pd
import pytest
from sklearn.tree import DecisionTreeClassifier

from skcross.metrics import find_transitions, response_frame, tte_report


def runs(*pairs):
    """["NC", "NC", "C", ...] from ("NC", 2), ("C", 1), ..."""
    return [state for state, n in pairs for _ in range(n)]


def sequence(ped_id, labels, predictions=None, start=0):
    frames = pd.DataFrame(
        {"ped_id": ped_id, "frame": np.arange(start, start + len(labels)), "label": labels}
    )
    frames["pred"] = labels if predictions is None else predictions
    return frames


def predicted_from(labels, ttef, rf, new_state, old_state):
    """Predictions equal to the old state until ``ttef + rf``, new state after."""
    preds = list(labels)
    at = ttef + rf
    for i in range(min(at, ttef), max(at, ttef)):
        preds[i] = old_state if i >= ttef else new_state
    return preds


# NC for 10 frames, then C for 40: TTEF at row 10
LABELS = runs(("NC", 10), ("C", 40))


@pytest.mark.parametrize("rf", [0, -3, -5, 4, 15, 19, 22, 30])
def test_known_response_frame(rf):
    preds = predicted_from(LABELS, 10, rf, "C", "NC")
    report = tte_report(None, sequence(1, LABELS, preds), predictions="pred")
    row = report.transitions.iloc[0]
    assert row["rf"] == rf
    assert row["crt"] == pytest.approx(rf / 30)
    assert row["within"] == (rf <= 15)
    assert row["late"] == (rf > 15)
    assert row["before_ttef"] == (rf < 0)
    assert row["responded"] and not row["censored"]
    summary = report.summary()
    assert (summary["n_within"], summary["n_late"]) == ((1, 0) if rf <= 15 else (0, 1))


def test_response_run_started_before_the_window_counts_from_minus_before():
    preds = runs(("NC", 3), ("C", 47))  # new state predicted from offset -7
    report = tte_report(None, sequence(1, LABELS, preds), predictions="pred")
    assert report.transitions.at[0, "rf"] == -5


def test_interrupted_run_is_not_a_confident_estimation():
    # 8 correct, one wrong, then correct: the CE starts after the slip
    preds = runs(("NC", 10), ("C", 8), ("NC", 1), ("C", 31))
    report = tte_report(None, sequence(1, LABELS, preds), predictions="pred")
    assert report.transitions.at[0, "rf"] == 9
    # min_correct=8 is satisfied by the first stretch
    report = tte_report(None, sequence(1, LABELS, preds), predictions="pred", min_correct=8)
    assert report.transitions.at[0, "rf"] == 0


def test_never_responding_and_horizon():
    preds = runs(("NC", 50))
    report = tte_report(None, sequence(1, LABELS, preds), predictions="pred")
    row = report.transitions.iloc[0]
    assert pd.isna(row["rf"]) and pd.isna(row["crt"])
    assert not row["responded"] and not row["within"] and not row["late"]
    assert not row["censored"]  # 40 new-state frames >= horizon + min_correct
    # a response starting at offset 31 is past the default horizon of 30
    late = predicted_from(LABELS, 10, 31, "C", "NC")
    report = tte_report(None, sequence(1, LABELS, late), predictions="pred")
    assert pd.isna(report.transitions.at[0, "rf"])
    report = tte_report(None, sequence(1, LABELS, late), predictions="pred", horizon=31)
    assert report.transitions.at[0, "rf"] == 31


def test_predictions_are_read_only_while_the_new_state_lasts():
    # C holds 20 frames, then NC again; predictions of C from offset 14 run on into the
    # NC frames, but only 6 of them are correct
    labels = runs(("NC", 10), ("C", 20), ("NC", 20))
    preds = runs(("NC", 24), ("C", 26))
    report = tte_report(None, sequence(1, labels, preds), predictions="pred")
    first = report.transitions.iloc[0]
    assert pd.isna(first["rf"])
    assert first["censored"]  # the new state ended before horizon + min_correct
    assert first["last_offset"] == 19


def test_response_frame_function():
    preds = ["NC"] * 2 + ["C"] * 18
    assert response_frame(preds, "C") == -3
    assert response_frame(preds, "C", before=0) == 2
    assert response_frame(preds, "NC") is None
    assert response_frame(["C"] * 8, "C") is None  # too short for a CE
    assert response_frame(["NC"] * 10 + ["C"] * 9, "C", horizon=4) is None
    assert response_frame(["NC"] * 10 + ["C"] * 9, "C", horizon=5) == 5


def test_skip_rules_are_counted_not_dropped():
    frames = pd.concat(
        [
            sequence(1, runs(("NC", 5), ("C", 15))),  # exactly enough context
            sequence(2, runs(("NC", 4), ("C", 20))),  # short before
            sequence(3, runs(("NC", 10), ("LONG", 14))),  # short after
            sequence(4, runs(("LONG", 3), ("C", 3))),  # both
        ]
    )
    table = find_transitions(frames)
    assert table["ped_id"].tolist() == [1, 2, 3, 4]
    assert table["skip_reason"].tolist() == [
        "",
        "short_before",
        "short_after",
        "short_before+short_after",
    ]
    assert table["evaluated"].tolist() == [True, False, False, False]
    assert table["n_before"].tolist() == [5, 4, 10, 3]
    assert table["n_after"].tolist() == [15, 20, 14, 3]
    summary = tte_report(None, frames, predictions="pred").summary()
    assert summary["n_transitions"] == 4
    assert summary["n_sequences"] == 1 and summary["n_skipped"] == 3
    assert summary["skipped"] == {"short_before": 2, "short_after": 2}
    # smaller windows admit more transitions
    assert find_transitions(frames, before=3, after=3)["evaluated"].all()


def test_a_missing_frame_breaks_the_context():
    frames = sequence(1, runs(("NC", 20), ("C", 20)))
    table = find_transitions(frames.drop(index=[17]))  # frame 17 of the NC run missing
    assert table.at[0, "n_before"] == 2 and table.at[0, "skip_reason"] == "short_before"
    table = find_transitions(frames.drop(index=[19]))  # the frame right before the TTEF
    assert table.at[0, "n_before"] == 0
    table = find_transitions(frames.drop(index=[30]))  # inside the C run
    assert table.at[0, "n_after"] == 10 and table.at[0, "skip_reason"] == "short_after"


def test_several_pedestrian_columns_and_any_row_order():
    a = sequence(7, LABELS, predicted_from(LABELS, 10, -2, "C", "NC")).assign(video="v1")
    b = sequence(7, LABELS, predicted_from(LABELS, 10, 6, "C", "NC")).assign(video="v2")
    frames = pd.concat([a, b]).sample(frac=1.0, random_state=0)
    # one pedestrian id in two videos: by ped_id alone the rows collide
    with pytest.raises(ValueError, match="repeat a"):
        find_transitions(frames)
    report = tte_report(None, frames, predictions="pred", by=["video", "ped_id"])
    table = report.transitions
    assert table[["video", "ped_id"]].values.tolist() == [["v1", 7], ["v2", 7]]
    assert table["rf"].tolist() == [-2, 6]
    # an array of predictions is taken in the order of the rows given
    given = frames["pred"].to_numpy()
    report = tte_report(None, frames, predictions=given, by=["video", "ped_id"])
    assert report.transitions["rf"].tolist() == [-2, 6]


def test_crt_and_summary_arithmetic():
    rfs = [-3, 0, 4, 19, None]
    parts = []
    for ped, rf in enumerate(rfs):
        preds = runs(("NC", 50)) if rf is None else predicted_from(LABELS, 10, rf, "C", "NC")
        parts.append(sequence(ped, LABELS, preds))
    frames = pd.concat(parts)
    report = tte_report(None, frames, predictions="pred", fps=10)
    assert report.transitions["crt"].tolist()[:4] == pytest.approx([-0.3, 0.0, 0.4, 1.9])
    s = report.summary()
    assert (s["n_sequences"], s["n_within"], s["n_late"], s["n_no_response"]) == (5, 3, 1, 1)
    assert s["n_before_ttef"] == 1 and s["late_rf"] == [19]
    assert s["rf_mean"] == pytest.approx(1 / 3) and s["rf_median"] == 0
    assert s["crt_mean"] == pytest.approx(1 / 30) and s["crt_median"] == 0
    assert s["rf_mean_all"] == pytest.approx(5.0) and s["crt_mean_all"] == pytest.approx(0.5)
    assert (s["rf_min"], s["rf_max"]) == (-3, 19)
    assert (s["crt_min"], s["crt_max"]) == pytest.approx((-0.3, 1.9))
    text = report.to_text()
    assert "CE within 15 frames of the TTEF: 3 / 5" in text
    assert "RF 19" in text and "RF range [-3, 19]" in text
    by = report.by_transition()
    assert by.loc[("NC", "C"), "n_within"] == 3 and by.loc[("NC", "C"), "n_no_response"] == 1


def test_window_offsets_and_predictions():
    preds = predicted_from(LABELS, 10, 2, "C", "NC")
    report = tte_report(None, sequence(1, LABELS, preds), predictions="pred")
    window = report.window(0)
    assert window["offset"].iloc[0] == -5 and window["offset"].iloc[-1] == 38
    assert (window["predicted"].to_numpy() == window["pred"].to_numpy()).all()


def test_estimator_predicts_on_its_feature_columns():
    frames = sequence(1, LABELS)
    frames["neck_x"] = np.where(frames["pred"] == "C", 1.0, -1.0)
    frames.loc[10:13, "neck_x"] = -1.0  # the model will answer C from offset 4
    frames["neck_y"] = 0.0
    train = pd.DataFrame({"neck_x": [-1.0, 1.0], "neck_y": [0.0, 0.0]})
    model = DecisionTreeClassifier().fit(train, ["NC", "C"])
    report = tte_report(model, frames)
    assert report.transitions.at[0, "rf"] == 4
    assert (report.predictions[:10] == "NC").all()


def test_bad_input_is_named():
    frames = sequence(1, LABELS)
    with pytest.raises(ValueError, match="either a fitted estimator or predictions"):
        tte_report(None, frames)
    with pytest.raises(ValueError, match="not both"):
        tte_report(DecisionTreeClassifier(), frames, predictions="pred")
    with pytest.raises(ValueError, match="no column 'ped'"):
        find_transitions(frames, by="ped")
    with pytest.raises(ValueError, match="shape"):
        tte_report(None, frames, predictions=["C"] * 3)
    with pytest.raises(ValueError, match="not a column"):
        tte_report(None, frames, predictions="nope")
    with pytest.raises(ValueError, match="no prediction"):
        gap = frames.assign(pred=lambda d: d["pred"].where(d["frame"] != 3))
        tte_report(None, gap, predictions="pred")
    with pytest.raises(ValueError, match="horizon=10 must be at least after=15"):
        tte_report(None, frames, predictions="pred", horizon=10)
    with pytest.raises(ValueError, match="'label' has 1 missing"):
        find_transitions(frames.assign(label=lambda d: d["label"].where(d["frame"] != 3)))
    with pytest.raises(ValueError, match="integer frame numbers"):
        find_transitions(frames.assign(frame=frames["frame"] + 0.5))
    with pytest.raises(ValueError, match="before"):
        find_transitions(frames, before=-1)
    with pytest.raises(ValueError, match="neck_x"):
        model = DecisionTreeClassifier().fit(pd.DataFrame({"neck_x": [0, 1]}), ["C", "NC"])
        tte_report(model, frames)


def test_a_table_without_state_changes_gives_an_empty_report():
    frames = sequence("a", ["C"] * 30)
    report = tte_report(None, frames, predictions="pred")
    assert len(report.transitions) == 0
    s = report.summary()
    assert (s["n_transitions"], s["n_sequences"], s["n_skipped"]) == (0, 0, 0)
    assert np.isnan(s["rf_mean"]) and s["skipped"] == {"short_before": 0, "short_after": 0}
    assert "TTE test: 0 sequences" in report.to_text()
    assert report.by_transition().empty
