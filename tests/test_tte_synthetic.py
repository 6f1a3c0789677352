"""The TTE test end to end: a trained paper pipeline on synthetic sequences."""

import pandas as pd
import pytest
import torch

from skcross import make_paper_pipeline
from skcross.cli import main
from skcross.datasets import load_synthetic, make_crossing_sequences
from skcross.metrics import tte_report


@pytest.fixture
def one_torch_thread():
    # a busy 2-core machine trains a small MLP far faster on one thread
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


def test_trained_pipeline_follows_most_state_changes(one_torch_thread):
    # the paper trained on complete poses and tested on complete tracks
    X, y, _ = load_synthetic(estimator="clean")
    model = make_paper_pipeline(hidden_layer_sizes=(256, 256), max_epochs=50, random_state=0).fit(
        X, y
    )
    # 12 tracks of each kind of change, long enough to see late responses
    frames = make_crossing_sequences(60, frames_after=30 + 9, random_state=1)
    report = tte_report(model, frames)
    s = report.summary()
    assert s["n_sequences"] == 60 and s["n_skipped"] == 0
    # the paper's classifier answered 87 of 87 (85 within 15 frames); "most" here is 3 in 4,
    # and 2 in 3 within 15 frames (seeds 0, 1, 2 measured 40, 40, 44 of 60 within)
    assert s["n_within"] + s["n_late"] >= 0.75 * s["n_sequences"]
    assert s["n_within"] >= 0.65 * s["n_sequences"]
    assert -5 <= s["rf_median"] <= 15


def test_cli_quick_trains_and_runs_on_synthetic_sequences(tmp_path, capsys):
    assert main(["tte", "--quick", "--n-pedestrians", "10", "--out", str(tmp_path)]) == 0
    assert "TTE test: 10 sequences" in capsys.readouterr().out
    written = pd.read_csv(tmp_path / "tte_transitions.csv")
    assert len(written) == 10 and written["evaluated"].all()
    assert {"rf", "crt", "within", "late", "before_ttef"} <= set(written.columns)
    for png in ("tte_rf_histogram.png", "tte_sequence.png"):
        assert (tmp_path / png).stat().st_size > 10_000
