"""Ctrl-C during training is an interruption, not an early stop (issue 22).

skorch catches KeyboardInterrupt in its fit loop and returns as if training had
finished; PoseMLPClassifier.fit re-raises it and is left unfitted, so ``skcross
train`` / ``compare`` / ``tte`` exit 130 and keep their previous output byte for
byte, with no partial model and no figures. Tested with a skorch callback that
raises KeyboardInterrupt mid-fit, and with a real SIGINT to a subprocess.
"""

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.utils.validation import check_is_fitted

from skcross import PoseMLPClassifier
from skcross.cli import main
from skcross.estimators import _mlp

from helpers import write_poses_csv

HARNESS = Path(__file__).parent / "helpers" / "fit_interrupt_harness.py"
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def ctrl_c_at_epoch_2(monkeypatch):
    """A skorch callback of every MLP fit raises KeyboardInterrupt after epoch 2."""
    on_epoch_end = _mlp._StopOnNonFiniteLoss.on_epoch_end

    def interrupt(self, net, **kwargs):
        on_epoch_end(self, net, **kwargs)
        if len(net.history) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(_mlp._StopOnNonFiniteLoss, "on_epoch_end", interrupt)


def _toy(n=80):
    rng = np.random.RandomState(0)
    X = np.r_[rng.normal(-2, 1, (n // 2, 4)), rng.normal(2, 1, (n // 2, 4))]
    return X, np.array(["NC"] * (n // 2) + ["C"] * (n // 2))


def test_an_interrupted_fit_raises_and_is_no_fit(ctrl_c_at_epoch_2):
    X, y = _toy()
    clf = PoseMLPClassifier(hidden_layer_sizes=(8,), max_epochs=5, random_state=0)
    with pytest.raises(KeyboardInterrupt, match="after 1 of 5 epochs; the classifier is not"):
        clf.fit(X, y)
    with pytest.raises(NotFittedError):
        check_is_fitted(clf)


def test_an_interrupted_refit_forgets_the_earlier_fit(monkeypatch):
    X, y = _toy()
    clf = PoseMLPClassifier(hidden_layer_sizes=(8,), max_epochs=3, random_state=0).fit(X, y)
    check_is_fitted(clf)
    monkeypatch.setattr(_mlp._StopOnNonFiniteLoss, "on_epoch_end", _raise_interrupt)
    with pytest.raises(KeyboardInterrupt):
        clf.fit(X, y)
    assert not [key for key in vars(clf) if key.endswith("_") and not key.startswith("_")]


def _raise_interrupt(self, net, **kwargs):
    raise KeyboardInterrupt


def _digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _snapshot(folder):
    return {
        str(p.relative_to(folder)): _digest(p) for p in sorted(folder.rglob("*")) if p.is_file()
    }


TINY = ["--param", "hidden_layer_sizes=[8]", "--param", "max_epochs=4"]


def test_train_interrupted_exits_130_and_keeps_the_previous_model(tmp_path, capsys):
    data = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=10, poses_per_pedestrian=4)
    model = tmp_path / "model.skcross"
    assert main(["train", "--data", str(data), "--out", str(model), *TINY]) == 0
    metrics = tmp_path / "model.metrics.json"  # written beside the model
    before = _digest(model), _digest(metrics)
    capsys.readouterr()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_mlp._StopOnNonFiniteLoss, "on_epoch_end", _raise_interrupt)
        assert main(["train", "--data", str(data), "--out", str(model), *TINY]) == 130
    captured = capsys.readouterr()
    assert "interrupted; no partial output was kept" in captured.err
    assert "done" not in captured.err and "written to" not in captured.out
    assert (_digest(model), _digest(metrics)) == before
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["model.metrics.json", "model.skcross", "poses.csv"]


def test_compare_interrupted_reports_no_scores(tmp_path, capsys, ctrl_c_at_epoch_2):
    data = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=10, poses_per_pedestrian=4)
    out = tmp_path / "out"
    assert main(["compare", "--data", str(data), "--models", "mlp", "--folds", "2",
                 "--out", str(out)]) == 130  # fmt: skip
    captured = capsys.readouterr()
    assert "interrupted; no partial output was kept" in captured.err
    assert "Table I" not in captured.out and not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["poses.csv"]


def test_tte_interrupted_writes_no_figures_and_no_model(tmp_path, capsys, ctrl_c_at_epoch_2):
    out, model = tmp_path / "out", tmp_path / "m.skcross"
    args = ["tte", "--quick", "--n-pedestrians", "5", "--out", str(out), "--save-model", str(model)]
    assert main(args) == 130
    assert "interrupted; no partial output was kept" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def _sigint_during_training(tmp_path, *args):
    """Run ``skcross *args`` in a subprocess, SIGINT it once its first MLP epoch is done;
    ``(returncode, stdout, stderr)``."""
    marker = tmp_path / "marker"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), str(HARNESS.parent)]),
               PYTHONFAULTHANDLER="1", OMP_NUM_THREADS="1")  # fmt: skip
    process = subprocess.Popen(
        [sys.executable, str(HARNESS), str(marker), *map(str, args)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not marker.exists():  # the first epoch is done: training is under way
            if process.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"training never started: {process.communicate()[1]}")
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        try:
            out, err = process.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            # still running: SIGABRT makes faulthandler print where each thread is
            process.send_signal(signal.SIGABRT)
            pytest.fail(f"no exit 120 s after SIGINT; stacks:\n{process.communicate()[1]}")
    finally:
        if process.poll() is None:
            process.kill()
    marker.unlink()
    return process.returncode, out, err


def _interrupted(code, out, err):
    assert code == 130, err
    assert "interrupted; no partial output was kept" in err and "Traceback" not in err
    assert "done" not in err and "written to" not in out


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")
def test_a_real_sigint_during_train_keeps_the_previous_model(tmp_path):
    model = tmp_path / "model.skcross"
    model.write_bytes(b"the previous model\n")
    data = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=10, poses_per_pedestrian=4)
    _interrupted(*_sigint_during_training(
        tmp_path, "train", "--data", data, "--out", model,
        "--param", "hidden_layer_sizes=[8]", "--param", "max_epochs=1000000",
    ))  # fmt: skip
    assert model.read_bytes() == b"the previous model\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.skcross", "poses.csv"]


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")
@pytest.mark.parametrize(
    "args",
    [["compare", "--quick", "--models", "mlp", "--out", "out"],
     ["tte", "--quick", "--n-pedestrians", "5", "--out", "out", "--save-model", "m.skcross"]],
    ids=["compare", "tte"],
)  # fmt: skip
def test_a_real_sigint_during_compare_or_tte_writes_nothing(tmp_path, args):
    args = [tmp_path / a if a in ("out", "m.skcross") else a for a in args]
    _interrupted(*_sigint_during_training(tmp_path, *args))
    assert list(tmp_path.iterdir()) == []  # no results, figures, model or staging folder
