"""`skcross tte` on given tables, models and the synthetic default."""

import joblib
import pandas as pd
import pytest
from sklearn.tree import DecisionTreeClassifier

from skcross._cli import main

from helpers import tte_frames


def test_cli_with_given_predictions(tmp_path, capsys):
    csv = tmp_path / "frames.csv"
    tte_frames([-2, 0, 3, 18]).to_csv(csv, index=False)
    out = tmp_path / "out"
    code = main(
        [
            "tte",
            "--data",
            str(csv),
            "--predictions",
            "pred",
            "--by",
            "video,ped_id",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "CE within 15 frames of the TTEF: 3 / 4" in printed and "RF 18" in printed
    written = pd.read_csv(out / "tte_transitions.csv")
    assert written[["video", "ped_id", "rf"]].values.tolist() == [
        ["video_0000", 0, -2],
        ["video_0000", 1, 3],
        ["video_0001", 0, 0],
        ["video_0001", 1, 18],
    ]
    assert (out / "tte_summary.txt").read_text().startswith("TTE test: 4 sequences")
    for png in ("tte_rf_histogram.png", "tte_sequence.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"


def test_cli_with_a_saved_model(tmp_path, capsys):
    csv, model_path = tmp_path / "frames.csv", tmp_path / "model.joblib"
    tte_frames([5, 1]).to_csv(csv, index=False)
    model = DecisionTreeClassifier().fit(pd.DataFrame({"neck_x": [-1.0, 1.0]}), ["NC", "C"])
    joblib.dump(model, model_path)
    code = main(
        [
            "tte",
            "--data",
            str(csv),
            "--model",
            str(model_path),
            "--by",
            "video,ped_id",
            "--min-correct",
            "20",
            "--fps",
            "10",
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert code == 0
    written = pd.read_csv(tmp_path / "out" / "tte_transitions.csv")
    assert written["rf"].tolist() == [5, 1]
    assert written["crt"].tolist() == pytest.approx([0.5, 0.1])


def test_cli_refuses_predictions_without_data(tmp_path, capsys):
    assert main(["tte", "--predictions", "pred", "--out", str(tmp_path)]) == 2
    assert "skcross tte: error: --predictions needs --data" in capsys.readouterr().err
