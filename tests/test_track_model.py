"""TrackStateClassifier: a causal track model, batch and online alike, on bad input too."""

import time

import numpy as np
import pandas as pd
import pytest

from skcross.tracking import TrackStateClassifier, load_track_model, save_track_model

STATES = {"C": ((0.6, 0.3, 0.1), 3.0), "NC": ((0.3, 0.6, 0.1), 0.0), "LONG": ((0.2, 0.2, 0.6), 0.3)}


def rows(track, frames, proba, x, *, width=40.0, top=100.0, height=100.0, **extra):
    """A track table: probabilities ``proba`` (n, 3), a box at ``x`` of fixed size."""
    proba = np.broadcast_to(np.asarray(proba, dtype=float), (len(frames), 3))
    return pd.DataFrame(
        {"track": track, "frame": frames, "p_C": proba[:, 0], "p_NC": proba[:, 1],
         "p_LONG": proba[:, 2], "xtl": x, "ytl": top, "xbr": np.add(x, width),
         "ybr": top + height, **extra}
    )  # fmt: skip


def make_tracks(n_tracks=9, n_frames=60, seed=0):
    """Noisy tracks: each one state, probabilities leaning to it, a box moving by it."""
    rng = np.random.default_rng(seed)
    parts = []
    for i in range(n_tracks):
        label = list(STATES)[i % 3]
        p, speed = STATES[label]
        proba = rng.dirichlet(40 * np.asarray(p), size=n_frames)
        x = 100 + speed * np.arange(n_frames) + rng.normal(0, 1, n_frames)
        parts.append(rows(f"t{i}", np.arange(n_frames) + 10 * i, proba, x, label=label))
    return pd.concat(parts, ignore_index=True)


@pytest.fixture(scope="module")
def table():
    return make_tracks()


@pytest.fixture(scope="module")
def model(table):
    return TrackStateClassifier().fit(table, table["label"])


def online(model, rows):
    """update() on every row, in frame order per track; results in the rows' order."""
    model.reset()
    out = np.empty((len(rows), len(model.classes_)))
    ages = np.empty(len(rows))
    box = rows[["xtl", "ytl", "xbr", "ybr"]].to_numpy()
    proba = rows[["p_C", "p_NC", "p_LONG"]].to_numpy()
    for i in np.lexsort((rows["frame"].to_numpy(), pd.factorize(rows["track"])[0])):
        out[i] = model.update(
            rows["track"].iat[i], proba[i], frame=rows["frame"].iat[i], box=box[i]
        )
        ages[i] = model.states_[rows["track"].iat[i]]["age"]
    return out, ages


def assert_same(a, b):
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    np.testing.assert_allclose(np.nan_to_num(a), np.nan_to_num(b), rtol=1e-9, atol=1e-12)


def test_learns_states_from_probabilities_and_motion(table, model):
    held = make_tracks(seed=1)
    assert (model.predict(held) == held["label"].to_numpy()).mean() > 0.9
    assert model.classes_.tolist() == ["C", "LONG", "NC"]
    assert len(model.feature_names_) == model.coef_.shape[1]


def test_motion_alone_separates_crossing_from_standing():
    t = make_tracks()
    t[["p_C", "p_NC", "p_LONG"]] = 1 / 3  # the per-pose model says nothing
    m = TrackStateClassifier().fit(t, t["label"])
    late = t.groupby("track").tail(10)
    pred = m.predict(late)
    assert (pred[late["label"].to_numpy() == "C"] == "C").mean() > 0.9
    assert (pred[late["label"].to_numpy() == "NC"] != "C").mean() >= 0.85
    # without kinematics it cannot
    blind = TrackStateClassifier(box=None).fit(t, t["label"])
    assert (blind.predict(late) == late["label"].to_numpy()).mean() < 0.6


def messy(table):
    """Unsorted rows, frame gaps, unusable poses, NaN boxes, a single-frame track."""
    t = table.copy()
    t = t.drop(index=t.index[(t["frame"] % 17 == 3)])  # gaps
    nan_p = t.index[(t["frame"] % 11 == 5)]
    t.loc[nan_p, ["p_C", "p_NC", "p_LONG"]] = np.nan
    t.loc[t.index[(t["frame"] % 7 == 2)], ["xtl", "xbr"]] = np.nan
    one = t.iloc[[0]].assign(track="single", frame=5)
    return pd.concat([t, one]).sample(frac=1.0, random_state=0).reset_index(drop=True)


def test_batch_equals_online_on_messy_tracks(model, table):
    t = messy(table)
    batch = model.predict_proba(t)
    assert_same(batch, online(model, t)[0])
    assert_same(model.evidence_age(t), online(model, t)[1])
    assert np.isfinite(batch[t["track"].to_numpy() == "single"]).all()


