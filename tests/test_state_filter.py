"""CrossingStateFilter on hand-made probability streams, and end to end on synthetic sequences."""

import numpy as np
import pytest
import torch

from skcross import keypoint_columns, make_paper_pipeline
from skcross.datasets import load_synthetic, make_crossing_sequences
from skcross.metrics import tte_report
from skcross.tracking import CrossingStateFilter

CLASSES = np.array(["C", "NC", "LONG"])
C, NC, LONG = [0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8]


def _labels(proba):
    return CLASSES[np.asarray(proba).argmax(axis=1)]


def _noisy(state, n, rng, spread=0.15):
    """``n`` rows whose argmax is ``state`` but whose values jitter."""
    rows = np.clip(np.asarray(state) + rng.uniform(-spread, spread, size=(n, 3)), 0.01, None)
    rows[:, np.argmax(state)] += 0.3
    return rows / rows.sum(axis=1, keepdims=True)


def test_a_constant_stream_stays_and_grows_confident():
    proba = _noisy(NC, 50, np.random.default_rng(0))
    assert (_labels(proba) == "NC").all()
    filtered = CrossingStateFilter().filter(proba)
    assert (_labels(filtered) == "NC").all()
    assert (filtered[5:, 1] > proba[5:, 1]).all()


@pytest.mark.parametrize("blip", [LONG, [0.02, 0.03, 0.95]])
def test_a_single_frame_blip_is_suppressed(blip):
    proba = np.array([NC] * 20 + [blip] + [NC] * 20)
    filtered = CrossingStateFilter().filter(proba)
    assert (_labels(filtered) == "NC").all()


def test_a_sustained_change_is_followed_within_a_few_frames():
    proba = np.array([NC] * 60 + [C] * 30)
    labels = _labels(CrossingStateFilter().filter(proba))
    followed = 60 + np.flatnonzero(labels[60:] == "C")[0]
    assert 60 < followed <= 65  # not at once (that is the blip), but soon
    assert (labels[followed:] == "C").all()
    # a larger switch probability follows sooner
    faster = _labels(CrossingStateFilter(switch_probability=0.1).filter(proba))
    assert 60 + np.flatnonzero(faster[60:] == "C")[0] < followed


def test_nan_frames_propagate_the_prior():
    s = 0.05
    proba = np.array([[np.nan] * 3] * 2 + [NC] * 10 + [[np.nan] * 3] * 40 + [C])
    filtered = CrossingStateFilter(switch_probability=s).filter(proba)
    # nothing known yet: no belief, so no state (not the uniform prior's argmax, 'C')
    assert np.isnan(filtered[:2]).all() and np.isfinite(filtered[2:]).all()
    # the first usable pose starts from the uniform prior, as if it were the first frame
    np.testing.assert_allclose(
        filtered[2:], CrossingStateFilter(switch_probability=s).filter(proba[2:])
    )
    previous = filtered[11]
    np.testing.assert_allclose(filtered[12], (1 - s) * previous + s / 2 * (1 - previous))
    # a long gap drifts toward uniform, and the next frame is believed
    assert filtered[51].max() - filtered[51].min() < 0.05
    assert _labels(filtered[[52]])[0] == "C"


def test_online_update_equals_the_batch_filter_on_interleaved_tracks():
    rng = np.random.default_rng(1)
    proba = np.vstack([_noisy(NC, 30, rng), _noisy(C, 30, rng)])
    proba[[7, 40]] = np.nan
    tracks = rng.choice(["a", "b", "c"], size=len(proba))
    batch = CrossingStateFilter().filter(proba, tracks=tracks)
    online = CrossingStateFilter()
    rows = np.array([online.update(t, p) for t, p in zip(tracks, proba, strict=True)])
    np.testing.assert_array_equal(rows, batch)
    assert set(online.states_) == {"a", "b", "c"}
    np.testing.assert_array_equal(online.states_["a"], batch[tracks == "a"][-1])


def test_tracks_are_filtered_independently():
    rng = np.random.default_rng(2)
    a, b = _noisy(NC, 25, rng), _noisy(LONG, 25, rng)
    proba = np.empty((50, 3))
    proba[0::2], proba[1::2] = a, b  # interleaved, as in a table sorted by frame
    tracks = np.tile([3, 9], 25)
    together = CrossingStateFilter().filter(proba, tracks=tracks)
    np.testing.assert_array_equal(together[0::2], CrossingStateFilter().filter(a))
    np.testing.assert_array_equal(together[1::2], CrossingStateFilter().filter(b))
    # one track: b's rows would pull a's belief
    assert not np.allclose(CrossingStateFilter().filter(proba)[0::2], together[0::2])


def test_no_belief_before_a_tracks_first_usable_pose_online():
    smoother = CrossingStateFilter()
    assert np.isnan(smoother.update("a", [np.nan] * 3)).all()
    assert np.isnan(smoother.states_["a"]).all()
    np.testing.assert_allclose(smoother.update("a", LONG), LONG)  # the uniform prior times LONG
    assert np.isfinite(smoother.update("a", [np.nan] * 3)).all()  # then the belief carries


def test_reset_forgets_every_track():
    smoother = CrossingStateFilter()
    first = smoother.update("a", LONG)
    for _ in range(10):
        smoother.update("a", NC)
    assert smoother.reset() is smoother and smoother.states_ == {}
    np.testing.assert_array_equal(smoother.update("a", LONG), first)


