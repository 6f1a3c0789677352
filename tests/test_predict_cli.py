"""``skcross predict``: every input format, outputs, parallel runs, bad input.

Model files: with ``skcross.save_model`` / ``load_model`` (branch model-files)
the tests write real model files; until then they stand in with joblib files
and a loader patched into ``skcross``.
"""

import shutil
from pathlib import Path

import joblib
import numpy as np
import pandas as pd
import pytest

import skcross
from skcross import (
    InvalidPoseWarning,
    convert_layout,
    keypoint_columns,
    make_logreg_baseline,
    make_paper_pipeline,
)
from skcross.cli import main
from skcross.datasets import make_crossing_poses, read_openpose, read_poses

DATA = Path(__file__).parent / "data"
PROBA = ["p_C", "p_NC", "p_LONG"]


def _as_coco18(poses, layout):
    """The keypoints of a reader table as the (n, 54) COCO-18 array the models were fit on."""
    kp = poses[keypoint_columns(layout, confidence=True)]
    return convert_layout(kp, layout, "coco18")[
        keypoint_columns("coco18", confidence=True)
    ].to_numpy()


def _fit(layout="coco18", kind="mlp"):
    X, y, _ = make_crossing_poses(240, layout=layout, as_frame=False, random_state=0)
    if kind == "logreg":
        return make_logreg_baseline(layout).fit(X, y)
    pipe = make_paper_pipeline(layout, hidden_layer_sizes=(16,), max_epochs=3, random_state=0)
    return pipe.fit(X, y)


@pytest.fixture(scope="module")
def coco18_model():
    return _fit()


@pytest.fixture
def save(tmp_path, monkeypatch, coco18_model):
    """``save(pipe, name) -> path`` of a model file ``skcross predict --model`` reads."""
    real = "save_model" in dir(skcross)
    if not real:

        def load_model(path=None):
            return coco18_model if path is None else joblib.load(path)

        monkeypatch.setattr(skcross, "load_model", load_model, raising=False)

    def write(pipe, name="model.skops"):
        path = tmp_path / name
        skcross.save_model(pipe, path) if real else joblib.dump(pipe, path)
        return path

    return write


def _leftovers(folder):
    return [p.name for p in Path(folder).iterdir() if ".part" in p.name]


def _run(args, capsys):
    try:
        code = main(["predict", *map(str, args)])
    except SystemExit as usage_error:  # argparse's own checks: one line, exit 2
        code = usage_error.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _predict_csv(poses, model_file, tmp_path, capsys):
    """``skcross predict`` on ``poses`` written as a CSV: (the result table, stdout)."""
    src, out = tmp_path / "poses.csv", tmp_path / "states.csv"
    poses.to_csv(src, index=False)
    code, printed, err = _run([src, "--out", out, "--model", model_file], capsys)
    assert code == 0, err
    return pd.read_csv(out), printed


def test_openpose_folder_to_parquet(tmp_path, save, coco18_model, capsys):
    out = tmp_path / "states.parquet"
    model = save(coco18_model)
    code, printed, err = _run([DATA / "openpose_body25", "--out", out, "--model", model], capsys)
    assert code == 0, err
    result = pd.read_parquet(out)
    poses = read_openpose(DATA / "openpose_body25")
    assert list(result.columns) == ["video", "frame", "track", "person", "state", *PROBA, "usable"]
    assert result[["video", "frame", "person"]].values.tolist() == (
        poses[["video", "frame", "person"]].values.tolist()
    )
    # body25 poses are converted to the model's coco18, then predicted
    expected = coco18_model.predict_proba(_as_coco18(poses, "body25"))
    order = [list(coco18_model.classes_).index(c) for c in ["C", "NC", "LONG"]]
    np.testing.assert_allclose(result[PROBA].to_numpy(), expected[:, order], atol=1e-5)
    assert result["usable"].all()
    assert (result["state"] == coco18_model.predict(_as_coco18(poses, "body25"))).all()
    assert "2 detections (2 usable)" in printed and "compiled predictor" in printed
    assert "poses/s" not in err  # no progress when stderr is not a terminal
    assert _leftovers(tmp_path) == []


def test_default_model_and_csv_output(tmp_path, save, capsys):
    out = tmp_path / "states.csv"
    code, _, err = _run([DATA / "openpose_coco18", "--out", out, "--quiet"], capsys)
    assert code == 0, err
    result = pd.read_csv(out)
    assert len(result) == 1 and result.loc[0, "state"] in ("C", "NC", "LONG")
    assert result.loc[0, PROBA].sum() == pytest.approx(1.0)