def test_row_order_does_not_matter(model, table):
    t = messy(table)
    order = np.lexsort((t["frame"], t["track"]))
    sorted_rows = t.iloc[order].reset_index(drop=True)
    assert_same(model.predict_proba(t)[order], model.predict_proba(sorted_rows))


def test_duplicate_frames_are_refused_naming_the_track(model, table):
    t = pd.concat([table.iloc[:5], table.iloc[[2]]], ignore_index=True)
    with pytest.raises(ValueError, match=r"track 't0' has frame 2 in more than one row"):
        model.predict_proba(t)
    model.reset()
    model.update("a", [0.5, 0.3, 0.2], frame=3)
    with pytest.raises(ValueError, match="frame 3 does not follow its last frame 3"):
        model.update("a", [0.5, 0.3, 0.2], frame=3)


def test_bad_values_are_refused(model, table):
    with pytest.raises(ValueError, match="integer frame numbers; not at rows"):
        model.predict_proba(table.assign(frame=table["frame"] + 0.5))
    with pytest.raises(ValueError, match="not probabilities"):
        model.predict_proba(table.assign(p_C=2.0))
    with pytest.raises(ValueError, match="no column 'xtl'"):
        model.predict_proba(table.drop(columns="xtl"))
    with pytest.raises(ValueError, match="not probabilities"):
        model.update("b", [0.5, np.nan, 0.5])
    with pytest.raises(ValueError, match="one row of 3"):
        model.update("b", [[0.5, 0.3, 0.2]])


def test_a_gap_is_not_read_as_motion():
    # a box moving 2 px per frame, height 100, with a 9-frame gap: speed stays 0.02 per frame
    frames = np.r_[0:20, 29:40]
    x = 2.0 * frames
    t = rows(0, frames, (0.4, 0.3, 0.3), x, width=50.0, top=0.0, label="C")
    m = TrackStateClassifier(half_lives=(1,), box=("xtl", "ytl", "xbr", "ybr"))
    m.fit(
        pd.concat([t, t.assign(track=1, xtl=0.0, xbr=50.0, label="NC")]), ["C"] * 31 + ["NC"] * 31
    )
    features, _ = m._features(*m._read(t, reset=False))
    speed = features[:, m.feature_names_.index("mean_abs_vx_hl1")]
    assert speed.max() <= 0.02 + 1e-12
    # the row after the gap: the average decayed over 9 empty frames, then one 0.02 observation
    idle = 0.5 ** (9 / m.evidence_half_life)
    assert speed[20] == pytest.approx(idle * 0.5 * speed[19] + 0.5 * 0.02)
    # a gap beyond max_box_gap gives no speed at all: the average only decays
    far = TrackStateClassifier(half_lives=(1,), max_box_gap=5).fit(
        pd.concat([t, t.assign(track=1, xtl=0.0, xbr=50.0, label="NC")]), ["C"] * 31 + ["NC"] * 31
    )
    after_gap = far._features(*far._read(t, reset=False))[0][
        20, m.feature_names_.index("mean_abs_vx_hl1")
    ]
    assert after_gap == pytest.approx(0.5 ** (10 / far.evidence_half_life) * speed[19])


def test_no_evidence_returns_to_the_prior_then_no_state(model):
    frames = np.arange(100)
    p = np.full((100, 3), np.nan)
    p[10:20] = [0.9, 0.05, 0.05]  # usable poses on frames 10-19 only
    t = rows("x", frames, p, 0.0, width=50.0, top=0.0)
    proba = model.predict_proba(t)
    age = model.evidence_age(t)
    assert np.isnan(proba[:10]).all() and np.isnan(age[:10]).all()  # nothing seen yet
    np.testing.assert_array_equal(age[10:20], 0)
    np.testing.assert_array_equal(age[20:], np.arange(1, 81))
    c = list(model.classes_).index("C")
    gap_to_prior = np.abs(proba[19 : 20 + model.max_evidence_age] - model.prior_).max(axis=1)
    # mixed with the prior by the evidence's age: 1/16 of the way left after 4 half-lives
    assert proba[19, c] > 0.8 and gap_to_prior[-1] <= gap_to_prior[0] * 0.5**4 + 1e-12
    assert np.isfinite(proba[19 + model.max_evidence_age]).all()
    assert np.isnan(proba[20 + model.max_evidence_age :]).all()  # past the horizon: no state
    assert_same(proba, online(model, t)[0])


