"""`skcross tte` on given tables, models and the synthetic default."""

import pickle

import pandas as pd
import pytest
from sklearn.linear_model import LogisticRegression

from skcross import load_model, read_model_metadata, save_model
from skcross.cli import main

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
    csv, model_path = tmp_path / "frames.csv", tmp_path / "model.skcross"
    tte_frames([5, 1]).to_csv(csv, index=False)
    model = LogisticRegression().fit(pd.DataFrame({"neck_x": [-1.0, 1.0]}), ["NC", "C"])
    save_model(model, model_path)  # a model file, as skcross train writes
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


class _RunsCode:
    """Unpickling it opens (creates) a file: what loading a pickle can do."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (open, (str(self.path), "w"))


def test_cli_refuses_a_pickle_in_one_line_without_running_it(tmp_path, capsys):
    marker, model_path = tmp_path / "ran", tmp_path / "model.joblib"
    model_path.write_bytes(pickle.dumps(_RunsCode(marker)))
    code = main(["tte", "--quick", "--model", str(model_path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith(f"skcross tte: error: {model_path} is a pickle/joblib file")
    assert "skcross train or skcross.save_model" in err[-1]
    assert not marker.exists() and not (tmp_path / "out").exists()
    assert not any("synthetic sequences" in line for line in err)  # refused before any work


def test_cli_save_model_writes_a_model_file_that_tte_and_load_model_read(
    tmp_path, capsys, monkeypatch
):
    import skcross.cli._tte as tte_cli

    monkeypatch.setattr(tte_cli, "_QUICK_MLP", {"hidden_layer_sizes": (16,), "max_epochs": 2})
    saved = tmp_path / "models" / "tte.skcross"
    argv = ["tte", "--quick", "--n-pedestrians", "5", "--threads", "1"]
    assert main([*argv, "--save-model", str(saved), "--out", str(tmp_path / "a")]) == 0
    assert [p.name for p in saved.parent.iterdir()] == ["tte.skcross"]  # no temporary left
    meta = read_model_metadata(saved)
    assert meta["recipe"]["command"] == "skcross tte" and meta["classes"] == ["C", "LONG", "NC"]
    steps = load_model(saved, kind="pipeline").named_steps
    assert list(steps) == ["select", "normalize", "impute", "mlp"]
    assert main([*argv, "--model", str(saved), "--out", str(tmp_path / "b")]) == 0
    first, second = (pd.read_csv(tmp_path / d / "tte_transitions.csv") for d in "ab")
    pd.testing.assert_frame_equal(first, second)  # the loaded model answers as the trained one


def test_cli_any_version_needs_a_model_file(tmp_path, capsys):
    assert main(["tte", "--any-version", "--out", str(tmp_path / "out")]) == 2
    assert "skcross tte: error: --any-version is for --model FILE" in capsys.readouterr().err


@pytest.fixture(scope="module")
def body25_model(tmp_path_factory):
    from skcross import make_logreg_baseline
    from skcross.datasets import load_synthetic

    X, y, _ = load_synthetic(estimator="clean", layout="body25")
    path = tmp_path_factory.mktemp("models") / "b25.skcross"
    save_model(make_logreg_baseline("body25").fit(X, y), path)
    return path


def test_cli_brings_the_poses_to_the_models_layout_as_predict_does(body25_model, tmp_path, capsys):
    argv = ["tte", "--quick", "--n-pedestrians", "5", "--model", str(body25_model)]
    # the synthetic sequences are made in the model's layout
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert "5 pedestrians" in capsys.readouterr().err
    # --data in a layout with more keypoints than the model's is converted to it
    from skcross.datasets import make_crossing_sequences

    halpe = tmp_path / "halpe26.csv"
    make_crossing_sequences(5, layout="halpe26", random_state=1).to_csv(halpe, index=False)
    assert main([*argv, "--data", str(halpe), "--out", str(tmp_path / "b")]) == 0
    assert "converted the halpe26 poses to the model's body25 layout" in capsys.readouterr().err
    # COCO-18 has no feet, which the model does not read: converted too, as predict does
    assert main([*argv, "--layout", "coco18", "--out", str(tmp_path / "c")]) == 0
    assert "converted the coco18 poses to the model's body25 layout" in capsys.readouterr().err


def test_cli_layout_is_one_of_the_known_layouts(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["tte", "--layout", "body_25", "--out", str(tmp_path / "out")])
    assert info.value.code == 2
    assert "invalid choice: 'body_25' (choose from" in capsys.readouterr().err