@pytest.mark.parametrize(
    "source, extra, boxes",
    [
        ("mmpose_coco17.json", [], True),
        ("alphapose_coco17.json", [], False),
        ("ultralytics_txt", ["--image-size", "1920x1080"], True),
        ("ultralytics_csv", [], True),
    ],
)
def test_every_format_one_row_per_detection(tmp_path, save, coco18_model, capsys, source,
                                            extra, boxes):  # fmt: skip
    out = tmp_path / "states.parquet"
    args = [DATA / source, "--out", out, "--model", save(coco18_model), *extra]
    code, _, err = _run(args, capsys)
    assert code == 0, err
    result = pd.read_parquet(out)
    size = (1920, 1080) if extra else None
    poses = read_poses(DATA / source, image_size=size)
    assert len(result) == len(poses)
    assert ({"xtl", "ytl", "xbr", "ybr"} <= set(result.columns)) is boxes
    if boxes:
        np.testing.assert_allclose(result["ybr"], poses["ybr"])
    if poses.attrs.get("person_is_track"):  # the estimator's tracker ids are the tracks
        assert result["track"].tolist() == poses["person"].tolist()


def test_tidy_table_streams_in_chunks(tmp_path, save, coco18_model, capsys):
    X, _, groups = make_crossing_poses(90, as_frame=False, random_state=1)
    table = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    table = table.assign(video=np.repeat(["a", "b", "c"], 30), frame=np.tile(np.arange(30), 3))
    table["track"] = 0
    src = tmp_path / "poses.parquet"
    table.to_parquet(src)
    model = save(coco18_model)
    whole, chunked = tmp_path / "whole.parquet", tmp_path / "chunked.parquet"
    assert _run([src, "--out", whole, "--model", model], capsys)[0] == 0
    assert _run([src, "--out", chunked, "--model", model, "--chunk-rows", "7"], capsys)[0] == 0
    pd.testing.assert_frame_equal(pd.read_parquet(whole), pd.read_parquet(chunked))
    result = pd.read_parquet(whole)
    np.testing.assert_allclose(
        result["p_C"],
        coco18_model.predict_proba(X)[:, list(coco18_model.classes_).index("C")],
        atol=1e-5,
    )


def test_frames_without_people_give_an_empty_table(tmp_path, save, coco18_model, capsys):
    src = tmp_path / "nobody"
    src.mkdir()
    shutil.copy(DATA / "openpose_body25" / "clip_000000000004_keypoints.json", src)
    out = tmp_path / "states.parquet"
    code, printed, err = _run([src, "--out", out, "--model", save(coco18_model)], capsys)
    assert code == 0, err
    result = pd.read_parquet(out)
    assert len(result) == 0 and list(result.columns)[:3] == ["video", "frame", "track"]
    assert "1 video(s), 0 detections" in printed


def test_unusable_poses_get_the_apis_label_with_usable_false(tmp_path, save, coco18_model, capsys):
    poses = read_openpose(DATA / "openpose_body25")
    neckless = poses.copy()
    neckless.loc[0, ["neck_x", "neck_y", "r_shoulder_x", "r_shoulder_y"]] = np.nan
    result, printed = _predict_csv(neckless, save(coco18_model), tmp_path, capsys)
    assert result["usable"].tolist() == [False, True]
    # what the API answers for it, said to be unusable, never a NaN that reads as a state
    X = convert_layout(neckless[keypoint_columns("body25", confidence=True)], "body25", "coco18")
    with pytest.warns(InvalidPoseWarning, match="usable_mask is False for them"):
        api = coco18_model.predict_proba(X)
    order = [list(coco18_model.classes_).index(c) for c in ["C", "NC", "LONG"]]
    np.testing.assert_allclose(result[PROBA].to_numpy(), api[:, order], atol=1e-6)
    assert result["state"].tolist() == coco18_model.predict(X).tolist()
    assert "2 detections (1 usable)" in printed
    assert "InvalidPoseWarning" not in printed  # counted by the summary, not warned per video


def test_an_infinite_keypoint_value_is_refused_naming_its_row(tmp_path, save, coco18_model, capsys):
    poses = read_openpose(DATA / "openpose_body25")
    poses.loc[1, "r_knee_y"] = np.inf
    src = tmp_path / "poses.csv"
    poses.to_csv(src, index=False)
    args = [src, "--out", tmp_path / "states.csv", "--model", save(coco18_model)]
    code, _, err = _run(args, capsys)
    assert code == 2
    assert f"{src}: column 'r_knee_y' holds infinite values at row(s) 1 " in err


