"""The benchmark scripts run (``--quick``) and report every contender.

No timing is asserted: the machine and its load decide those. What is
checked is that each script finishes, prints its table and writes JSON with
a row for each contender, the floor, the targets and peak RSS.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

EXPECTED = {
    "bench_inference.py": {
        "single_pose": [
            "skcross compile_pipeline(pipe).predict",
            "onnxruntime run of export_onnx(pipe)",
            "skcross pipe.predict (Pipeline + PoseMLPClassifier)",
            "plain sklearn Pipeline + skorch NeuralNetClassifier",
            "raw torch module forward on features",
            "numpy forward on features [floor]",
        ],
        "batch": [
            "PoseMLPClassifier.predict on features",
            "raw torch module forward on features",
            "plain skorch NeuralNetClassifier.predict on features",
            "skcross compile_pipeline(pipe).predict",
            "onnxruntime run of export_onnx(pipe)",
            "skcross pipe.predict (Pipeline + PoseMLPClassifier)",
            "plain sklearn Pipeline + skorch NeuralNetClassifier",
            "numpy forward on features [floor]",
        ],
    },
    "bench_fast_paths.py": {
        "single_pose": [
            "compiled predict, this checkout",
            "compiled predict, this checkout, no one-row path",
            "numpy forward on a normalized row [floor]",
            "pipe.predict, this checkout",
            "pipe.predict, validate_data for every input",
        ],
    },
    "bench_training.py": {
        "rows": [
            "skcross PoseMLPClassifier.fit",
            "plain skorch NeuralNetClassifier.fit",
            "hand-written torch loop [floor]",
            "sklearn MLPClassifier.fit (same widths, no validation)",
        ],
    },
    "bench_predict.py": {
        "rows": [
            "skcross predict per video (one pass: usable mask and probabilities)",
            "compile_pipeline(pipe).predict_proba (raw poses)",
            "usable_mask + predict_proba (two normalizations, as before)",
            "usable_and_proba (one normalization)",
            "numpy forward on features [floor]",
        ],
    },
    "bench_startup.py": {
        "rows": [
            "skcross predict (the file's predictor: numpy only)",
            "skcross predict --smooth (the predictor and the filter: numpy only)",
            "skcross predict (a file without it: skops + torch)",
            "skcross predict --layout coco18 (refused)",
            "load_model() (the predictor: numpy only)",
            "load_model(kind='pipeline') (skops + torch)",
            "python -c 'import numpy, pandas' [floor]",
        ],
    },
    "bench_features.py": {
        "rows": [
            "skcross FangFeatures.transform",
            "select -> normalize -> FangFeatures (raw poses)",
            "per-pose pure Python reference",
            "write the (n, 396) output once [floor]",
        ],
    },
}


def _quick_run(script, tmp_path):
    """Run ``benchmarks/<script> --quick``; its completed process and its JSON result."""
    out = tmp_path / "result.json"
    completed = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert completed.returncode == 0, completed.stderr
    result = json.loads(out.read_text())
    assert result["quick"] is True
    return completed, result


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_benchmark_quick_run_reports_every_contender(script, tmp_path):
    completed, result = _quick_run(script, tmp_path)
    assert "threads pinned" in completed.stdout
    assert result["environment"]["threads"].startswith("torch.set_num_threads(1)")
    for table, names in EXPECTED[script].items():
        rows = {row["name"]: row for row in result[table]}
        assert list(rows) == names
        floor = [name for name in names if rows[name]["ratio_to_floor"] == 1.0]
        assert result["config"]["floor"] in floor
        for row in rows.values():
            assert row["median_s"] > 0 and row["p25_s"] <= row["median_s"] <= row["p75_s"]
            assert row["name"] in completed.stdout  # printed in the table too
    assert result["targets"] and all(isinstance(t["met"], bool) for t in result["targets"])
    if script == "bench_training.py":
        assert all(row["peak_rss_mb"] > 0 and row["full_fit_s"] > 0 for row in result["rows"])
        assert result["main_job"]["name"] == "main job: skcross compare"
    if script == "bench_predict.py":
        streaming = result["streaming"]
        assert streaming["poses"] > 0 and streaming["peak_rss_mb"] > 0
    assert result["peak_rss_mb"] > 0


def test_filter_evaluation_quick_run_reports_the_three_figures(tmp_path):
    _, result = _quick_run("eval_filter.py", tmp_path)
    names = [row["name"] for row in result["tuning"]]
    assert names[0] == "raw" and len(names) == 1 + len(result["config"]["grid"])
    picked = result["config"]["picked_switch_probability"]
    assert [row["switch_probability"] for row in result["final"]] == [None, picked]
    assert len(result["targets"]) == 3
    assert all(isinstance(t["met"], bool) for t in result["targets"])
    for row in result["final"]:
        assert {"ce_within_15", "rf_mean", "label_switches_on_constant_stretches"} <= set(row)


def test_robustness_evaluation_quick_run_reports_every_goal(tmp_path):
    _, result = _quick_run("eval_robust.py", tmp_path)
    models = result["synthetic"]["models"]
    # --quick: one seed per MLP, and the seed means the goals are judged on
    assert set(models) == {"mlp_s0", "robust_s0", "svm", "hgb_reference", "mlp", "robust"}
    assert models["robust"]["accuracy"] == models["robust_s0"]["accuracy"]
    for figures in (models["mlp_s0"], models["robust_s0"], models["svm"], models["hgb_reference"]):
        bins = [row["bin"] for row in figures["robustness"] if row["breakdown"] == "n_missing"]
        assert bins == ["0", "1", "2", "3", "4+"]
    assert result["jaad"]["root"].endswith("tests/data/jaad_sample")  # never the shared data
    jaad = result["jaad"]["seed 0"]
    answers = sum(sum(counts.values()) for counts in jaad["by_pedestrian"].values())
    assert answers == jaad["n_detections"]
    assert 0.0 <= result["jaad"]["c_recall_filtered"] <= 1.0  # through the filter, per track
    back = jaad["long_with_back_to_camera"]
    assert back["n"] == jaad["predicted"].get("LONG", 0) >= back["n_back_view"]
    assert set(result["topdown_thresholds"]) == {"0.3", "0.1", "0"}
    for name in ("raw", "filtered"):  # partial poses over time
        assert set(result["tracks"][name]) == {
            "accuracy", "accuracy_complete", "accuracy_missing_2_to_4"
        }  # fmt: skip
    assert len(result["targets"]) == 5
    assert all(isinstance(t["met"], bool) for t in result["targets"])


def test_training_size_evaluation_quick_run_reports_every_size_and_seed(tmp_path):
    _, result = _quick_run("eval_training_size.py", tmp_path)
    assert [row["data"].split("(")[0] for row in result["rows"]] == [
        "load_synthetic",
        "make_crossing_poses",
    ]
    assert result["jaad"]["root"].endswith("tests/data/jaad_sample")  # never the shared data
    for row in result["rows"]:
        assert row["n_pedestrians"] <= row["n_poses"]
        assert 0.0 <= row["jaad_c_recall"] <= 1.0
        assert row["ratio"] == row["accuracy_missing_2_to_4"] / row["accuracy_complete"]


def test_calibration_evaluation_quick_run_compares_real_and_synthetic(tmp_path):
    _, result = _quick_run("eval_calibration.py", tmp_path)
    assert result["config"]["real"].endswith("tests/data/jaad_alphapose/poses.parquet")
    assert result["config"]["real_split"] == "train"  # never the val videos
    sets = ["after", "after_alphapose"]
    sets = ["before", *sets] if result["config"]["before_rev"] else sets
    assert list(result["features"]) == sets and list(result["model_on_real_train"]) == sets
    for name in sets:
        for label in ("C", "NC", "LONG"):
            rows = result["features"][name][label]
            for feature in ("shoulder_width", "hip_width", "ankle_spread", "knee_spread"):
                assert rows[feature]["wasserstein"] >= 0 and rows[feature]["n_real"] > 0
            assert 0.0 <= rows["present:knee"]["real_share"] <= 1.0
        scores = result["model_on_real_train"][name]
        assert 0.0 <= scores["balanced_accuracy"] <= 1.0 and set(scores["recall"]) == {
            "C", "NC", "LONG"
        }  # fmt: skip
    assert len(result["targets"]) == 1 and isinstance(result["targets"][0]["met"], bool)


def test_coordinates_evaluation_quick_run(tmp_path):
    completed, result = _quick_run("eval_coordinates.py", tmp_path)
    assert result["root"].endswith("tests/data/jaad_sample")
    for name in ("crop", "image"):  # refused as pixels; declared, the same states
        assert result[name]["refused"] is True
        assert result[name]["unchanged_after"] == 1.0
        assert result[name]["unchanged_before"] < 0.9
    assert result["zeros_unchanged"] == 1.0


def test_track_model_evaluation_quick_run_reports_the_three_contenders(tmp_path):
    completed, result = _quick_run("eval_track_model.py", tmp_path)
    assert set(result["contenders"]) == {"per_pose", "hmm", "track"}
    for figures in result["contenders"].values():
        assert {"val", "train_oof", "tte_val", "tte_train_oof"} <= set(figures)
        assert set(figures["val"]["recall"]) == {"C", "NC", "LONG"}
        assert figures["tte_train_oof"]["n_transitions"] > 0
    assert result["online"]["max_abs_diff"] < 1e-9 and result["online"]["us_per_frame"] > 0
    assert all(isinstance(t["met"], bool) for t in result["targets"])
    assert "track" in completed.stdout and "Targets" in completed.stdout


def test_track_variants_evaluation_quick_run_scores_every_variant_out_of_fold(tmp_path):
    completed, result = _quick_run("eval_track_variants.py", tmp_path)
    results = result["results"]
    assert {"per_pose", "hmm", "track", "calibrated_hmm", "gru16_margin_0"} <= set(results)
    for name, entry in results.items():
        assert name in completed.stdout
        assert set(entry["recall"]) == {"C", "NC", "LONG"}
        assert len(entry["fold_balanced_accuracy"]) == 2
        assert entry["switches_per_100"] >= 0
    # the stacking code path without extra columns is the track model itself
    same = results["track_same_path"]["balanced_accuracy"]
    assert same == pytest.approx(results["track"]["balanced_accuracy"], abs=1e-9)
    assert set(result["paired"]["calibrated_hmm"]) == {"hmm", "track"}
    low, high = result["paired"]["calibrated_hmm"]["hmm"]["ci90"]
    assert low <= high
    # the GRU is causal: one cell step per frame gives the batch output
    assert result["notes"]["gru16_online_max_abs_diff"] < 1e-5


def test_pose_motion_evaluation_quick_run_scores_each_variant_against_both_baselines(tmp_path):
    completed, result = _quick_run("eval_pose_motion.py", tmp_path)
    results = result["results"]
    assert set(results) == {"hmm", "track", *result["variants"]}
    for name, entry in results.items():
        assert name in completed.stdout
        assert set(entry["recall"]) == {"C", "NC", "LONG"}
        assert len(entry["fold_balanced_accuracy"]) == 2
        assert set(result["paired"][name]) == {"hmm", "track"} - {name}
    # the motion features change the track model's output (they are read)
    assert results["motion_legs"]["balanced_accuracy"] != results["track"]["balanced_accuracy"]
    # so do the orientation features and the per-pedestrian weights
    for name in ("orient_widths", "scale_abs", "track_ped_weights"):
        assert results[name]["confusions"] != results["track"]["confusions"], name
    # the confusions count labelled rows read wrong (and those without a state)
    for entry in results.values():
        assert 0 < sum(entry["confusions"].values()) < entry["n_rows"]
        assert entry["confusions"]["no_state"] == entry["n_no_state"]
    assert set(result["auc_c_vs_long"]) >= {"orient_widths", "scale_abs", "track_features"}
    checks = result["self_checks"]
    # causal (a prefix's features are the whole track's) and a gap is not motion ...
    assert max(v for k, v in checks.items() if k.endswith("max_abs_diff")) < 1e-12
    # ... while the same keypoint jump between consecutive frames is
    assert min(v for k, v in checks.items() if k.endswith("without_gap")) > 0.01


def test_real_inputs_evaluation_quick_run_cross_validates_each_variant_inside_train(tmp_path):
    completed, result = _quick_run("eval_real_inputs.py", tmp_path)
    assert result["config"]["data"].endswith("tests/data/jaad_alphapose/poses.parquet")
    variants = result["variants"]
    recipe = "recipe (stable keypoints, synthetic 1/4)"
    assert list(variants) == [
        recipe,
        "stable conf inputs",
        "C not crossing x0",
        "C not crossing as auxiliary class",
    ]
    config = result["config"]
    assert config["replicates"] == 2
    for name, entry in variants.items():
        assert name in completed.stdout
        assert len(entry["folds"]) == config["folds"] * config["replicates"]
        assert len(entry["replicates"]) == config["replicates"]
        mean = entry["mean"]
        assert set(mean["per_pose_recall"]) == {"C", "NC", "LONG"}
        assert set(mean["recall_by_cross"]["per_pose"]) == {
            "C crossing",
            "C not-crossing",
            "LONG crossing",
            "LONG not-crossing",
        }
        for key in ("per_pose_ba", "smoothed_ba", "openpose_c_recall", "agreement_0054"):
            assert 0.0 <= mean[key] <= 1.0
    paired = result["paired"]
    assert set(paired) == {"recipe_seed_spread_per_pose_ba", *list(variants)[1:]}
    for name in list(variants)[1:]:
        pose = paired[name]["per_pose_ba"]
        assert pose["pairs"] == config["folds"] * config["replicates"]
        assert pose["ci95"][0] <= pose["pooled_diff"] <= pose["ci95"][1]
    look = result["recipe_c_to_long_by_pedestrian"]
    assert look["pedestrians"] and "top 10 holders" in look["groups"]
    assert "shoulder_width" in look["pedestrians"][0]


@pytest.fixture
def real_inputs(monkeypatch):
    """``benchmarks/eval_real_inputs.py`` as a module."""
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import eval_real_inputs

    return eval_real_inputs


def _ambiguous_fold():
    import numpy as np
    import pandas as pd

    # pedestrian a: C crossing x4, C not crossing x2; b: NC x3; c: LONG x2, one crossing
    labels = ["C"] * 6 + ["NC"] * 3 + ["LONG"] * 2
    cross = ["crossing"] * 4 + ["not-crossing"] * 5 + ["crossing", "not-crossing"]
    rows = pd.DataFrame(
        {
            "ped_id": ["a"] * 6 + ["b"] * 3 + ["c"] * 2,
            "frame": [0, 1, 2, 3, 4, 5, 0, 1, 2, 0, 1],
            "label_paper": labels,
            "cross": cross,
        }
    )
    X = np.arange(22, dtype=float).reshape(11, 2)
    y = np.array(labels, dtype=object)
    return (rows, X, y), (np.zeros((0, 2)), np.array([], dtype=object))


def test_ambiguous_factors_reweigh_those_frames_and_keep_each_class_total(real_inputs):
    import numpy as np

    real, synthetic = _ambiguous_fold()
    _, y0, w0 = real_inputs.fit_set(real, synthetic, step=1, share=0.0)
    for factor in (0.0, 0.5):
        _, y, w = real_inputs.fit_set(
            real, synthetic, step=1, share=0.0, ambiguous={"c_not_crossing": factor}
        )
        assert y.tolist() == y0.tolist()
        for label in ("C", "NC", "LONG"):  # the class prior stays the recipe's
            assert np.isclose(w[y == label].sum(), w0[y0 == label].sum())
        assert np.allclose(w[4:6], factor * w[0])  # C not crossing, against C crossing
        assert np.allclose(w[6:], w0[6:])
    _, _, w = real_inputs.fit_set(
        real, synthetic, step=1, share=0.0, ambiguous={"long_crossing": 0}
    )
    assert w[9] == 0 and np.isclose(w[10], w0[9] + w0[10])
    with pytest.raises(ValueError, match="every LONG frame weighs 0"):
        real_inputs.reweighted(w0, y0, {"long_crossing": 0.0}, {"long_crossing": y0 == "LONG"})


def test_auxiliary_class_trains_c_not_crossing_apart_and_merges_back_into_c(real_inputs):
    import numpy as np

    real, synthetic = _ambiguous_fold()
    _, y0, w0 = real_inputs.fit_set(real, synthetic, step=1, share=0.0)
    _, y, w = real_inputs.fit_set(real, synthetic, step=1, share=0.0, auxiliary=True)
    (name,) = real_inputs.AUXILIARY
    assert y.tolist() == ["C"] * 4 + [name] * 2 + y0[6:].tolist()
    assert np.allclose(w, w0)  # weighed as the C frames they are
    classes = np.array(sorted(["C", name, "LONG", "NC"]), dtype=object)
    proba = np.array([[0.1, 0.2, 0.3, 0.4]])
    out, out_classes = real_inputs.merged(proba, classes)
    expected = dict(zip(classes, proba[0], strict=True))
    assert out_classes.tolist() == ["C", "LONG", "NC"]
    assert np.allclose(out[0], [expected["C"] + expected[name], expected["LONG"], expected["NC"]])


def test_recall_by_cross_and_paired_interval(real_inputs):
    import numpy as np

    y = np.array(["C", "C", "C", "LONG", "NC"], dtype=object)
    cross = np.array(["crossing", "not-crossing", "not-crossing", "crossing", "not-crossing"])
    predicted = np.array(["C", "LONG", None, "LONG", "NC"], dtype=object)
    recall = real_inputs.recall_by_cross(y, predicted, cross)
    assert recall["C crossing"] == 1.0 and recall["C not-crossing"] == 0.0
    assert recall["LONG crossing"] == 1.0 and np.isnan(recall["LONG not-crossing"])
    videos = np.repeat([f"v{k}" for k in range(10)], 6)
    y = np.tile(np.array(["C", "C", "NC", "NC", "LONG", "LONG"], dtype=object), 10)
    base = y.copy()
    base[::6] = "LONG"  # one C wrong in every video
    same = real_inputs.paired_interval(y, videos, [base], [base])
    assert same == {"pooled_diff": 0.0, "ci95": [0.0, 0.0]}
    better = real_inputs.paired_interval(y, videos, [base], [y])
    assert better["ci95"][0] > 0 and np.isclose(better["pooled_diff"], 0.5 / 3)


def test_real_heads_evaluation_quick_run_scores_offsets_mirror_and_heads_out_of_fold(tmp_path):
    completed, result = _quick_run("eval_real_heads.py", tmp_path)
    assert result["config"]["data"].endswith("tests/data/jaad_alphapose/poses.parquet")
    contenders = result["contenders"]
    for name in ("mlp seed 0", "mlp seed 0 + mirror", "hgb + mirror", "logreg", "svm"):
        assert name in contenders and f"{name}, + offsets" in contenders
        assert name in completed.stdout
    assert "logreg + mirror" not in contenders  # its features are mirror-invariant
    assert "vote mlp seed 0 + svm, + mirror" in contenders
    for entry in contenders.values():
        assert len(entry["folds"]) == result["config"]["folds"]
        assert set(entry["mean"]["per_pose_recall"]) == {"C", "NC", "LONG"}
        for key in ("per_pose_ba", "smoothed_ba", "openpose_c_recall", "agreement_0054"):
            assert 0.0 <= entry["mean"][key] <= 1.0
        # nested: each held-out fold has offsets of its own, fitted on the other folds
        offsets = [fold.get("offsets") for fold in entry["folds"]]
        if entry["offsets"]:
            assert all(o["C"] == 0.0 and set(o) == {"C", "NC", "LONG"} for o in offsets)
        else:
            assert offsets == [None] * len(offsets)
    # the mirror of a mirror-invariant head's features changes nothing; the MLP's does
    assert contenders["mlp seed 0 + mirror"]["folds"] != contenders["mlp seed 0"]["folds"]
    pose = result["summary"]["vote with svm"]["per_pose_ba"]  # paired with the recipe MLP
    assert pose["pairs"] == result["config"]["folds"] and pose["min"] <= pose["mean"] <= pose["max"]


def test_real_data_evaluation_quick_run_reports_cv_val_and_the_estimator_shift(tmp_path):
    _, result = _quick_run("eval_real.py", tmp_path)
    assert result["config"]["data"].endswith("tests/data/jaad_alphapose/poses.parquet")
    assert result["config"]["openpose_sample"].endswith("tests/data/jaad_sample")
    assert "chosen" in result["cv"] and result["config"]["picked"] in result["cv"]
    for entry in result["cv"].values():
        assert len(entry["folds"]) == result["config"]["folds"]
        mean = entry["mean"]
        assert 0.0 <= mean["smoothed_ba"] <= 1.0 and 0.0 <= mean["openpose_c_recall"] <= 1.0
    names = list(result["val"])
    assert names[:2] == [f"recipe {result['config']['picked']!r}", "built-in model (shipped)"]
    assert len(names) == 5  # and the paper MLP, robust and SVM of the README's table
    for entry in result["val"].values():
        for part in ("per_pose", "smoothed"):
            assert set(entry["val"][part]["recall"]) == {"C", "NC", "LONG"}
        paired = entry["openpose"]["paired_0054"]
        assert paired["n_pairs"] > 0 and 0.0 <= paired["agreement"] <= 1.0
    assert len(result["targets"]) == 5
    assert all(isinstance(t["met"], bool) for t in result["targets"])


def test_label_phases_quick_run_splits_each_label_by_the_frames_crossing_field(tmp_path):
    completed, result = _quick_run("eval_label_phases.py", tmp_path)
    assert result["label"] == "label_paper"
    phases = {"crossing", "before", "during", "after", "never"}
    for where in ("train_oof", "val"):
        assert where in completed.stdout
        figures = result[where]
        assert list(figures) == ["per_pose", "hmm", "track"]
        for entry in figures.values():
            rows = entry["phases"]
            assert {row["phase"] for row in rows} <= phases
            for label in {row["label"] for row in rows}:
                share = sum(row["share"] for row in rows if row["label"] == label)
                assert abs(share - 1.0) < 1e-9
            assert all(0.0 <= row["recall"] <= 1.0 for row in rows)
            # making frames right never lowers balanced accuracy
            assert min(entry["ceilings"].values()) >= entry["balanced_accuracy"] - 1e-12
        # the same frames for every contender
        assert len({tuple((r["label"], r["phase"], r["frames"]) for r in e["phases"])
                    for e in figures.values()}) == 1  # fmt: skip


def test_results_file_is_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    from _bench import write_json

    out = tmp_path / "results" / "r.json"
    write_json(out, {"run": 1})
    circular = {}
    circular["self"] = circular
    with pytest.raises(ValueError, match="Circular reference"):
        write_json(out, {"run": 2, "bad": circular})
    assert json.loads(out.read_text()) == {"run": 1}
    assert [p.name for p in out.parent.iterdir()] == ["r.json"]  # no temporary left
