"""The README's figures are what their sources give.

Figures from fast commands are computed here (the built-in model file and its
metadata, the embedded synthetic set, a synthetic draw); figures from long
benchmarks are compared with the result file the benchmark wrote in
``benchmarks/results/`` (re-run the benchmark, then refresh the README). The
``predict --smooth`` figures on the JAAD sample are run as documented in
``tests/test_predict_user.py::test_readme_states_what_predict_prints``. The
tutorial states no figures of its own: its code runs in
``tests/test_docs_tutorial.py``. The guide's coordinates figures are checked
here too.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from skcross import read_model_metadata
from skcross.models import BUILTIN_MODEL

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


@pytest.fixture(scope="module")
def readme():
    """The README's text with its line breaks as spaces."""
    return " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())


def _result(name):
    payload = json.loads((RESULTS / f"{name}.json").read_text())
    assert not payload["quick"], f"{name}.json is a --quick run"
    return payload


def _row(starts):
    """The cells of the README table row whose first cell starts with ``starts``."""
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    found = [line for line in lines if line.startswith(f"| {starts}")]
    assert len(found) == 1, (starts, found)
    return [cell.strip() for cell in found[0].strip("|").split("|")]


def _scores(scores):
    """Balanced accuracy (3 decimals) and the recalls C, NC, LONG (2), per pose and smoothed."""
    cells = []
    for kind in ("per_pose", "smoothed"):
        cells.append(f"{scores[kind]['balanced_accuracy']:.3f}")
        cells += [f"{scores[kind]['recall'][c]:.2f}" for c in ("C", "NC", "LONG")]
    return cells


@pytest.mark.parametrize(
    "row, source",
    [
        ("paper MLP", "paper MLP (real train, balanced)"),
        ("robust pipeline", "robust (real train, balanced)"),
        ("SVM on Fang features", "SVM on Fang features (real train, balanced)"),
        ("the same recipe with the generator before its calibration", "recipe 'chosen'"),
    ],
)
def test_the_real_pose_table_is_eval_real_s_result(readme, row, source):
    recorded = _result("real")["val"][source]["val"]
    assert _row(row)[1:] == _scores(recorded)


def test_the_builtin_model_figures_are_its_file_and_metadata(readme):
    meta = read_model_metadata()
    scores = meta["scores"]
    assert _row("**built-in model**")[1:] == _scores(scores)
    per_pose, smoothed = (scores[k]["balanced_accuracy"] for k in ("per_pose", "smoothed"))
    assert f"are not reached: {per_pose:.3f} per pose, {smoothed:.3f} smoothed" in readme
    assert f"C recall {scores['per_pose']['recall']['C']:.2f}" in readme
    assert (
        f"On the {scores['n_test']:,} poses of the {scores['n_test_videos']} val videos" in readme
    )
    pedestrians = meta["data"]["sources"]["real"]["n_pedestrians"]
    assert f"every other frame of the {pedestrians} pedestrians" in readme
    assert f"default.skcross`, {BUILTIN_MODEL.stat().st_size / 1e6:.2f} MB with its" in readme
    import zipfile

    with zipfile.ZipFile(BUILTIN_MODEL) as archive:
        shapes = [
            np.load(archive.open(f"predictor/weight_{i}.npy")).shape
            for i in range(sum(n.startswith("predictor/weight_") for n in archive.namelist()))
        ]
    widths = [shapes[0][1]] + [shape[0] for shape in shapes]  # torch's (out, in)
    assert f"{'→'.join(map(str, widths))} net as float32 weights" in readme


