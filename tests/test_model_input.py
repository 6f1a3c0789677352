"""pose._input.model_input: the columns a fitted model reads from a pose table's keypoints,
read once (read_keypoints)."""

import numpy as np
import pandas as pd
import pytest

from skcross import keypoint_columns
from skcross.pose._input import model_input, read_keypoints
from skcross.pose._layouts import layout_columns

COCO18 = layout_columns("coco18")


def _table(n=3, seed=0):
    xy = keypoint_columns("coco18")
    values = np.random.default_rng(seed).uniform(1, 100, (n, len(xy)))
    return pd.DataFrame(values, columns=xy, index=[10, 11, 12][:n]).assign(score=0.9)


def test_a_model_fitted_on_names_reads_them_in_order_as_a_frame_or_an_array():
    table = _table()
    names = ["neck_y", "neck_x", "r_hip_x", "r_hip_y"]
    keypoints = read_keypoints(table, COCO18)
    frame, added = model_input(keypoints, table, names, 4, source="t.csv")
    assert added == [] and list(frame.columns) == names and list(frame.index) == [0, 1, 2]
    array, _ = model_input(keypoints, table, names, 4, source="t.csv", as_array=True)
    np.testing.assert_array_equal(array, table[names].to_numpy())


def test_missing_confidences_are_added_and_a_missing_column_named():
    table = _table()
    table.loc[11, ["neck_x", "neck_y"]] = np.nan
    X, added = model_input(read_keypoints(table, COCO18), table, None, 54, source="t.csv")
    assert X.shape == (3, 54) and len(added) == 18 and added[1] == "neck_c"
    assert X[:, 5].tolist() == [1.0, 0.0, 1.0]  # neck_c: 0 where it is missing
    # a fitted column that is not a keypoint's (the box's) comes from the table
    names = ["neck_x", "ytl"]
    with pytest.raises(ValueError, match=r"t\.csv: lacks the columns \['ytl'\] that m was "):
        model_input(read_keypoints(table, COCO18), table, names, 2, source="t.csv", model="m")
    X, _ = model_input(
        read_keypoints(table, COCO18), table.assign(ytl=5), names, 2, source="t", as_array=True
    )
    assert X[:, 1].tolist() == [5.0, 5.0, 5.0]


def test_a_value_that_is_not_a_number_is_named_as_reading_by_name_names_it():
    table = _table().astype({"neck_x": object})
    table.loc[11, "neck_x"] = "abc"
    with pytest.raises(ValueError, match="t.csv: column 'neck_x' holds values that are not num"):
        read_keypoints(table, COCO18, source="t.csv")