def test_usable_follows_the_models_normalizer(tmp_path, save, capsys):
    # a model centring neckless poses at their hips answers for them; no model
    # answers for a neck and two shoulders alone
    X, y, _ = make_crossing_poses(240, as_frame=False, random_state=0)
    pipe = make_paper_pipeline(hidden_layer_sizes=(16,), max_epochs=3, random_state=0)
    pipe.set_params(normalize__center="neck_or_hips").fit(X, y)
    poses = read_openpose(DATA / "openpose_body25")
    poses.loc[0, ["neck_x", "neck_y"]] = np.nan
    legs = ("r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle")
    poses.loc[1, [f"{kp}_{axis}" for kp in legs for axis in "xy"]] = np.nan
    result, _ = _predict_csv(poses, save(pipe), tmp_path, capsys)
    assert result["usable"].tolist() == [True, False]
    assert set(result["state"]) <= {"C", "NC", "LONG"}  # labelled, the second one unusable


def test_pipeline_used_when_the_model_does_not_compile(tmp_path, save, capsys):
    logreg = _fit(kind="logreg")
    out = tmp_path / "states.parquet"
    args = [DATA / "alphapose_coco17.json", "--out", out, "--model", save(logreg)]
    code, printed, err = _run(args, capsys)
    assert code == 0, err
    assert "(alphapose input, pipeline)" in printed
    poses = _as_coco18(read_poses(DATA / "alphapose_coco17.json"), "coco17")
    expected = logreg.predict_proba(poses)[:, list(logreg.classes_).index("NC")]
    np.testing.assert_allclose(pd.read_parquet(out)["p_NC"], expected)


def _two_videos(folder):
    for video in ("video_a", "video_b"):
        (folder / video).mkdir(parents=True)
        for file in (DATA / "openpose_body25").iterdir():
            shutil.copy(file, folder / video / file.name.replace("clip", video))
    return folder


def test_folder_output_one_file_per_video_in_parallel(tmp_path, save, coco18_model, capsys):
    src = _two_videos(tmp_path / "in")
    model = save(coco18_model)
    single = tmp_path / "all.csv"
    assert _run([src, "--out", single, "--model", model], capsys)[0] == 0
    out = tmp_path / "states"
    code, _, err = _run([src, "--out", out, "--model", model, "--n-jobs", "2"], capsys)
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names == ["_manifest.json", "video_a.parquet", "video_b.parquet"]
    dataset = pd.read_parquet(out).sort_values(["video", "frame", "person"], ignore_index=True)
    together = pd.read_csv(single)
    pd.testing.assert_frame_equal(dataset[together.columns], together, check_dtype=False,
                                  check_categorical=False)  # fmt: skip
    assert _leftovers(tmp_path) == []


def test_dask_scheduler(tmp_path, save, coco18_model, capsys):
    import distributed

    src = _two_videos(tmp_path / "in")
    model = save(coco18_model)
    local = tmp_path / "local.csv"
    assert _run([src, "--out", local, "--model", model], capsys)[0] == 0
    # a worker process and no client of the test's own beside the command's
    # (an in-process worker next to two clients trips distributed's state checks)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None
    ) as cluster:
        out = tmp_path / "dask.csv"
        args = [src, "--out", out, "--model", model, "--scheduler", cluster.scheduler_address]
        code, _, err = _run(args, capsys)
        ran = [name for name in cluster.scheduler.task_prefixes if "predict_video" in name]
    assert code == 0, err
    assert ran, "the videos did not run on the cluster"
    pd.testing.assert_frame_equal(pd.read_csv(out), pd.read_csv(local))


def test_smooth(tmp_path, save, coco18_model, capsys):
    out = tmp_path / "states.parquet"
    args = [DATA / "ultralytics_csv", "--out", out, "--model", save(coco18_model), "--smooth"]
    args += ["--smoother", "hmm"]
    code, _, err = _run(args, capsys)
    assert code == 0, err
    result = pd.read_parquet(out)
    from skcross.tracking import CrossingStateFilter

    proba = result[PROBA].to_numpy()
    expected = CrossingStateFilter().filter(proba, tracks=result["track"])
    np.testing.assert_allclose(result[[f"{p}_smoothed" for p in PROBA]], expected)
    assert result["state_smoothed"].notna().all()


# --- bad input: one line naming the file and the problem, exit 2, nothing left behind


def _fails(args, capsys, *expected):
    code, printed, err = _run(args, capsys)
    assert code == 2, err
    errors = [line for line in err.splitlines() if line.startswith("skcross predict: error: ")]
    assert len(errors) == 1 and err.splitlines()[-1] == errors[0], err
    err = errors[0]
    for text in expected:
        assert str(text) in err, err
    return err


def test_unknown_input_format(tmp_path, save, capsys):
    src = tmp_path / "poses.xml"
    src.write_text("<poses/>")
    out = tmp_path / "states.csv"
    _fails([src, "--out", out], capsys, src, "unknown pose format")
    assert not out.exists() and _leftovers(tmp_path) == []


def test_empty_input_folder(tmp_path, save, capsys):
    (tmp_path / "empty").mkdir()
    _fails([tmp_path / "empty", "--out", tmp_path / "s.csv"], capsys, tmp_path / "empty", "empty")