def test_the_track_model_table_and_prose_are_eval_track_model_s_result(readme):
    result = _result("track_model")
    contenders = result["contenders"]
    for row, name in (
        ("per-pose model", "per_pose"),
        ("`CrossingStateFilter`", "hmm"),
        ("`TrackStateClassifier`", "track"),
    ):
        c = contenders[name]
        recall = " / ".join(f"{c['val']['recall'][k]:.2f}" for k in ("C", "NC", "LONG"))
        tte = c["tte_train_oof"]
        assert _row(row)[1:] == [
            f"{c['val']['balanced_accuracy']:.3f}",
            recall,
            f"{c['train_oof']['balanced_accuracy']:.3f}",
            f"{tte['n_within']}",
            f"{tte['rf_median']:g}",
            f"{tte['switches_per_100']:.1f}",
        ], row
    hmm, track = contenders["hmm"], contenders["track"]
    assert f"(s = {result['hmm_switch_probability']:g} by CV)" in readme
    ht, tt = hmm["tte_train_oof"], track["tte_train_oof"]
    assert (
        f"({track['train_oof']['balanced_accuracy']:.3f} against "
        f"{hmm['train_oof']['balanced_accuracy']:.3f}, {tt['switches_per_100']:.1f} against "
        f"{ht['switches_per_100']:.1f} switches, median RF {tt['rf_median']:g} against "
        f"{ht['rf_median']:g}; {tt['n_within']} against {ht['n_within']} confident estimations"
    ) in readme
    online = result["online"]
    assert f"{online['us_per_frame']:.0f} µs of CPU per frame" in readme
    assert f"CrossingStateFilter.update {online['hmm_us_per_frame']:.0f} µs" in readme
    assert online["max_abs_diff"] < 1e-13 and "to 1e-13" in readme
    assert f"({result['n_train_rows']:,} poses" in readme
    assert f"{hmm['tte_val']['n_transitions']} transitions on val" in readme


def test_the_filter_figures_are_eval_filter_s_result(readme):
    raw, filtered = _result("filter")["final"]
    assert (raw["name"], filtered["switch_probability"]) == ("raw", 0.001)
    assert f"on {raw['n_sequences']} synthetic state changes" in readme
    assert f"within 15 frames {raw['ce_within_15']} → {filtered['ce_within_15']}" in readme
    assert f"mean response frame {raw['rf_mean']:.2f} → {filtered['rf_mean']:.2f}" in readme
    switches = [r["label_switches_on_constant_stretches"] for r in (raw, filtered)]
    ratio = switches[0] / switches[1]
    assert f"constant stretches {switches[0]:,} → {switches[1]:,} ({ratio:.1f}× fewer)" in readme


def test_the_linker_figure_is_eval_tracks_result(readme):
    result = _result("tracks")
    row = next(r for r in result["rows"] if r["params"] == result["config"]["defaults"])
    assert f"`link_tracks` gives {row['agreement_default']:.3f} of the JAAD-matched" in readme


def test_the_synthetic_robustness_figures_are_eval_robust_s_result(readme):
    result = _result("robust")
    models = result["synthetic"]["models"]

    def accuracies(name):
        m = models[name]
        return (
            f"{m['accuracy']:.3f} ({m['accuracy_complete']:.3f}, "
            f"{m['accuracy_missing_2_to_4']:.3f})"
        )

    robust = models["robust"]
    assert (
        f"pipeline scores accuracy {robust['accuracy']:.3f} (complete poses "
        f"{robust['accuracy_complete']:.3f}, missing 2-4 stable keypoints "
        f"{robust['accuracy_missing_2_to_4']:.3f})"
    ) in readme
    assert f"the SVM on Fang features {accuracies('svm')}" in readme
    assert f"the paper MLP {accuracies('mlp')}" in readme
    kept = result["targets"][0]
    assert kept["target"].startswith("robust: accuracy missing 2-4")
    assert f"keep {kept['value']:.2f} of the complete-pose accuracy" in readme
    jaad = result["jaad"]
    assert f"reads {jaad['c_recall']:.2f} of them as C" in readme
    assert f"{jaad['c_recall_filtered']:.2f} through `CrossingStateFilter`" in readme
    assert jaad["answered_with_shoulders"] == 1.0 and "answers every detection with both" in readme
    assert f"{result['synthetic']['n_poses']:,} poses less the unusable ones" in readme


def test_the_synthetic_set_figures_are_load_synthetic_s(readme):
    from skcross.datasets import load_synthetic, make_crossing_poses
    from skcross.pose._input import keypoint_xy
    from skcross.pose._layouts import STABLE_KEYPOINTS, layout_columns

    X, y, _ = load_synthetic()
    counts = {c: int((y == c).sum()) for c in ("C", "NC", "LONG")}
    assert (
        f"# {len(y):,} synthetic COCO-18 poses ({counts['C']:,} C, {counts['NC']:,} NC, "
        f"{counts['LONG']:,} LONG)"
    ) in readme

    def complete(X):  # all nine stable keypoints present, by the missing-keypoint rule
        return ~np.isnan(keypoint_xy(X, layout_columns("coco18"), STABLE_KEYPOINTS)).any(
            axis=(1, 2)
        )

    assert f"{complete(X).mean():.0%}".replace("%", " %") + " have all nine stable" in readme
    X, _, _ = make_crossing_poses(2000, estimator="openpose", random_state=0)
    assert f"about {1 - complete(X).mean():.0%}".replace("%", " %") + " miss a stable" in readme


