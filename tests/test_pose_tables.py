"""Real labelled pose tables as training input: load_pose_table, filter_poses, load_jaad's
pose formats, and ``skcross train --data`` on the vendored JAAD AlphaPose copy."""

import json

import numpy as np
import pandas as pd
import pytest

from skcross import convert_layout, keypoint_columns, load_model
from skcross.cli import main
from skcross.datasets import (
    FilterReport,
    filter_poses,
    load_jaad,
    load_pose_table,
    read_openpose,
)

REAL = ["--label-column", "label_paper", "--group-column", "ped_id"]


def _train(argv, capsys):
    code = main(["train", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _fails(argv, capsys, message):
    code, out, err = _train(argv, capsys)
    assert code == 2, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("skcross train: error: ") and message in line, err
    assert "held-out" not in out
    return line


# -- load_pose_table ---------------------------------------------------------------------


def test_a_real_table_loads_with_its_own_layout_split_and_pedestrians(jaad_alphapose_path):
    table = pd.read_parquet(jaad_alphapose_path)
    X, y, groups = load_pose_table(
        jaad_alphapose_path, label_column="label_paper", where={"split": "train"}
    )
    train = table[table["split"] == "train"]
    assert X.attrs["layout"] == "halpe26"  # the layout its columns name, not converted
    assert list(X.columns) == keypoint_columns("halpe26", confidence=True)
    assert X.index.tolist() == train.index.tolist()  # the file's rows
    assert y.tolist() == train["label_paper"].tolist()
    assert groups.tolist() == train["ped_id"].tolist()
    report = X.attrs["filter_report"]
    assert report.removed == {"split not in train": len(table) - len(train), "no label in "
                              "'label_paper'": 0}  # fmt: skip
    assert report.labels == train["label_paper"].value_counts()[["C", "NC", "LONG"]].to_dict()


def test_the_bunch_is_shaped_as_load_synthetic_s(jaad_alphapose_path):
    data = load_pose_table(jaad_alphapose_path, label_column="label_paper", as_frame=True)
    assert {"data", "target", "groups", "frame", "feature_names", "target_names", "layout",
            "filter_report", "DESCR"} <= set(data)  # fmt: skip
    assert data.target_names == ["C", "NC", "LONG"] and data.layout == "halpe26"
    assert data.frame.shape[0] == data.data.shape[0] == len(data.target) == 1141
    assert "split" in data.frame and data.feature_names == list(data.data.columns)


def test_rows_without_a_label_are_dropped_and_counted(jaad_alphapose_path):
    # label_cross leaves 3 rows of the vendored copy out (empty text)
    table = pd.read_parquet(jaad_alphapose_path)
    unlabelled = table["label_cross"].str.strip() == ""
    assert unlabelled.sum() == 3
    table.loc[table.index[:2], "label_cross"] = None  # missing counts as empty
    X, y, _ = load_pose_table(table, label_column="label_cross")
    assert X.attrs["filter_report"].removed == {"no label in 'label_cross'": 5}
    assert len(y) == len(table) - 5 and "" not in set(y)


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ({"splitt": "train"}, "has no column 'splitt' to select rows by"),
        ({"split": "test"}, "no row has split in ['test']; the column holds ['train', 'val']"),
    ],
)
def test_a_where_that_selects_nothing_is_refused(jaad_alphapose_path, where, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_pose_table(jaad_alphapose_path, label_column="label_paper", where=where)


def test_a_parquet_file_that_is_not_a_pose_table_names_what_is_missing(tmp_path):
    path = tmp_path / "boxes.parquet"
    pd.DataFrame({"ped_id": ["a"], "label": ["C"], "xtl": [1.0]}).to_parquet(path)
    with pytest.raises(ValueError, match=r"not a pose table: it has no keypoint columns"):
        load_pose_table(path)
    partial = tmp_path / "partial.parquet"
    table = pd.read_parquet(tmp_path / "boxes.parquet").assign(nose_x=1.0, nose_y=2.0)
    table.to_parquet(partial)
    with pytest.raises(ValueError, match=r"lacks the coco17 keypoint columns \['r_shoulder_x'"):
        load_pose_table(partial)
    with pytest.raises(ValueError, match=r"no label column 'label_paper'.*--label-column"):
        load_pose_table(path.with_name("partial.parquet"), label_column="label_paper")


def test_a_table_of_a_custom_layout_loads_with_that_layout():
    # the layout is resolved once; before, its name was looked up in the registry again
    from skcross import KeypointLayout, get_layout

    mine = KeypointLayout("mine", get_layout("coco18").keypoints)
    columns = keypoint_columns(mine, confidence=True)
    table = pd.DataFrame(np.full((2, len(columns)), 0.9), columns=columns)
    table = table.assign(label=["C", "NC"], ped_id=[0, 1])
    X, y, groups = load_pose_table(table, layout=mine)
    assert X.attrs["layout"] == "mine" and y.tolist() == ["C", "NC"]
    assert list(X.columns) == columns


# -- filter_poses --------------------------------------------------------------------------


def test_filter_poses_keeps_what_load_jaad_keeps_counted_the_same_way(jaad_sample_dir):
    poses = jaad_sample_dir / "openpose"
    filtered = load_jaad(jaad_sample_dir, poses)
    off = {"min_box_width": None, "min_mean_confidence": None, "min_keypoint_confidence": None}
    unfiltered = load_jaad(jaad_sample_dir, poses, **off)
    kept, report = filter_poses(unfiltered, return_report=True)
    assert kept is not unfiltered and kept.attrs["filter_report"] is report
    key = ["video", "ped_id", "frame"]
    pd.testing.assert_frame_equal(kept[key].reset_index(drop=True), filtered[key])
    jaad = filtered.attrs["filter_report"].removed
    for reason in ("mean confidence of the 9 stable keypoints < 0.6",
                   "a stable keypoint's confidence < 0.5"):  # fmt: skip
        assert report.removed[reason] == jaad[reason] > 0
    assert "box width <= 60 px" in report.removed and report.labels == {"C": 330, "NC": 0,
                                                                        "LONG": 0}  # fmt: skip


def test_filter_poses_on_the_real_alphapose_table(jaad_alphapose_path):
    table = pd.read_parquet(jaad_alphapose_path)
    kept, report = filter_poses(table, return_report=True)
    conf = table[[f"{kp}_c" for kp in ("neck", "r_shoulder", "l_shoulder", "r_hip", "l_hip",
                                        "r_knee", "l_knee", "r_ankle", "l_ankle")]]  # fmt: skip
    wide = (table["xbr"] - table["xtl"]) > 60
    confident = (conf.mean(axis=1) >= 0.6) & (conf >= 0.5).all(axis=1)
    assert kept.index.tolist() == table.index[wide & confident].tolist()
    assert report.removed["box width <= 60 px"] == (~wide).sum()
    assert report.kept == len(kept) and isinstance(report, FilterReport)
    # a COCO-17 copy of the same poses: its neck's confidence is the lower shoulder's
    coco = convert_layout(table, "halpe26", "coco17")
    assert "neck_c" not in coco
    conf = conf.assign(neck_c=table[["l_shoulder_c", "r_shoulder_c"]].min(axis=1))
    confident = (conf.mean(axis=1) >= 0.6) & (conf >= 0.5).all(axis=1)
    kept = filter_poses(coco, layout="coco17")
    assert kept.index.tolist() == table.index[wide & confident].tolist() != []


def test_filter_poses_names_the_columns_it_needs(jaad_alphapose_path):
    table = pd.read_parquet(jaad_alphapose_path)
    with pytest.raises(ValueError, match=r"lacks the box columns \['xtl', 'xbr'\]"):
        filter_poses(table.drop(columns=["xtl", "xbr"]))
    no_conf = table.drop(columns=[c for c in table if c.endswith("_c")])
    with pytest.raises(ValueError, match="confidence columns"):
        filter_poses(no_conf, layout="halpe26", min_box_width=None)
    assert len(filter_poses(no_conf, min_box_width=None, min_mean_confidence=None,
                            min_keypoint_confidence=None)) == len(table)  # fmt: skip


# -- load_jaad with AlphaPose and MMPose output ------------------------------------------


def _as_alphapose(table, path):
    """``table`` (COCO-17) written as AlphaPose writes its results for JAAD's frames."""
    columns = keypoint_columns("coco17", confidence=True)
    detections = [
        {
            "image_id": f"{row['video']}/{int(row['frame']):05d}.jpg",
            "category_id": 1,
            "keypoints": np.nan_to_num(row[columns].to_numpy(dtype=float)).tolist(),
            "score": 1.0,
            "idx": int(row["person"]) + 1,
        }
        for _, row in table.iterrows()
    ]
    path.write_text(json.dumps(detections))
    return path


def _as_mmpose(table, folder):
    """``table`` (COCO-17) written as MMPose's predictions, one JSON per video."""
    folder.mkdir()
    names = [c[:-2] for c in keypoint_columns("coco17")[::2]]
    for video, part in table.groupby("video"):
        frames = []
        for frame, rows in part.groupby("frame"):
            instances = [
                {
                    "keypoints": [[float(np.nan_to_num(r[f"{k}_x"])),
                                   float(np.nan_to_num(r[f"{k}_y"]))] for k in names],
                    "keypoint_scores": [float(np.nan_to_num(r[f"{k}_c"])) for k in names],
                    "bbox": [[0.0, 0.0, 1.0, 1.0]],
                    "bbox_score": 1.0,
                }
                for r in rows.to_dict("records")
            ]  # fmt: skip
            frames.append({"frame_id": int(frame), "instances": instances})
        (folder / f"{video}.json").write_text(
            json.dumps({"meta_info": {}, "instance_info": frames})
        )
    return folder


@pytest.mark.parametrize("write", [_as_alphapose, _as_mmpose], ids=["alphapose", "mmpose"])
def test_load_jaad_gives_the_same_table_from_any_estimator_s_output(
    jaad_sample_dir, tmp_path, write
):
    poses = convert_layout(read_openpose(jaad_sample_dir / "openpose"), "body25", "coco17")
    expected = load_jaad(jaad_sample_dir, poses)
    name = "alphapose-results.json" if write is _as_alphapose else "mmpose"
    found = load_jaad(jaad_sample_dir, write(poses, tmp_path / name))
    assert len(found) == len(expected) > 300
    pd.testing.assert_frame_equal(found, expected, check_dtype=False)
    assert str(found.attrs["filter_report"]) == str(expected.attrs["filter_report"])


# -- skcross train / compare --data on a real table -----------------------------------------


def test_train_on_the_real_parquet_prints_recall_and_the_confusion_matrix(
    jaad_alphapose_path, tmp_path, capsys
):
    out = tmp_path / "m.skcross"
    argv = ["--data", str(jaad_alphapose_path), *REAL, "--model", "logreg", "--out", str(out)]
    code, printed, err = _train(argv, capsys)
    assert code == 0, err
    assert "layout halpe26 (from its columns" in err
    metrics = json.loads((tmp_path / "m.metrics.json").read_text())
    scores = metrics["scores"]
    lines = printed.splitlines()
    assert lines[1] == f"  balanced accuracy {scores['balanced_accuracy']:.3f}"  # the headline
    recall = scores["recall"]
    assert lines[2] == "  recall  " + "  ".join(f"{c} {recall[c]:.3f}" for c in ("C", "NC", "LONG"))
    counts = np.array(scores["confusion_matrix"]["counts"])
    assert scores["confusion_matrix"]["labels"] == ["C", "NC", "LONG"]
    assert counts.sum() == scores["n_test"]
    classes = ["C", "NC", "LONG"]
    assert np.allclose(np.diag(counts) / counts.sum(axis=1), [recall[c] for c in classes])
    assert lines[4].split() == ["C", "NC", "LONG"] and lines[5].split()[1:] == list(
        map(str, counts[0])
    )
    assert f"accuracy {scores['accuracy']:.3f}" in printed  # still there, second
    assert metrics["model_file"] == "m.skcross" and metrics["data"]["n_poses"] == 1141


def test_train_on_one_split_drops_and_counts_unlabelled_rows(jaad_alphapose_path, tmp_path, capsys):
    out = tmp_path / "m.skcross"
    argv = ["--data", str(jaad_alphapose_path), "--label-column", "label_cross", "--where",
            "video=video_0095,video_0275,video_0342,video_0072,video_0172", "--model",
            "logreg", "--test-size", "0.5", "--out", str(out)]  # fmt: skip
    code, _, err = _train(argv, capsys)
    assert code == 0, err
    assert "- 3 removed: no label in 'label_cross'" in err
    assert "removed: video not in video_0095,video_0275" in err
    meta = json.loads(out.with_name("m.metrics.json").read_text())
    table = pd.read_parquet(jaad_alphapose_path)
    videos = ["video_0095", "video_0275", "video_0342", "video_0072", "video_0172"]
    chosen = table["video"].isin(videos) & (table["label_cross"].str.strip() != "")
    assert meta["data"]["n_poses"] == chosen.sum()


def test_a_class_of_one_pedestrian_in_the_split_is_refused(jaad_alphapose_path, tmp_path, capsys):
    # the val split's LONG poses all come from one pedestrian (video_0252)
    out = tmp_path / "m.skcross"
    argv = ["--data", str(jaad_alphapose_path), *REAL, "--where", "split=val", "--model",
            "logreg", "--out", str(out)]  # fmt: skip
    line = _fails(argv, capsys, "needs every class's poses from at least 2 pedestrians")
    assert "LONG has 1 pedestrian (" in line and "85 poses" in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda t: t.assign(label_paper=t.label_paper.replace("NC", "standing")),
         "column 'label_paper' holds labels ['standing'] outside --labels C,NC,LONG"),
        (lambda t: t.assign(label_paper="C"),
         "column 'label_paper' has no poses of class ['NC', 'LONG']"),
        (lambda t: t[["ped_id", "label_paper", "split"]],
         "is not a pose table: it has no keypoint columns"),
        (lambda t: t.drop(columns=["l_knee_x"]), "lacks the halpe26 keypoint columns ['l_knee_x']"),
    ],
    ids=["outside-the-classes", "one-class", "no-keypoints", "a-keypoint-missing"],
)  # fmt: skip
def test_bad_real_tables_are_one_line_errors_naming_the_column(
    jaad_alphapose_path, tmp_path, capsys, change, message
):
    data = tmp_path / "bad.parquet"
    change(pd.read_parquet(jaad_alphapose_path)).to_parquet(data)
    out = tmp_path / "m.skcross"
    _fails(["--data", str(data), *REAL, "--model", "logreg", "--out", str(out)], capsys, message)
    assert not out.exists() and not out.with_name("m.metrics.json").exists()