def test_csv_missing_keypoint_columns(tmp_path, save, capsys):
    src = tmp_path / "poses.csv"
    pd.DataFrame({"video": ["a"], "frame": [1], "nose_x": [1.0]}).to_csv(src, index=False)
    _fails([src, "--out", tmp_path / "s.csv"], capsys, src, "no keypoint columns")


def test_model_of_another_layout(tmp_path, save, capsys):
    body25 = save(_fit("body25"), "body25.skops")
    out = tmp_path / "states.parquet"
    # COCO-18 poses have no feet, which a BODY_25 model does not read: missing there
    assert main(["predict", str(DATA / "openpose_coco18"), "--out", str(out), "--model",
                 str(body25), "--quiet"]) == 0  # fmt: skip
    coco18 = save(_fit("coco18"), "coco18.skops")
    same = tmp_path / "same.parquet"
    assert main(["predict", str(DATA / "openpose_coco18"), "--out", str(same), "--model",
                 str(coco18), "--quiet"]) == 0  # fmt: skip
    # the same stable keypoints reach both models: the same poses are usable
    assert pd.read_parquet(out)["usable"].tolist() == pd.read_parquet(same)["usable"].tolist()


def test_model_file_errors(tmp_path, save, capsys):
    _fails([DATA / "openpose_coco18", "--out", tmp_path / "s.csv", "--model", tmp_path / "no"],
           capsys, tmp_path / "no")  # fmt: skip


def test_model_of_another_version(tmp_path, save, coco18_model, capsys):
    from skcross import models

    path = save(coco18_model)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(skcross, "__version__", "0.0.0-other")
        patch.setattr(models._files, "__version__", "0.0.0-other", raising=False)
        other = save(coco18_model, "other.skops")
    assert other != path
    _fails([DATA / "openpose_coco18", "--out", tmp_path / "s.csv", "--model", other], capsys,
           other, "--any-version")  # fmt: skip


def test_argument_errors_before_any_work(tmp_path, save, capsys):
    src = DATA / "openpose_body25"
    _fails([src, "--out", tmp_path / "s.json"], capsys, "unknown output suffix")
    _fails([tmp_path / "nothing", "--out", tmp_path / "s.csv"], capsys, tmp_path / "nothing")
    _fails([DATA / "ultralytics_txt", "--out", tmp_path / "s.csv"], capsys, "--image-size")
    _fails([src, "--out", tmp_path / "s.csv", "--image-size", "big"], capsys, "WIDTHxHEIGHT")
    _fails([src, "--out", tmp_path / "s.csv", "--n-jobs", "0"], capsys, "--n-jobs")
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("")
    _fails([src, "--out", full], capsys, full, "holds files no skcross run wrote")


def test_error_in_a_later_video_leaves_nothing(tmp_path, save, coco18_model, capsys):
    src = _two_videos(tmp_path / "in")
    bad = next((src / "video_b").iterdir())
    bad.write_text("{not json")
    for out in (tmp_path / "states.parquet", tmp_path / "states"):
        _fails([src, "--out", out, "--model", save(coco18_model)], capsys, bad, "not valid JSON")
        assert not out.exists() and _leftovers(tmp_path) == []


def test_whole_path_on_the_jaad_sample(tmp_path, save, coco18_model, jaad_sample_dir, capsys):
    src = jaad_sample_dir / "openpose"
    out = tmp_path / "states.parquet"
    args = [src, "--out", out, "--model", save(coco18_model), "--smooth"]
    code, printed, err = _run(args, capsys)
    assert code == 0, err
    result = pd.read_parquet(out)
    poses = read_openpose(src)
    assert len(result) == len(poses) and set(result["video"]) == set(poses["video"])
    assert result["usable"].mean() > 0.5
    assert result.loc[result["usable"], "state"].isin(["C", "NC", "LONG"]).all()
    assert (result["track"] >= 0).all()
    assert result.groupby("video")["track"].nunique().sum() > result["video"].nunique()
    assert not result.duplicated(["video", "track", "frame"]).any()  # one pose per track
    assert result["state_smoothed"].notna().sum() >= result["usable"].sum()


def test_progress_on_a_terminal(tmp_path, save, coco18_model, capsys, monkeypatch):
    from skcross.deploy import _predict_to_file

    monkeypatch.setattr(_predict_to_file, "_PROGRESS_SECONDS", 0.0)
    monkeypatch.setattr(_predict_to_file.sys.stderr, "isatty", lambda: True, raising=False)
    src = _two_videos(tmp_path / "in")
    args = [src, "--out", tmp_path / "s.csv", "--model", save(coco18_model)]
    code, _, err = _run(args, capsys)
    assert code == 0 and "\rskcross predict: 2 video(s), 4 poses" in err
    code, printed, err = _run([*args[:1], "--out", tmp_path / "q.csv", *args[3:], "--quiet"],
                              capsys)  # fmt: skip
    assert code == 0 and "poses" not in err and printed == ""