def test_the_guide_s_coordinates_figures_are_eval_coordinates_result():
    result = _result("coordinates")
    guide = " ".join((ROOT / "docs" / "guide.rst").read_text(encoding="utf-8").split())
    image, crop = (
        f"{result[k]['unchanged_before']:.0%}".replace("%", " %") for k in ("image", "crop")
    )
    assert f"only {image} (x / 1920, y / 1080) and {crop} (box-relative)" in guide
    assert result["image"]["unchanged_after"] == result["crop"]["unchanged_after"] == 1.0


def test_the_real_data_prose_is_eval_real_s_result(readme):
    result = _result("real")
    cv = result["cv"]
    mirror = cv["chosen"]["mean"]["smoothed_ba"] - cv["no mirror"]["mean"]["smoothed_ba"]
    assert f"the mirror flips were worth {100 * mirror:.1f} points (smoothed)" in readme
    thresholds = {cv[k]["mean"]["smoothed_ba"] for k in cv if k.startswith("min_confidence")}
    thresholds = {f"{v:.2f}" for v in thresholds | {cv["chosen"]["mean"]["smoothed_ba"]}}
    assert len(thresholds) == 1 and f"({thresholds.pop()} smoothed)" in readme
    by_low = result["confidence"]["thresholds"]["0.3"]["by_low_keypoints"]
    assert (
        f"are answered at {by_low['3+']['accuracy']:.2f} accuracy against "
        f"{by_low['0']['accuracy']:.2f} for the others"
    ) in readme
    openpose = result["val"]["recipe 'chosen'"]["openpose"]
    pairs = openpose["paired_0054"]
    assert f"agree {pairs['agreement']:.0%}".replace("%", " %") in readme
    assert f"of the time ({pairs['n_pairs']} pairs)" in readme
    assert f"are read as C {openpose['c_recall']:.2f} of the time" in readme
    usable = read_model_metadata()["scores"]["usable"]
    assert f"(per pose over the usable poses, {100 * usable:.1f} %;" in readme


def test_the_third_search_s_figures_are_eval_real_heads_summary(readme):
    summary = _result("real_heads")["summary"]
    seeds = summary["mlp_per_pose_ba_by_seed"].values()

    def pose(idea):
        return summary[idea]["per_pose_ba"]

    offsets, bound = pose("offsets (nested)")["mean"], pose("offsets bound (on the held-out fold)")
    assert f"fitted out of fold, lose {-offsets:.3f} per pose" in readme
    assert f"held-out fold itself add only {bound['mean']:.3f}" in readme
    assert f"Mirror averaging at test time adds {pose('mirror averaging')['mean']:.3f}" in readme
    vote = pose("vote with svm")
    assert f"adds {vote['mean']:.3f} ({vote['gains']} of {vote['pairs']} pairs)" in readme
    assert f"less than the {max(seeds) - min(seeds):.3f} the MLP's seed alone" in readme


def test_the_compiled_predictor_s_single_pose_time_is_bench_inference_s(readme):
    rows = {r["name"]: r for r in _result("inference")["single_pose"]}
    seconds = rows["skcross compile_pipeline(pipe).predict"]["median_s"]
    assert f"one pose in ~{round(seconds * 1e6, -1):.0f} µs" in readme