def test_a_million_frame_track_costs_bounded_time_and_memory(table):
    # one horizon and a quick filter: the test's time
    model = TrackStateClassifier(half_lives=(3,), switch_probability=0.1)
    model.fit(table, table["label"])
    n = 1_000_000
    p = np.tile([[0.5, 0.3, 0.2], [0.2, 0.5, 0.3], [0.3, 0.3, 0.4]], (n // 3 + 1, 1))[:n]
    x = 3 * np.sin(np.arange(n) / 50.0)
    t = rows(7, np.arange(n), p, x, width=50.0, top=0.0)
    started = time.perf_counter()
    full = model.predict_proba(t)
    assert time.perf_counter() - started < 60  # a generous bound: about a second alone
    # the memory of the features is finite: the last frames depend on the last ones only
    tail = t.iloc[-3000:]
    assert_same(full[-5:], model.predict_proba(tail)[-5:])
    assert_same(full[-5:], online(model, tail)[0][-5:])


def test_save_and_load_give_the_same_model(model, table, tmp_path):
    path = save_track_model(model, tmp_path / "m.json", metadata={"note": "test"})
    loaded, meta = load_track_model(path, return_metadata=True)
    assert meta == {"note": "test"}
    assert_same(loaded.predict_proba(table), model.predict_proba(table))
    assert loaded.get_params() == model.get_params()
    with pytest.raises(ValueError, match="not a track model file"):
        (tmp_path / "x.json").write_text("{}")
        load_track_model(tmp_path / "x.json")


def test_builtin_track_model_loads_and_agrees_online(table):
    # on real tracks it runs in benchmarks/eval_track_model.py --quick (tests/test_benchmarks.py)
    model, meta = load_track_model(return_metadata=True)
    assert "train" in meta["data"] and meta["per_pose"] in ("builtin", "oof")
    t = messy(table)
    assert set(model.predict(t)) <= {"C", "NC", "LONG", None}
    assert_same(model.predict_proba(t), online(model, t)[0])


def test_out_of_fold_probabilities_for_a_model_fitted_on_real_data(jaad_alphapose_path):
    from skcross.datasets import load_synthetic
    from skcross.models._training import make_trainable_model
    from skcross.tracking.build_track_model import jaad_track_table

    data = load_synthetic(as_frame=True, random_state=0)
    model = make_trainable_model("logreg", "coco18", params={}, random_state=0)
    model.fit(data.data, data.target)
    poses = pd.read_parquet(jaad_alphapose_path)
    as_is = jaad_track_table(poses, model=model, per_pose="builtin")
    oof = jaad_track_table(poses, model=model, per_pose="oof", folds=2)
    assert oof.attrs["per_pose"] == "oof"
    train = (oof["split"] == "train").to_numpy()
    p = ["p_C", "p_NC", "p_LONG"]
    # train videos: from a re-fit that did not see them; val: the model's own
    assert np.abs(oof.loc[train, p].to_numpy() - as_is.loc[train, p].to_numpy()).max() > 0.1
    np.testing.assert_array_equal(oof.loc[~train, p], as_is.loc[~train, p])
    np.testing.assert_array_equal(oof["usable"], np.isfinite(oof[p]).all(axis=1))


def test_the_rebuild_command_writes_a_model_chosen_by_grouped_cv(
    jaad_alphapose_path, tmp_path, monkeypatch
):
    from skcross.tracking import build_track_model

    monkeypatch.setattr(build_track_model, "GRID", {"half_lives": [(1, 4), (2, 8)]})
    monkeypatch.setattr(build_track_model, "SWITCH_GRID", [None, 0.1])
    monkeypatch.setattr(build_track_model, "MARGIN_GRID", [0.0, 0.2])
    out = tmp_path / "track.json"
    args = ["--data", str(jaad_alphapose_path), "--out", str(out), "--folds", "2"]
    assert build_track_model.main(args) == 0
    model, meta = load_track_model(out, return_metadata=True)
    # the built-in per-pose model learned from real train poses: its recipe out of fold
    assert meta["per_pose"] == "oof"
    assert meta["cv_folds"] == "GroupKFold(2) by video" and 0 < meta["cv"]["balanced_accuracy"]
    assert model.half_lives in ((1, 4), (2, 8)) and model.switch_probability in (None, 0.1)


def test_pickle_clone_and_refit_keep_the_model(model, table):
    import pickle

    from sklearn.base import clone

    expected = model.predict_proba(table)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(model)).predict_proba(table), expected)
    refit = clone(model).fit(table, table["label"])  # a seeded refit: the same model
    np.testing.assert_allclose(refit.predict_proba(table), expected, atol=1e-12)