def test_missing_output_folders_are_created(tmp_path, capsys):
    out = tmp_path / "missing" / "deeper" / "s.csv"
    assert main(["predict", str(DATA / "openpose_body25"), "--out", str(out), "--quiet"]) == 0
    assert len(pd.read_csv(out)) > 0


def _table(path, n=20, **columns):
    """A tidy COCO-18 CSV of ``n`` poses (frames 0..n-1) with ``columns`` set."""
    X, _, _ = make_crossing_poses(n, as_frame=False, random_state=2)
    table = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    table.insert(0, "frame", np.arange(n))
    for name, values in columns.items():
        table[name] = values
    table.to_csv(path, index=False)
    return path


def test_output_must_not_overwrite_the_input(tmp_path, save, capsys):
    src = _table(tmp_path / "table.csv")
    before = src.read_bytes()
    _fails([src, "--out", src], capsys, src, "input")
    _fails([src, "--out", tmp_path / "." / "table.csv"], capsys, "input")
    assert src.read_bytes() == before
    # a folder output is replaced whole: it must not be or hold the input
    folder = tmp_path / "run"
    folder.mkdir()
    inside = _table(folder / "poses.csv")
    _fails([inside, "--out", folder], capsys, inside, folder)
    _fails([folder, "--out", folder], capsys, folder)
    assert inside.is_file() and _leftovers(tmp_path) == []
    # nor may any output lie inside an input folder: a later run would read it
    json_folder = tmp_path / "openpose"
    shutil.copytree(DATA / "openpose_coco18", json_folder)
    for out in (json_folder / "states.csv", json_folder / "states"):
        _fails([json_folder, "--out", out], capsys, "inside the input folder", json_folder)
        assert not out.exists()


def test_header_only_table(tmp_path, save, capsys):
    src = tmp_path / "header.csv"
    _table(tmp_path / "full.csv")
    pd.read_csv(tmp_path / "full.csv").head(0).to_csv(src, index=False)
    out = tmp_path / "s.csv"
    _fails([src, "--out", out], capsys, src, "holds no poses (only a header)")
    assert not out.exists() and _leftovers(tmp_path) == []


def test_table_format_on_a_folder_without_tables(tmp_path, save, capsys):
    src = DATA / "openpose_coco18"
    out = tmp_path / "s.csv"
    _fails([src, "--out", out, "--format", "table"], capsys, src, "table", ".parquet")
    assert not out.exists() and _leftovers(tmp_path) == []


def test_wrong_layout_for_a_table(tmp_path, save, coco18_model, capsys):
    # a COCO-18 model: the table's COCO-18 columns read as COCO-17 clash with the neck
    # the conversion makes (the built-in model is COCO-17: it takes them as they are)
    src = _table(tmp_path / "table.csv")
    model = save(coco18_model)
    err = _fails([src, "--out", tmp_path / "s.csv", "--layout", "coco17", "--model", model],
                 capsys, src, "'coco18'")  # fmt: skip
    assert "twice" not in err
    assert "its columns look like layout 'coco18': were they given the right layout?" in err


def test_a_larger_layouts_table_read_as_the_models_layout_runs(tmp_path, save, capsys):
    # BODY_25 columns include all of COCO-18's: read as COCO-18, the feet are
    # other columns and nothing has to be converted
    X, _, _ = make_crossing_poses(20, layout="body25", random_state=2)
    table = pd.DataFrame(X, columns=keypoint_columns("body25", confidence=True))
    table.insert(0, "frame", np.arange(20))
    table.to_csv(src := tmp_path / "body25.csv", index=False)
    out = tmp_path / "s.csv"
    assert main(["predict", str(src), "--layout", "coco18", "--out", str(out)]) == 0, (
        capsys.readouterr().err
    )
    assert len(pd.read_csv(out)) == 20


def test_non_number_in_a_keypoint_column(tmp_path, save, capsys):
    values = np.full(20, "1.5", dtype=object)
    values[[3, 7]] = ["abc", "n/a?"]
    src = _table(tmp_path / "table.csv", neck_x=values)
    out = tmp_path / "s.csv"
    err = _fails([src, "--out", out], capsys, src, "'neck_x'", "3, 7", "'abc'")
    assert "could not convert" not in err
    # read in chunks, the first bad chunk is reported; rows still count in the file
    _fails([src, "--out", out, "--chunk-rows", "5"], capsys, src, "'neck_x'", "row(s) 3 ")
    values[3] = "2"
    _table(src, neck_x=values)
    _fails([src, "--out", out, "--chunk-rows", "5"], capsys, src, "'neck_x'", "row(s) 7 ")
    assert not out.exists()


