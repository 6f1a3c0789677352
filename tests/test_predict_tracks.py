"""``skcross predict``'s tracks: which column holds them, what an id may be, and the
filter running along each track in frame order."""

import numpy as np
import pandas as pd
import pytest

from skcross import keypoint_columns
from skcross._cli import main
from skcross.datasets import make_crossing_poses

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
        np.testing.assert_allclose(joined[column], joined[f"{column}_ordered"])
    assert (joined["state_smoothed"] == joined["state_smoothed_ordered"]).all()


def test_a_frame_twice_in_one_track_is_refused_naming_the_rows(tmp_path, capsys):
    table = _poses()
    table.loc[5, "frame"] = 4  # track 7 has frame 4 at rows 4 and 5
    err = _error(table, tmp_path, capsys, "--smooth")
    assert "track 7 has frame 4 in more than one row" in err
    assert "rows with a repeated track and frame: 4, 5." in err.lower()
    # per-frame states need no order: the same table is labelled without --smooth
    assert len(_predict(table, tmp_path)) == len(table)
