"""pose._input.read_keypoints: a pose table's keypoints read and checked once, and every
path of skcross predict (linking, conversion, the model's input, the track model's box)
reading that one description."""

import contextlib
import warnings
from unittest import mock

import numpy as np
import pandas as pd
import pytest

from skcross import convert_layout, load_model
from skcross.deploy import _predict
from skcross.pose import _convert, _input
from skcross.pose._convert import in_model_layout
from skcross.pose._input import read_keypoints
from skcross.pose._layouts import layout_columns
from skcross.tracking import _link, link_tracks

HALPE = layout_columns("halpe26")


@pytest.fixture(scope="module")
def video(jaad_alphapose_path):
    """One real video's AlphaPose table (Halpe-26), as a reader gives it."""
    table = pd.read_parquet(jaad_alphapose_path)
    table = table[table["video"] == table["video"].iloc[0]].reset_index(drop=True)
    table.attrs["layout"] = "halpe26"
    return table


def _predictors(model):
    """Every path of VideoPredictor.predict: linked or by ped_id, compiled or the
    pipeline, without and with the track model's smoothing."""
    for track_column in (None, "ped_id"):
        for compiled in (True, False):
            for smooth in (False, True):
                predictor = _predict.VideoPredictor(
                    model, track_column=track_column, smooth=smooth, smoother="track"
                )
                if not compiled:
                    predictor.predictor, predictor.compiled = model, False
                yield predictor


def test_the_missing_keypoint_rule_and_the_box():
    table = pd.DataFrame(
        {
            "nose_x": [1.0, 0.0, 0.0, np.nan, 4.0],
            "nose_y": [2.0, 0.0, 0.0, 5.0, 6.0],
            "nose_c": [0.9, np.nan, 0.8, 0.9, 0.0],
            "neck_x": [3.0, 0.0, 7.0, np.nan, 0.0],
            "neck_y": [8.0, 0.0, 9.0, np.nan, 0.0],
        }
    )
    keypoints = read_keypoints(table, layout_columns("coco18"), ["nose", "neck"])
    assert keypoints.has_confidence.tolist() == [True, False]
    # confidence NaN or 0: missing; (0, 0) without a confidence: missing; with one: present
    assert keypoints.present.tolist() == [
        [True, True],
        [False, False],
        [True, True],
        [False, False],
        [False, False],
    ]
    np.testing.assert_array_equal(
        keypoints.boxes(),
        [[1, 2, 3, 8], [np.nan] * 4, [0, 0, 7, 9], [np.nan] * 4, [np.nan] * 4],
    )


def test_a_value_that_is_not_a_number_is_refused_with_one_message_by_every_path(video):
    table = video.astype({"neck_x": object})
    table.loc[3, "neck_x"] = "abc"
    message = "src: column 'neck_x' holds values that are not numbers at row(s) 3 "
    with pytest.raises(ValueError) as caught:
        read_keypoints(table, HALPE, source="src")
    assert str(caught.value).startswith(message)
    model = load_model(kind="pipeline")  # COCO-17: the table is converted
    for predictor in _predictors(model):
        with pytest.raises(ValueError) as caught:
            predictor.predict(table, "src")
        assert str(caught.value).startswith(message)
    # the public edges read by the same reader, naming the table
    edge = "The pose table: column 'neck_x' holds values that are not numbers at row(s) 3 "
    for call in (lambda: link_tracks(table), lambda: convert_layout(table, "halpe26", "coco17")):
        with pytest.raises(ValueError) as caught:
            call()
        assert str(caught.value).startswith(edge)


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda t: t.assign(neck_x=t["neck_x"].where(t.index != 4, np.inf)), "infinite values"),
        (lambda t: t.drop(columns="neck_x"), r"lacks the 'halpe26' keypoint columns \['neck_x'\]"),
    ],
)
def test_an_infinite_value_or_an_absent_column_is_refused_alike_by_every_path(video, change, match):
    model = load_model(kind="pipeline")
    messages = set()
    for predictor in _predictors(model):
        with pytest.raises(ValueError, match=match) as caught:
            predictor.predict(change(video), "src")
        messages.add(str(caught.value))
    assert len(messages) == 1  # before: the ped_id path converted or let infinity through


def test_predict_reads_the_table_once_on_every_path(video):
    model = load_model(kind="pipeline")
    spy = mock.Mock(wraps=read_keypoints)
    with contextlib.ExitStack() as stack:
        for module in (_predict, _convert, _input, _link):  # every reader of a table
            stack.enter_context(mock.patch.object(module, "read_keypoints", spy))
        stack.enter_context(warnings.catch_warnings())
        warnings.simplefilter("ignore")
        for predictor in _predictors(model):
            spy.reset_mock()
            assert len(predictor.predict(video, "src")) == len(video)
            assert spy.call_count == 1


def test_keypoints_are_converted_as_the_table_is(video):
    coco17 = layout_columns("coco17")
    converted = in_model_layout(read_keypoints(video, HALPE), HALPE, coco17, source="src")
    table = convert_layout(video, "halpe26", "coco17")
    assert converted.columns is coco17 and converted.has_confidence.all()
    np.testing.assert_array_equal(
        converted.values.reshape(len(video), -1), table[list(coco17.xyc)].to_numpy()
    )
    # a COCO-18 table read as COCO-17 clashes with the neck the conversion makes, either way
    coco18 = convert_layout(video, "halpe26", "coco18")
    for given in (coco18, read_keypoints(coco18, coco17)):
        with pytest.raises(ValueError, match=r"already has the columns \['neck_x', 'neck_y'"):
            in_model_layout(given, coco17, layout_columns("coco18"), source="src")