def test_column_order_only_names_the_classes():
    proba = np.array([NC] * 10 + [LONG] + [C] * 10)
    order = [2, 0, 1]
    filtered = CrossingStateFilter().filter(proba)
    permuted = CrossingStateFilter(classes=CLASSES[order]).filter(proba[:, order])
    np.testing.assert_allclose(permuted, filtered[:, order])


@pytest.mark.parametrize(
    ("proba", "match"),
    [
        ([[0.5, 0.5]], r"one column per class \['C', 'NC', 'LONG'\]; got shape \(1, 2\)"),
        ([NC, [0.5, 0.6, -0.1]], "1 row.* are not probabilities .* row 1"),
        ([[1.2, 0.0, -0.2]], "not probabilities"),
        ([[0.3, 0.3, 0.3]], "summing to 1"),
        ([[0.5, np.nan, 0.5]], r"row 0: \[0.5, nan, 0.5\]"),
        ([[np.inf, 0.0, 0.0]], "not probabilities"),
    ],
)
def test_bad_probability_rows_are_named(proba, match):
    with pytest.raises(ValueError, match=match):
        CrossingStateFilter().filter(proba)
    with pytest.raises(ValueError, match=match.replace("row 1", "row 0")):
        CrossingStateFilter().update("a", proba[-1])


def test_bad_parameters_and_shapes():
    with pytest.raises(ValueError, match="tracks must have one value per row"):
        CrossingStateFilter().filter([NC, NC], tracks=[1, 2, 3])
    with pytest.raises(ValueError, match=r"tracks has missing values at rows \[1\]"):
        CrossingStateFilter().filter([NC, NC], tracks=["a", None])
    with pytest.raises(ValueError, match="proba_row must be one row"):
        CrossingStateFilter().update("a", [NC])
    for s in (0, 1, 1.5):
        with pytest.raises(ValueError, match="switch_probability"):
            CrossingStateFilter(switch_probability=s).filter([NC])
    with pytest.raises(ValueError, match="at least 2 distinct classes"):
        CrossingStateFilter(classes=("C", "C", "NC")).filter([NC])
    assert CrossingStateFilter().filter(np.empty((0, 3))).shape == (0, 3)


def _switches_on_constant_stretches(frames, labels):
    frames = frames.assign(_pred=labels).sort_values(["ped_id", "frame"])
    same = frames.ped_id.to_numpy()[1:] == frames.ped_id.to_numpy()[:-1]
    constant = same & (frames.label.to_numpy()[1:] == frames.label.to_numpy()[:-1])
    return int((constant & (frames._pred.to_numpy()[1:] != frames._pred.to_numpy()[:-1])).sum())


def test_end_to_end_on_synthetic_sequences_fewer_switches_no_fewer_responses():
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        X, y, _ = load_synthetic()
        model = make_paper_pipeline(hidden_layer_sizes=(64,), max_epochs=10, random_state=0)
        model.fit(X, y)
        frames = make_crossing_sequences(20, frames_after=39, random_state=3)
        proba = model.predict_proba(frames[keypoint_columns("coco18", confidence=True)].to_numpy())
    finally:
        torch.set_num_threads(previous)
    classes = np.asarray(model.classes_)
    smoother = CrossingStateFilter(classes=tuple(classes))
    filtered = smoother.filter(proba, tracks=frames.ped_id.to_numpy())
    raw_labels, filtered_labels = classes[proba.argmax(1)], classes[filtered.argmax(1)]
    raw = tte_report(None, frames, predictions=raw_labels).summary()
    smooth = tte_report(None, frames, predictions=filtered_labels).summary()
    assert smooth["n_sequences"] == raw["n_sequences"] == 20
    assert smooth["n_within"] >= raw["n_within"]
    raw_switches = _switches_on_constant_stretches(frames, raw_labels)
    assert _switches_on_constant_stretches(frames, filtered_labels) * 3 <= raw_switches


def test_frames_order_each_track_whatever_the_row_order():
    rng = np.random.default_rng(3)
    proba = np.vstack([_noisy(NC, 12, rng), _noisy(C, 12, rng)])
    tracks = np.repeat(["a", "b"], 12)
    frames = np.tile(np.arange(12), 2)
    in_order = CrossingStateFilter().filter(proba, tracks=tracks)
    shuffled = rng.permutation(len(proba))
    filtered = CrossingStateFilter().filter(
        proba[shuffled], tracks=tracks[shuffled], frames=frames[shuffled]
    )
    np.testing.assert_allclose(filtered, in_order[shuffled])  # back in the input's row order
    # without frames the rows are taken as given: another (backward in time) answer
    assert not np.allclose(
        CrossingStateFilter().filter(proba[shuffled], tracks=tracks[shuffled]), in_order[shuffled]
    )


def test_a_frame_twice_in_one_track_is_refused_naming_the_rows():
    proba = np.array([NC] * 5)
    frames = [0, 1, 1, 2, 0]
    tracks = ["a", "a", "a", "a", "b"]
    with pytest.raises(ValueError, match=r"track 'a' has frame 1 in more than one row.* 1, 2\.$"):
        CrossingStateFilter().filter(proba, tracks=tracks, frames=frames)
    # the same frame in two tracks is two pedestrians, not a repeat
    CrossingStateFilter().filter(proba, tracks=tracks, frames=[0, 1, 2, 3, 0])
    with pytest.raises(ValueError, match="frames must have one value per row"):
        CrossingStateFilter().filter(proba, frames=[0, 1])