def test_the_box_aspect_ratio_is_a_feature_online_too(table):
    t = table.copy()
    wide = t["label"].to_numpy() == "C"  # crossers' boxes twice as wide
    t.loc[wide, "xbr"] = t.loc[wide, "xtl"] + 80.0
    t[["p_C", "p_NC", "p_LONG"]] = 1 / 3
    t.loc[:, ["xtl", "xbr"]] = t[["xtl", "xbr"]].to_numpy() - t[["xtl"]].to_numpy() + 100.0
    m = TrackStateClassifier().fit(t, t["label"])  # no motion, no probabilities: shape only
    assert "mean_log_aspect_hl16" in m.feature_names_
    assert (m.predict(t)[wide] == "C").mean() > 0.9
    assert_same(m.predict_proba(messy(t)), online(m, messy(t))[0])
    blind = TrackStateClassifier(aspect=False).fit(t, t["label"])
    assert (blind.predict(t)[wide] == "C").mean() < 0.9


def test_a_decision_margin_keeps_the_class_and_update_says_it(table):
    t = messy(table)
    rng = np.random.default_rng(3)
    t[["p_C", "p_NC", "p_LONG"]] = rng.dirichlet([2, 2, 2], len(t))  # flicker
    plain = TrackStateClassifier(switch_probability=None).fit(t, t["label"])
    kept = TrackStateClassifier(switch_probability=None, decision_margin=0.2)
    kept.fit(t, t["label"])
    np.testing.assert_array_equal(plain.predict_proba(t), kept.predict_proba(t))

    def switches(labels):
        s = pd.DataFrame({"track": t["track"], "frame": t["frame"], "y": labels})
        s = s.sort_values(["track", "frame"])
        same = s["track"].to_numpy()[1:] == s["track"].to_numpy()[:-1]
        return int((same & (s["y"].to_numpy()[1:] != s["y"].to_numpy()[:-1])).sum())

    assert switches(kept.predict(t)) < switches(plain.predict(t))
    kept.reset()
    order = np.lexsort((t["frame"].to_numpy(), pd.factorize(t["track"])[0]))
    online_states = np.empty(len(t), dtype=object)
    for i in order:
        r = t.iloc[i]
        kept.update(
            r["track"],
            r[["p_C", "p_NC", "p_LONG"]].to_numpy(dtype=float),
            frame=r["frame"],
            box=r[["xtl", "ytl", "xbr", "ybr"]].to_numpy(dtype=float),
        )
        online_states[i] = kept.states_[r["track"]]["state"]
    np.testing.assert_array_equal(online_states, kept.predict(t))


def test_a_file_from_before_the_aspect_ratio_loads_without_it(model, table, tmp_path):
    import json

    old = TrackStateClassifier(aspect=False).fit(table, table["label"])
    path = save_track_model(old, tmp_path / "old.json")
    content = json.loads(path.read_text())
    del content["params"]["aspect"], content["params"]["decision_margin"]
    path.write_text(json.dumps(content))
    loaded = load_track_model(path)
    assert loaded.aspect is False and loaded.decision_margin == 0.0
    assert_same(loaded.predict_proba(table), old.predict_proba(table))


def test_a_tie_in_cv_goes_to_the_steadier_decision():
    from skcross.tracking.build_track_model import _score

    results = [
        {"balanced_accuracy": 0.7181, "params": {"decision_margin": 0.0}},
        {"balanced_accuracy": 0.7183, "params": {"decision_margin": 0.1}},
        {"balanced_accuracy": 0.7139, "params": {"decision_margin": 0.2}},
    ]
    assert max(results, key=_score)["params"]["decision_margin"] == 0.1
    assert max(results[:1] + results[2:], key=_score)["params"]["decision_margin"] == 0.0


def test_the_scan_filter_is_crossing_state_filter_s_where_every_row_has_evidence():
    """The track model's parallel-scan filter and CrossingStateFilter's step by step
    forward filter are one model: equal on tracks whose frames after the first
    evidence all have it (on a row without evidence the scan keeps the belief
    as it is, where the filter applies its transition)."""
    from skcross.tracking._forward_filter import filter_tracks
    from skcross.tracking._track_model import _forward_filter

    rng = np.random.default_rng(3)
    proba = rng.dirichlet([1.0, 1.0, 1.0], size=300)
    proba[[0, 1, 120, 121, 122]] = np.nan  # before each track's first evidence
    tracks = np.repeat([0, 1, 2], [120, 90, 90])
    starts = np.r_[True, np.diff(tracks) != 0]
    frames = np.concatenate([np.arange(120), np.arange(90), np.arange(90)])
    for s in (0.001, 0.02, 0.3):
        scan = _forward_filter(proba.copy(), starts, s)
        step = filter_tracks(
            proba, tracks, frames, classes=["C", "NC", "LONG"], switch_probability=s
        )
        np.testing.assert_array_equal(np.isnan(scan), np.isnan(step))
        np.testing.assert_allclose(scan, step, rtol=0, atol=1e-12)
