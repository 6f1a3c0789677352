"""``skcross predict``'s tracks: which column holds them, what an id may be, and the
filter running along each track in frame order."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from skcross import keypoint_columns
from skcross.cli import main
from skcross.datasets import make_crossing_poses, read_poses
from skcross.tracking import link_tracks

DATA = Path(__file__).parent / "data"

SMOOTHED = ["p_C_smoothed", "p_NC_smoothed", "p_LONG_smoothed"]


def _poses(n=24):
    """A tidy COCO-18 table of ``n`` poses: two tracks of frames 0..n/2-1, in frame order."""
    X, _, _ = make_crossing_poses(n, as_frame=False, random_state=4)
    table = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    table.insert(0, "frame", np.tile(np.arange(n // 2), 2))
    table.insert(0, "track", np.repeat([7, 3], n // 2))
    return table


def _predict(table, tmp_path, *options, name="poses.csv"):
    src = tmp_path / name
    table.to_csv(src, index=False)
    out = tmp_path / f"states_{name}"
    assert main(["predict", str(src), "--out", str(out), "--quiet", *options]) == 0
    return pd.read_csv(out)


def _error(table, tmp_path, capsys, *options):
    src = tmp_path / "bad.csv"
    table.to_csv(src, index=False)
    out = tmp_path / "bad_states.csv"
    assert main(["predict", str(src), "--out", str(out), *options]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("skcross predict: error: "), err
    return err[0]


def test_smoothing_runs_along_each_track_in_frame_order(tmp_path):
    table = _poses()
    in_order = _predict(table, tmp_path, "--smooth", name="ordered.csv")
    backwards = table.iloc[::-1].reset_index(drop=True)  # frames 11, 10, ... 0 per track
    result = _predict(backwards, tmp_path, "--smooth", name="backwards.csv")
    # rows stay in the input's order, and each row gets what it gets in frame order
    assert result["frame"].tolist() == backwards["frame"].tolist()
    key = ["track", "frame"]
    joined = result.merge(in_order, on=key, suffixes=("", "_ordered"), validate="one_to_one")
    for column in SMOOTHED:
        # a float32 forward of one pose in another place of the batch may differ in
        # its last bits (BLAS blocking): equal to float32 rounding, not bit for bit
        np.testing.assert_allclose(joined[column], joined[f"{column}_ordered"], rtol=1e-5)
    assert (joined["state_smoothed"] == joined["state_smoothed_ordered"]).all()


def test_a_frame_twice_in_one_track_is_refused_naming_the_rows(tmp_path, capsys):
    table = _poses()
    table.loc[5, "frame"] = 4  # track 7 has frame 4 at rows 4 and 5
    err = _error(table, tmp_path, capsys, "--smooth")
    assert "track 7 has frame 4 in more than one row" in err
    assert "rows with a repeated track and frame: 4, 5." in err.lower()
    # per-frame states need no order: the same table is labelled without --smooth
    assert len(_predict(table, tmp_path)) == len(table)


PIE_IDS = np.repeat(["5_1_1731", "0_54_239b"], 12)


@pytest.mark.parametrize("out_name", ["s.csv", "s.parquet"])
def test_text_track_ids_are_kept_as_they_are(tmp_path, out_name):
    # PIE / JAAD pedestrian ids: before, refused ('not integers') or, earlier, coerced
    table = _poses().assign(track=PIE_IDS)
    src = tmp_path / "pie.csv"
    table.to_csv(src, index=False)
    out = tmp_path / out_name
    assert main(["predict", str(src), "--out", str(out), "--smooth", "--quiet"]) == 0
    result = pd.read_csv(out) if out_name.endswith(".csv") else pd.read_parquet(out)
    assert result["track"].tolist() == PIE_IDS.tolist()
    # filtered as two tracks: the same numbers as with integer ids for them
    numbered = _predict(_poses(), tmp_path, "--smooth", name="numbered.csv")
    np.testing.assert_allclose(result[SMOOTHED], numbered[SMOOTHED])


@pytest.mark.parametrize(
    "bad, shown",
    [([np.nan, np.nan], "[nan, nan]"), (["", " "], "[nan, ' ']"), ([1.7, 1.2], "['1.7', '1.2']")],
)
def test_missing_or_fractional_track_ids_are_refused(tmp_path, capsys, bad, shown):
    # before: NaN became -9223372036854775808, 1.7 and 1.2 one track 1
    tracks = np.repeat([1.0, 2.0], 12).astype(object)
    tracks[[3, 9]] = bad
    err = _error(_poses().assign(track=tracks), tmp_path, capsys)
    assert "bad.csv: column 'track' has ids that are missing or numbers that are " in err
    assert "row(s) 3, 9 (rows count from 0, header excluded)" in err and shown in err


def test_whole_float_and_mixed_track_ids(tmp_path):
    # whole floats (a Parquet float column) are integers; a mix of numbers and text is text
    floats = _predict(_poses().assign(track=np.repeat([7.0, 3.0], 12)), tmp_path, name="f.csv")
    assert floats["track"].tolist() == np.repeat([7, 3], 12).tolist()
    mixed = np.repeat(["3", "0_54_239b"], 12)
    src = tmp_path / "mixed.parquet"
    _poses().assign(track=mixed).to_parquet(src)
    out = tmp_path / "mixed_states.parquet"
    assert main(["predict", str(src), "--out", str(out), "--quiet"]) == 0
    assert pd.read_parquet(out)["track"].tolist() == mixed.tolist()


def test_one_parquet_file_of_integer_then_text_track_ids(tmp_path, capsys):
    first = _poses().assign(video="a")
    second = _poses().assign(video="b", track=PIE_IDS)
    src = tmp_path / "two.csv"
    pd.concat([second, first]).to_csv(src, index=False)
    out = tmp_path / "two.parquet"
    # text first: the integer ids of the later video are written as their digits
    assert main(["predict", str(src), "--out", str(out), "--quiet"]) == 0
    result = pd.read_parquet(out)
    assert result["track"].tolist() == [*PIE_IDS, *map(str, first["track"])]
    pd.concat([first, second]).to_csv(src, index=False)
    out.unlink()
    assert main(["predict", str(src), "--out", str(out)]) == 2
    assert "video 'b' has text track ids, the videos before it integers" in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture(scope="module")
def jaad_table(jaad_sample_dir, tmp_path_factory):
    """The JAAD sample as ``skcross data jaad`` writes it: 7 pedestrians, ``ped_id``."""
    out = tmp_path_factory.mktemp("jaad") / "jaad.csv"
    args = ["data", "jaad", "--root", str(jaad_sample_dir), "--openpose",
            str(jaad_sample_dir / "openpose"), "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    return out


def test_jaad_pedestrian_ids_are_the_tracks(jaad_table, tmp_path, capsys):
    capsys.readouterr()
    out = tmp_path / "jp.csv"
    assert main(["predict", str(jaad_table), "--out", str(out), "--smooth"]) == 0
    err = capsys.readouterr().err
    assert "has no 'track' column; the pedestrian ids of its 'ped_id' column are the tracks" in err
    result, poses = pd.read_csv(out), pd.read_csv(jaad_table)
    # before: ped_id was dropped and the detections re-linked, 2 of the 7 split in 5 each
    assert result[["video", "track"]].drop_duplicates().shape[0] == 7
    assert result["ped_id"].tolist() == poses["ped_id"].tolist() == result["track"].tolist()
    assert result["state_smoothed"].notna().all()


def test_track_column_none_links_and_a_named_column_is_used(jaad_table, tmp_path, capsys):
    linked = tmp_path / "linked.csv"
    args = ["predict", str(jaad_table), "--out", str(linked), "--track-column", "none"]
    assert main(args) == 0
    assert "the tracks" not in capsys.readouterr().err  # no line about taking ped_id
    result = pd.read_csv(linked)
    assert result["ped_id"].tolist() == pd.read_csv(jaad_table)["ped_id"].tolist()  # carried
    assert pd.api.types.is_integer_dtype(result["track"])  # link_tracks' numbers
    # another column named: its values are the tracks
    table = _poses().rename(columns={"track": "pid"})
    named = _predict(table, tmp_path, "--track-column", "pid", "--smooth", name="pid.csv")
    assert named["track"].tolist() == table["pid"].tolist()
    assert "pid" not in named.columns  # its ids are the track column, not written twice
    # an input 'track' column beside the named one would be lost: refused
    both = table.assign(track=0)
    err = _error(both, tmp_path, capsys, "--track-column", "pid")
    assert "has a 'track' column, and --track-column names 'pid'" in err
    ordered = _predict(_poses(), tmp_path, "--smooth", name="ordered.csv")
    np.testing.assert_allclose(named[SMOOTHED], ordered[SMOOTHED])


def test_track_column_errors(jaad_table, jaad_sample_dir, tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["predict", str(jaad_table), "--out", str(out), "--track-column", "pid"]) == 2
    err = capsys.readouterr().err
    assert "jaad.csv: no column 'pid' for the track ids (--track-column); its columns are" in err
    openpose = str(jaad_sample_dir / "openpose")
    assert main(["predict", openpose, "--out", str(out), "--track-column", "ped_id"]) == 2
    err = capsys.readouterr().err
    assert "'ped_id' (--track-column) names a column of a tidy table; openpose input has" in err
    assert not out.exists()
    # the Python API takes the same rule: a typo is refused, not silently linked
    from skcross import load_model, predict_to_file

    with pytest.raises(ValueError, match="no column 'pid' for the track ids"):
        predict_to_file(jaad_table, out, load_model(), track_column="pid", verbose=0)
    assert not out.exists()


def test_the_api_takes_ped_id_as_the_tracks_as_the_command_line_does(jaad_table, tmp_path, capsys):
    from skcross import load_model, predict_to_file

    api, cli = tmp_path / "api.csv", tmp_path / "cli.csv"
    predict_to_file(jaad_table, api, load_model(), verbose=1)
    assert "the pedestrian ids of its 'ped_id' column are the tracks" in capsys.readouterr().err
    assert main(["predict", str(jaad_table), "--out", str(cli), "--quiet"]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(api), pd.read_csv(cli))
    assert pd.read_csv(api)["track"].tolist() == pd.read_csv(jaad_table)["ped_id"].tolist()


def test_track_column_none_ignores_the_estimators_tracker_ids(tmp_path):
    src = DATA / "ultralytics_csv"  # tracker ids 1, 2, 1, 2
    out = tmp_path / "ids.csv"
    assert main(["predict", str(src), "--out", str(out), "--quiet"]) == 0
    assert pd.read_csv(out)["track"].tolist() == [1, 2, 1, 2]
    linked = tmp_path / "linked.csv"
    assert (
        main(["predict", str(src), "--out", str(linked), "--quiet", "--track-column", "none"]) == 0
    )
    assert pd.read_csv(linked)["track"].tolist() == link_tracks(read_poses(src))["track"].tolist()


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_text_ids_that_read_as_one_number_stay_two_tracks(tmp_path, suffix):
    # "002" and "2" are two pedestrians: neither CSV reading nor the id rule may make
    # them the number 2
    table = _poses().assign(ped_id=np.repeat(["002", "2"], 12)).drop(columns="track")
    src = tmp_path / f"ids{suffix}"
    table.to_csv(src, index=False) if suffix == ".csv" else table.to_parquet(src)
    out = tmp_path / "states.csv"
    assert main(["predict", str(src), "--out", str(out), "--smooth", "--quiet"]) == 0
    result = pd.read_csv(out, dtype={"track": str, "ped_id": str})
    assert result["track"].tolist() == result["ped_id"].tolist() == table["ped_id"].tolist()


def test_a_ped_id_beside_the_track_column_is_carried_with_its_gaps(tmp_path):
    # a tracker's table whose ped_id is filled only where a pedestrian was matched:
    # the tracks are the 'track' column, the ped_id only carried, gaps and all
    ped = np.repeat(["a", "b"], 12).astype(object)
    ped[[0, 13]] = None
    table = _poses().assign(ped_id=ped)
    result = _predict(table, tmp_path, "--smooth", name="partial.csv")
    assert result["track"].tolist() == table["track"].tolist()
    assert result["ped_id"].isna().tolist() == pd.isna(ped).tolist()
    assert result["ped_id"].dropna().tolist() == [v for v in ped if v is not None]


def test_a_numeric_ped_id_with_gaps_goes_into_parquet(tmp_path):
    table = _poses().assign(ped_id=np.where(np.arange(24) % 5 == 0, np.nan, 7.0))
    src = tmp_path / "gaps.csv"
    table.to_csv(src, index=False)
    out = tmp_path / "gaps.parquet"
    assert main(["predict", str(src), "--out", str(out), "--quiet"]) == 0
    result = pd.read_parquet(out)
    assert result["ped_id"].isna().tolist() == table["ped_id"].isna().tolist()


def test_the_cli_and_the_api_number_linked_tracks_alike(tmp_path):
    # three videos: link_tracks numbers within each video, as skcross predict does,
    # so the two outputs join on (video, frame, track)
    src = DATA / "jaad_sample" / "openpose"
    out = tmp_path / "states.csv"
    assert main(["predict", str(src), "--out", str(out), "--quiet"]) == 0
    cli = pd.read_csv(out)
    api = link_tracks(read_poses(src))
    assert cli["video"].nunique() == 3
    assert cli[["video", "frame", "person"]].values.tolist() == (
        api[["video", "frame", "person"]].values.tolist()
    )
    assert cli["track"].tolist() == api["track"].tolist()
    assert api.groupby("video")["track"].min().eq(0).all()


def test_a_model_of_a_custom_layout_links_and_converts_the_poses(tmp_path):
    # the table's keypoint columns are resolved once (its own layout, else the model's):
    # a layout the registry does not know is linked as its registered twin is, and a
    # file's coco18 poses are converted to it by keypoint name
    from sklearn.impute import SimpleImputer
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import Pipeline

    from skcross import (
        KeypointLayout,
        PoseNormalizer,
        StablePoseSelector,
        get_layout,
        predict_to_file,
    )
    from skcross.deploy._predict import VideoPredictor

    mine = KeypointLayout("mine", get_layout("coco18").keypoints)
    X, y, _ = make_crossing_poses(24, as_frame=False, random_state=4)
    steps = [("select", StablePoseSelector(layout=mine)), ("normalize", PoseNormalizer())]
    model = Pipeline([*steps, ("impute", SimpleImputer()), ("clf", LogisticRegression())])
    model.fit(X, y)
    table = _poses().drop(columns="track").assign(video="clip")
    result = VideoPredictor(model, track_column=None).predict(table, "poses")
    linked = link_tracks(table, layout="coco18")["track"]
    assert result["track"].tolist() == linked.tolist() and linked.nunique() > 1
    table.to_csv(tmp_path / "poses.csv", index=False)
    predict_to_file(tmp_path / "poses.csv", tmp_path / "states.csv", model, verbose=0)
    from_file = pd.read_csv(tmp_path / "states.csv")
    assert from_file["track"].tolist() == linked.tolist()
    np.testing.assert_allclose(from_file["p_C"], result["p_C"])


def test_a_folder_whose_files_disagree_on_the_track_column_is_refused(jaad_table, tmp_path):
    from skcross import load_model, predict_to_file

    folder = tmp_path / "tables"
    folder.mkdir()
    table = pd.read_csv(jaad_table)
    table.to_parquet(folder / "a.parquet")  # ped_id only
    table.assign(track=table["ped_id"]).to_parquet(folder / "b.parquet")
    with pytest.raises(ValueError, match="some of its files have a 'track' column and some not"):
        predict_to_file(folder, tmp_path / "out.csv", load_model(), verbose=0)
    # every file with ped_id alone: ped_id are the tracks, as for one file
    (folder / "b.parquet").unlink()
    table.assign(video=table["video"] + "_c").to_parquet(folder / "c.parquet")
    summary = predict_to_file(folder, tmp_path / "out.csv", load_model(), verbose=0)
    assert summary.rows == 2 * len(table)
