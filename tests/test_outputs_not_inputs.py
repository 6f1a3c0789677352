"""No command destroys its own input (issue 22): an output that is an input, a link to
one, inside an input folder, or a folder (replaced whole) holding one is refused
before any work, by the one rule of skcross._io.check_not_an_input."""

import hashlib
import os
import shutil
from pathlib import Path

import pytest

from skcross._io import check_not_an_input
from skcross.cli import main

from helpers import jaad_box, tte_frames, write_jaad, write_poses_csv

DATA = Path(__file__).parent / "data"


def _fail(*args, **kwargs):
    raise AssertionError("this work should not have started")


@pytest.fixture
def no_work(monkeypatch):
    """Reading data or training fails the test: every refusal comes first."""
    import skcross.cli._pose_data as pose_data_cli
    import skcross.cli._tte as tte_cli
    import skcross.datasets._jaad as jaad

    monkeypatch.setattr(pose_data_cli, "read_table", _fail)
    monkeypatch.setattr(tte_cli, "read_table", _fail)
    monkeypatch.setattr(tte_cli, "_model", _fail)
    monkeypatch.setattr(jaad, "load_jaad", _fail)


def _digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _refused(capsys, args, *needles):
    assert main([*map(str, args)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "error: " in err[-1] and "Traceback" not in "".join(err), err
    for needle in needles:
        assert str(needle) in err[-1], err[-1]
    return err[-1]


@pytest.fixture
def poses(tmp_path):
    return write_poses_csv(tmp_path / "poses.csv", n_pedestrians=6, poses_per_pedestrian=3)


def test_train_refuses_its_data_as_out(poses, tmp_path, capsys, no_work):
    before = _digest(poses)
    _refused(capsys, ["train", "--data", poses, "--out", poses], "--out", poses)
    # the same file under another name: a symlink, a hard link, a dotted path
    link = tmp_path / "link.skcross"
    link.symlink_to(poses)
    _refused(capsys, ["train", "--data", poses, "--out", link], "is the --data file")
    hard = tmp_path / "hard.skcross"
    os.link(poses, hard)
    _refused(capsys, ["train", "--data", poses, "--out", hard], "is the --data file")
    (tmp_path / "sub").mkdir()
    _refused(capsys, ["train", "--data", hard, "--out", tmp_path / "sub" / ".." / "hard.skcross"])
    assert _digest(poses) == before and _digest(hard) == before


def test_train_refuses_a_data_suffix_for_a_model_file(poses, tmp_path, capsys, no_work):
    line = _refused(capsys, ["train", "--data", poses, "--out", tmp_path / "model.csv"])
    assert "name it model.skcross" in line
    assert not (tmp_path / "model.csv").exists()


def test_tte_refuses_its_data_as_save_model(tmp_path, capsys, no_work):
    seq = tmp_path / "seq.csv"
    tte_frames([5]).to_csv(seq, index=False)
    before = _digest(seq)
    hard = tmp_path / "seq.skcross"
    os.link(seq, hard)
    out = tmp_path / "out"
    _refused(capsys, ["tte", "--data", seq, "--save-model", seq, "--out", out], "--save-model")
    _refused(capsys, ["tte", "--data", seq, "--save-model", hard, "--out", out], "is the --data")
    assert _digest(seq) == before and not out.exists()


def test_a_run_folder_holding_the_input_is_not_replaced(tmp_path, capsys, no_work):
    """--data of an earlier run's file, --out that run's folder: the folder is replaced
    whole, so the input would go."""
    run = tmp_path / "run"
    assert main(["data", "synth", "--out", str(run / "poses.csv"), "--n", "60"]) == 0
    capsys.readouterr()
    (run / "poses.csv.manifest.json").rename(run / "_manifest.json")  # a run's manifest
    data = run / "poses.csv"
    before = _digest(data)
    for command in ("compare", "tte"):
        _refused(capsys, [command, "--data", data, "--out", run], "replaced whole", data)
    assert _digest(data) == before


def test_data_jaad_refuses_an_out_inside_its_openpose_folder(tmp_path, capsys, no_work):
    root = write_jaad(tmp_path / "jaad", {"video_0066": [("ped", [jaad_box(5, "ped1")])]})
    openpose = tmp_path / "openpose"
    shutil.copytree(DATA / "openpose_coco18", openpose)
    victim = sorted(openpose.rglob("*_keypoints.json"))[0]
    before = _digest(victim)
    args = ["data", "jaad", "--root", root, "--openpose", openpose, "--out", victim]
    _refused(capsys, args, "inside the --openpose folder", openpose)
    args[-1] = root / "annotations" / "poses.csv"
    _refused(capsys, args, "inside the --root annotations folder")
    assert _digest(victim) == before


def test_data_jaad_refuses_an_alphapose_file_as_out(tmp_path, capsys, no_work):
    root = write_jaad(tmp_path / "jaad", {"video_0066": [("ped", [jaad_box(5, "ped1")])]})
    results = tmp_path / "video_0066.json"
    results.write_text("[]\n")
    args = ["data", "jaad", "--root", root, "--alphapose", results, "--out", results]
    _refused(capsys, args, "is the --alphapose file")
    assert results.read_text() == "[]\n"


def test_predict_refuses_its_model_file_as_out(tmp_path, capsys):
    model = tmp_path / "model.csv"
    model.write_text("not really a model\n")
    table = tmp_path / "poses.csv"
    write_poses_csv(table, n_pedestrians=2, poses_per_pedestrian=2)
    _refused(capsys, ["predict", table, "--model", model, "--out", model], "--model")
    assert model.read_text() == "not really a model\n"


def test_the_rule_itself(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "a.json").write_text("{}")
    check_not_an_input(tmp_path / "out.csv", [("--data", folder / "a.json"), ("--x", None)])
    with pytest.raises(ValueError, match="inside the --data folder"):
        check_not_an_input(folder / "sub" / "new.csv", [("--data", folder)])
    with pytest.raises(ValueError, match="holds the --data"):
        check_not_an_input(tmp_path, [("--data", folder / "a.json")], folder=True)
    # a file output beside an input (not in it) is fine, a folder output too
    check_not_an_input(tmp_path / "b.json", [("--data", folder / "a.json")])
    check_not_an_input(tmp_path / "run", [("--data", folder)], folder=True)