@pytest.mark.parametrize(
    "column, value, named",
    [
        ("xtl", "1.5", "column 'xtl' holds values that are not numbers"),
        ("ybr", "80", "column 'ybr' holds values that are not numbers"),
        ("person", "0", "has person values that are not integers"),
    ],
)
@pytest.mark.parametrize("out_name", ["s.csv", "s.parquet"])
def test_non_number_in_a_box_or_id_column(tmp_path, save, capsys, column, value, named, out_name):
    # before: a CSV output copied the text, a Parquet one failed in pyarrow, a track
    # failed in pandas ("Unable to parse string"), none naming the file or rows
    values = np.full(20, value, dtype=object)
    values[[3, 7]] = ["abc", "?"]
    src = _table(tmp_path / "table.csv", **{column: values})
    out = tmp_path / out_name
    _fails([src, "--out", out], capsys, src, named, "row(s) 3, 7 ", "'abc'")
    assert not out.exists()


def test_out_format_contradicting_the_out_suffix(tmp_path, save, capsys):
    src = DATA / "openpose_coco18"
    out = tmp_path / "x.parquet"
    _fails([src, "--out", out, "--out-format", "csv"], capsys, "--out-format csv", out)
    assert not out.exists()
    code, _, err = _run([src, "--out", tmp_path / "x.csv", "--out-format", "csv"], capsys)
    assert code == 0, err


def test_frame_errors_name_the_rows(tmp_path, save, capsys):
    frames = np.arange(20, dtype=float)
    frames[[4, 9]] = [np.nan, 2.5]
    src = _table(tmp_path / "table.csv", frame=frames, video="nanframe")
    _fails([src, "--out", tmp_path / "s.csv"], capsys, src, "'nanframe'", "row(s) 4, 9")
    # a Parquet file read in batches: rows still count in the file
    parquet = tmp_path / "table.parquet"
    pd.read_csv(src).to_parquet(parquet)
    _fails([parquet, "--out", tmp_path / "s.csv", "--chunk-rows", "3"], capsys, parquet,
           "row(s) 4 ")  # fmt: skip


def test_options_of_another_format_are_refused_not_ignored(tmp_path, save, capsys):
    src = DATA / "openpose_body25"
    expected = ["--image-size is for ultralytics .txt results", "is openpose input", "drop it"]
    _fails([src, "--out", tmp_path / "s.csv", "--image-size", "1920x1080"], capsys, *expected)
    _fails([src, "--out", tmp_path / "s.csv", "--save-conf"], capsys, "--save-conf is for")
    assert not (tmp_path / "s.csv").exists()


def test_a_table_without_confidences_gets_them_with_a_note(tmp_path, save, coco18_model, capsys):
    # the model was fitted on x, y, c: a table of x, y only gets confidence 1 for a
    # keypoint that is there and 0 for a missing one, which the model reads as missing
    src = _table(tmp_path / "full.csv")
    full = pd.read_csv(src)
    full.loc[3, ["r_knee_x", "r_knee_y"]] = np.nan
    xy = full.drop(columns=[c for c in full if c.endswith("_c")])
    xy.to_csv(src := tmp_path / "xy.csv", index=False)
    model = save(coco18_model)
    out = tmp_path / "s.csv"
    code, _, err = _run([src, "--out", out, "--model", model], capsys)
    assert code == 0, err
    notes = [line for line in err.splitlines() if line.startswith("skcross predict: note: ")]
    assert len(notes) == 1 and "no confidence columns for 18 keypoint(s)" in notes[0], err
    conf = np.where(full[keypoint_columns("coco18")].isna().to_numpy()[:, ::2], 0.0, 1.0)
    X = full[keypoint_columns("coco18", confidence=True)].to_numpy()
    X[:, 2::3] = conf
    order = [list(coco18_model.classes_).index(c) for c in ["C", "NC", "LONG"]]
    expected = coco18_model.predict_proba(X)[:, order]
    np.testing.assert_allclose(pd.read_csv(out)[PROBA].to_numpy(), expected, atol=1e-5)
    # --quiet: no note
    code, _, err = _run([src, "--out", out, "--model", model, "--quiet"], capsys)
    assert code == 0 and "note" not in err, err