def test_the_shipped_model_s_openpose_figures_are_eval_real_s_on_the_vendored_sample(
    readme, jaad_sample_dir, jaad_alphapose_path, monkeypatch
):
    """eval_real's OpenPose check, run on the vendored copies (the JAAD sample's OpenPose
    poses and the AlphaPose poses of video 0054's same pedestrian-frames)."""
    import warnings

    import pandas as pd

    from skcross import load_model

    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    import eval_real

    alphapose = pd.read_parquet(jaad_alphapose_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        shift = eval_real.openpose_shift(load_model(kind="pipeline"), jaad_sample_dir, alphapose)
    pairs = shift["paired_0054"]
    assert (
        f"the shipped model: agreement {pairs['agreement']:.2f} on the {pairs['n_pairs']} "
        f"pairs, C {shift['c_recall']:.3f})"
    ) in readme


def test_the_start_up_figures_are_bench_startup_s_result(readme):
    rows = {row["name"]: row["median_s"] for row in _result("startup")["rows"]}

    def median(starts):
        (name,) = [name for name in rows if name.startswith(starts)]
        return rows[name]

    assert (
        f"`skcross predict` of the vendored sample {median('skcross predict (the file'):.2f} s "
        f"(`--smooth` {median('skcross predict --smooth'):.2f} s) and `load_model()` "
        f"{median('load_model() '):.2f} s, against "
        f"{median('skcross predict (a file without'):.1f} s and "
        f"{median('load_model(kind='):.1f} s through skops"
    ) in readme


def test_the_pose_motion_table_is_eval_pose_motion_s_result():
    """benchmarks/README's table of eval_pose_motion.py: each row's balanced accuracy,
    recalls and paired difference with the track model (and its bootstrap interval)."""
    result = _result("pose_motion")
    rows = {
        "HMM": "hmm",
        "track model": "track",
        "+ knees and ankles": "motion_legs",
        "+ ankles": "motion_ankles",
        "+ knees and ankles, x and y apart": "motion_legs_xy",
        "+ knees, ankles, wrists, x and y": "motion_legs_wrists_xy",
        "+ knees and ankles, x and y, torso scale": "motion_legs_xy_torso",
        "+ knees' and ankles' spread": "spread_legs",
        "+ shoulder and hip widths": "orient_widths",
        "+ shoulders' left-right order": "orient_order",
        "+ widths and order": "orient_all",
        "+ box scale change magnitude": "scale_abs",
        "+ widths, order, scale magnitude": "orient_all_scale_abs",
        "track model, weights 1/n per pedestrian": "track_ped_weights",
        "track model, weights 1/sqrt(n) per pedestrian": "track_ped_sqrt_weights",
        "+ widths and order, weights 1/sqrt(n)": "orient_all_ped_sqrt_weights",
    }
    assert set(rows.values()) == set(result["results"])
    lines = (ROOT / "benchmarks" / "README.md").read_text(encoding="utf-8").splitlines()
    table = {}
    start = next(i for i, line in enumerate(lines) if line.startswith("`eval_pose_motion.py` ("))
    for line in lines[start:]:
        cells = [c.strip() for c in line.strip("|").split("|")] if line.startswith("| ") else []
        if cells and cells[0] in rows:
            table.setdefault(cells[0], cells)
    assert set(table) == set(rows)
    for label, name in rows.items():
        entry, cells = result["results"][name], table[label]
        assert cells[1] == f"{entry['balanced_accuracy']:.3f}", label
        assert cells[2] == " / ".join(f"{entry['recall'][c]:.2f}" for c in ("C", "NC", "LONG"))
        if name != "track":
            paired = result["paired"][name]["track"]
            low, high = paired["ci90"]
            assert cells[3] == f"{paired['mean']:+.3f} ({low:+.3f}..{high:+.3f})", label


def test_the_fourth_search_s_figures_are_the_ambiguous_frames_runs(readme):
    ambiguous_c, ambiguous_long = _result("real_ambiguous_c"), _result("real_ambiguous_long")
    best = ambiguous_long["paired"]["both x0"]["per_pose_ba"]
    spread = ambiguous_long["paired"]["recipe_seed_spread_per_pose_ba"]
    assert spread == ambiguous_c["paired"]["recipe_seed_spread_per_pose_ba"]  # the same recipe
    assert not any(
        row["wins"]
        for run in (ambiguous_c, ambiguous_long)
        for name, row in run["paired"].items()
        if not name.startswith("recipe_")
    )
    low, high = best["ci95"]
    assert f"adds {best['mean']:.4f} per pose" in readme
    assert f"seed spread ({spread:.4f})" in readme
    assert f"interval of {low:+.3f} to {high:+.3f}".replace("-", "−", 1) in readme
    recalls = [  # the C frames not crossing: the recipe and every way of training them
        entry["mean"]["recall_by_cross"]["per_pose"]["C not-crossing"]
        for entry in ambiguous_c["variants"].values()
    ]
    assert f"recall of {min(recalls):.2f}-{max(recalls):.2f} whatever their weight" in readme
    groups = ambiguous_c["recipe_c_to_long_by_pedestrian"]["groups"]
    read_long, read_c = groups["C frames read LONG"], groups["C frames read C"]
    assert f"shoulder width {read_long['shoulder_width']:.2f} torso" in readme
    assert f"against {read_c['shoulder_width']:.2f} for C frames read right" in readme
    assert f"{read_long['crossing']:.0%} of them are crossing frames".replace("%", " %") in readme