def test_where_and_paper_filters_are_compare_s_options_too(jaad_alphapose_path, capsys):
    code = main(["compare", "--where", "split=train", "--models", "logreg"])
    assert code == 2
    assert "--where selects rows of --data or --jaad" in capsys.readouterr().err
    code = main(["compare", "--data", str(jaad_alphapose_path), *REAL, "--where", "splitt=val",
                 "--models", "logreg"])  # fmt: skip
    assert code == 2 and "has no column 'splitt' to select rows by" in capsys.readouterr().err


def test_paper_filters_print_what_each_removes(jaad_alphapose_path, tmp_path, capsys):
    out = tmp_path / "m.skcross"
    argv = ["--data", str(jaad_alphapose_path), *REAL, "--paper-filters", "--model", "logreg",
            "--test-size", "0.5", "--out", str(out)]  # fmt: skip
    code, _, err = _train(argv, capsys)
    assert code == 0, err
    expected = filter_poses(pd.read_parquet(jaad_alphapose_path)).attrs["filter_report"]
    assert f"- {expected.removed['box width <= 60 px']} removed: box width <= 60 px" in err
    meta = json.loads(out.with_name("m.metrics.json").read_text())
    assert meta["data"]["n_poses"] == expected.kept


def test_progress_shows_on_request_and_is_quiet_when_piped(jaad_alphapose_path, tmp_path, capsys):
    tiny = ["--param", "hidden_layer_sizes=[8]", "--param", "max_epochs=2"]
    argv = ["--data", str(jaad_alphapose_path), *REAL, "--out", str(tmp_path / "m.skcross"), *tiny]
    code, printed, err = _train([*argv, "--progress"], capsys)
    assert code == 0, err
    assert "fit 1 of 2: held-out score" in err and "fit 2 of 2" in err
    assert "train_loss" in err and "train_loss" not in printed  # skorch's table, on stderr
    code, printed, err = _train(argv, capsys)  # capsys is no terminal: quiet
    assert code == 0 and "fit 1 of 2" not in err and "train_loss" not in err + printed
    pipeline = load_model(tmp_path / "m.skcross", kind="pipeline")
    assert pipeline.named_steps["mlp"].verbose == 0  # given back


def test_train_jaad_reads_alphapose_output_too(jaad_sample_dir, tmp_path, capsys):
    poses = convert_layout(read_openpose(jaad_sample_dir / "openpose"), "body25", "coco17")
    results = _as_alphapose(poses, tmp_path / "alphapose-results.json")
    argv = ["--jaad", str(jaad_sample_dir), "--poses", str(results), "--model", "logreg",
            "--out", str(tmp_path / "m.skcross")]  # fmt: skip
    # every pedestrian of the sample crosses: read, filtered, then refused as one class
    line = _fails(argv, capsys, "has no poses of class ['NC', 'LONG']")
    assert "found C: 328" in line