def test_mmpose_and_ultralytics_column_names_are_read_as_the_api_reads_them(
    tmp_path, save, coco18_model, capsys
):
    X, _, _ = make_crossing_poses(20, layout="coco17", as_frame=False, random_state=3)
    table = pd.DataFrame(X, columns=keypoint_columns("coco17", confidence=True))
    table.insert(0, "frame", np.arange(20))
    table.insert(0, "video", "v")
    spelled = {"l": "left", "r": "right", "c": "score"}
    renamed = table.rename(
        columns=lambda c: "_".join(spelled.get(part, part) for part in c.split("_"))
    )
    assert "left_shoulder_score" in renamed
    model = save(coco18_model)
    expected, _ = _predict_csv(table, model, tmp_path, capsys)
    renamed.to_csv(src := tmp_path / "mm.csv", index=False)
    for layout in ([], ["--layout", "coco17"]):
        out = tmp_path / "mm_states.csv"
        code, _, err = _run([src, "--out", out, "--model", model, *layout], capsys)
        assert code == 0, err
        pd.testing.assert_frame_equal(pd.read_csv(out), expected)
    # an alias and its canonical name both: one value twice, refused naming both
    renamed.assign(l_shoulder_x=1.0).to_csv(src, index=False)
    _fails([src, "--out", tmp_path / "x.csv"], capsys, "'left_shoulder_x' and 'l_shoulder_x'")


def test_a_csv_cut_mid_row_is_refused_as_train_refuses_it(tmp_path, save, capsys):
    src = _table(tmp_path / "table.csv")
    src.write_bytes(src.read_bytes()[:-7])  # the last row loses its end
    out = tmp_path / "s.csv"
    _fails([src, "--out", out], capsys, src, "ends in the middle of a row")
    assert not out.exists() and _leftovers(tmp_path) == []
    # a table skcross wrote is checked against its manifest: cut at a row boundary too
    from skcross._io import write_data_table

    written = tmp_path / "written.csv"
    write_data_table(pd.read_csv(_table(tmp_path / "t2.csv")), written)
    lines = written.read_bytes().splitlines(keepends=True)
    written.write_bytes(b"".join(lines[:-1]))
    _fails([written, "--out", out], capsys, written, "cut short or changed")


def test_folder_output_names_are_never_hidden_and_collisions_name_both(
    tmp_path, save, coco18_model, capsys
):
    # pandas and pyarrow skip files starting with "." or "_" when reading a folder
    src = tmp_path / "videos.csv"
    videos = ["../escape", ".hidden", "_meta", "a b", "plain", ".."]
    rows = [pd.read_csv(_table(tmp_path / "one.csv", n=2)).assign(video=v) for v in videos]
    pd.concat(rows).to_csv(src, index=False)
    out = tmp_path / "states"
    model = save(coco18_model)
    code, _, err = _run([src, "--out", out, "--model", model], capsys)
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir() if p.suffix == ".parquet")
    assert all(not n.startswith((".", "_")) for n in names), names
    assert len(pd.read_parquet(out)) == 2 * len(videos)
    # ".hidden" and "hidden" would share a file: refused naming both videos
    pd.concat([rows[1], rows[4].assign(video="hidden")]).to_csv(src, index=False)
    _fails([src, "--out", tmp_path / "other", "--model", model], capsys,
           "'.hidden' and 'hidden'", "'hidden'.parquet")  # fmt: skip


def test_other_columns_are_carried_to_the_output_unchanged(tmp_path, save, coco18_model, capsys):
    ids = [f"5_1_{i}" for i in range(20)]
    src = _table(tmp_path / "t.csv", ped_id=ids, note="x", weight=np.arange(20) * 0.5)
    model = save(coco18_model)
    for out in (tmp_path / "s.csv", tmp_path / "s.parquet", tmp_path / "dir"):
        code, _, err = _run([src, "--out", out, "--model", model], capsys)
        assert code == 0, err
        result = pd.read_csv(out) if out.suffix == ".csv" else pd.read_parquet(out)
        assert {"ped_id", "note", "weight"} <= set(result.columns)
        assert result["ped_id"].tolist() == ids and (result["note"] == "x").all()
        np.testing.assert_array_equal(result["weight"], np.arange(20) * 0.5)
        assert not any(c.endswith(("_x", "_y", "_c")) for c in result.columns)
    # a column the output gives itself is refused, not overwritten
    src = _table(tmp_path / "t.csv", state="C")
    _fails([src, "--out", tmp_path / "x.csv", "--model", model], capsys, "['state']")


def test_duplicated_detections_are_refused_naming_the_rows(tmp_path, save, capsys):
    src = _table(tmp_path / "t.csv")
    table = pd.read_csv(src)
    pd.concat([table, table.iloc[[5]]]).to_csv(src, index=False)  # row 20 repeats row 5
    _fails([src, "--out", tmp_path / "s.csv"], capsys, src, "the same values", "row(s) 5, 20")
    table.assign(person=0, frame=table["frame"].where(table.index != 7, 3)).to_csv(src, index=False)
    _fails([src, "--out", tmp_path / "s.csv"], capsys, "the same frame and person", "3, 7")
    # rows without any keypoint are alike without being one detection twice
    no_keypoints = {c: np.nan for c in keypoint_columns("coco18", confidence=True)}
    empty = table.iloc[[5, 5]].assign(**no_keypoints)
    pd.concat([table, empty]).to_csv(src, index=False)
    assert main(["predict", str(src), "--out", str(tmp_path / "s.csv"), "--quiet"]) == 0
    # two people in one frame, numbered apart, are two detections
    table.assign(person=table.index % 2, frame=table.index // 2).to_csv(src, index=False)
    assert main(["predict", str(src), "--out", str(tmp_path / "s.csv"), "--quiet"]) == 0


def test_confidences_are_on_the_estimators_scale(tmp_path, save, coco18_model, capsys):
    # MMPose's heatmap scores go above 1: read as they are, as the API reads them
    src = _table(tmp_path / "t.csv")
    table = pd.read_csv(src)
    conf = [c for c in table if c.endswith("_c")]
    table[conf] = table[conf] * 1.2
    table.to_csv(src, index=False)
    model = save(coco18_model)
    result, _ = _predict_csv(table, model, tmp_path, capsys)
    X = table[keypoint_columns("coco18", confidence=True)].to_numpy()
    order = [list(coco18_model.classes_).index(c) for c in ["C", "NC", "LONG"]]
    np.testing.assert_allclose(result[PROBA], coco18_model.predict_proba(X)[:, order], atol=1e-5)


def test_synthetic_tables_single_poses_refused_saying_why_sequences_run(tmp_path, capsys):
    poses, tracks = tmp_path / "poses.csv", tmp_path / "tracks.csv"
    assert main(["data", "synth", "--out", str(poses), "--n", "30"]) == 0
    assert main(["data", "synth", "--out", str(tracks), "--sequences", "2"]) == 0
    capsys.readouterr()
    _fails([poses, "--out", tmp_path / "s.csv"], capsys, "'frame'", "--sequences", "--data")
    # --no-confidence output too: the confidences are filled in
    assert main(["data", "synth", "--out", str(tracks), "--sequences", "2", "--no-confidence"]) == 0
    code, _, err = _run([tracks, "--out", tmp_path / "s.csv"], capsys)
    assert code == 0, err
    assert "note: " in err and len(pd.read_csv(tmp_path / "s.csv")) == len(pd.read_csv(tracks))


def test_one_parquet_file_when_the_first_video_shows_nobody(tmp_path):
    # an empty first video has no types for its box and score columns yet: the
    # next video's numbers must still go into the one file
    src = tmp_path / "ut"
    shutil.copytree(DATA / "ultralytics_txt", src)
    for frame in (1, 2):
        (src / f"aaa_{frame:06d}.txt").write_text("")
    out = tmp_path / "states.parquet"
    args = ["predict", str(src), "--out", str(out), "--image-size", "640x480", "--quiet"]
    assert main(args) == 0
    result = pd.read_parquet(out)
    alone = tmp_path / "clip.csv"  # the clip without the empty video
    assert main(["predict", str(DATA / "ultralytics_txt"), "--out", str(alone), *args[4:]]) == 0
    assert len(result) == len(pd.read_csv(alone)) > 0
    assert set(result["video"]) == {"clip"} and result["xtl"].dtype == np.float64
    only_empty = tmp_path / "empty"
    only_empty.mkdir()
    (only_empty / "aaa_000001.txt").write_text("")
    args = ["predict", str(only_empty), "--out", str(tmp_path / "e.parquet"), "--quiet"]
    assert main([*args, "--image-size", "640x480"]) == 0
    assert len(pd.read_parquet(tmp_path / "e.parquet")) == 0


def test_predict_to_file_writes_what_the_command_writes(tmp_path, coco18_model, save, capsys):
    """The command is a layer over skcross.predict_to_file: the same rows, and the
    summary it returns is the one the command prints; the model loads only after
    the first video is read."""
    source = DATA / "openpose_body25"
    code, printed, _ = _run([source, "--out", tmp_path / "cli.parquet", "--model",
                             save(coco18_model), "--smooth"], capsys)  # fmt: skip
    assert code == 0
    loads = []

    def model():
        loads.append(True)
        return coco18_model

    summary = skcross.predict_to_file(source, tmp_path / "api.parquet", model, smooth=True,
                                      verbose=0)  # fmt: skip
    cli, api = pd.read_parquet(tmp_path / "cli.parquet"), pd.read_parquet(tmp_path / "api.parquet")
    assert loads == [True] and summary.videos == api["video"].nunique()
    pd.testing.assert_frame_equal(cli, api)
    assert summary.rows == len(api) and summary.usable == int(api["usable"].sum())
    assert summary.line().split("; ")[:-1] == printed.splitlines()[0].split("; ")[:-1]
    with pytest.raises(FileNotFoundError):  # the input is read before the model loads
        skcross.predict_to_file(tmp_path / "missing", tmp_path / "x.csv", model)
    assert loads == [True]
