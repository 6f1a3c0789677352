"""``skcross predict`` as a user meets it: the summary line, the filter's and the
linker's settings, declared coordinates, --plot, and bad input refused with a
message that says what to do."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import skcross
from skcross import keypoint_columns, make_logreg_baseline
from skcross.cli import main
from skcross.datasets import make_crossing_poses, read_openpose
from skcross.tracking import link_tracks

ROOT = Path(__file__).resolve().parents[1]
SUMMARY = re.compile(
    r"skcross predict: (?P<poses>[\d,]+) poses in (?P<tracks>[\d,]+) track\(s\): (?P<counts>.*?)"
    r"(?P<smoothed> \(smoothed\))?; (?P<usable>[\d.]+)% usable; .*?(?P<ms>[\d.]+) ms per pose"
)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    # fast, and it gives all three states on the JAAD sample (a tiny MLP says C to all)
    X, y, _ = make_crossing_poses(1500, as_frame=False, random_state=0)
    pipe = make_logreg_baseline().fit(X, y)
    path = tmp_path_factory.mktemp("model") / "model.skops"
    skcross.save_model(pipe, path)
    return path


@pytest.fixture(scope="module")
def sample(jaad_sample_dir):
    return jaad_sample_dir / "openpose"


def _run(args, capsys):
    try:
        code = main(["predict", *map(str, args)])
    except SystemExit as usage_error:
        code = usage_error.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _ok(args, capsys):
    code, out, err = _run(args, capsys)
    assert code == 0, err
    return out


def test_summary_line_counts_what_was_written(sample, model_file, tmp_path, capsys):
    out_file = tmp_path / "states.csv"
    printed = _ok([sample, "--out", out_file, "--model", model_file, "--smooth"], capsys)
    result = pd.read_csv(out_file)
    match = SUMMARY.search(printed)
    assert match, printed
    assert int(match["poses"].replace(",", "")) == len(result)
    assert int(match["tracks"]) == len(result.groupby(["video", "track"]))
    counts = dict(re.findall(r"(C|NC|LONG|no state) ([\d,]+)", match["counts"]))
    expected = result["state_smoothed"].fillna("no state").value_counts()
    assert {k: int(v.replace(",", "")) for k, v in counts.items()} == expected.to_dict()
    assert match["smoothed"]
    assert float(match["usable"]) == pytest.approx(100 * result["usable"].mean(), abs=0.05)
    assert float(match["ms"]) > 0
    quiet = _ok([sample, "--out", tmp_path / "q.csv", "--model", model_file, "--quiet"], capsys)
    assert quiet == ""


def test_switch_probability_reaches_the_filter(sample, model_file, tmp_path, capsys):
    def switches(*extra):
        out = tmp_path / f"s{len(extra)}.csv"
        _ok([sample, "--out", out, "--model", model_file, "--smooth", *extra], capsys)
        table = pd.read_csv(out).dropna(subset=["state_smoothed"])
        changed = table.groupby(["video", "track"])["state_smoothed"].apply(
            lambda s: int((s != s.shift()).sum() - 1)
        )
        return changed.sum()

    assert switches("--switch-probability", "0.3") > switches()
    code, _, err = _run(
        [sample, "--out", tmp_path / "x.csv", "--switch-probability", "0.1"], capsys
    )
    assert code != 0 and "add --smooth" in err
    code, _, err = _run([sample, "--out", tmp_path / "x.csv", "--smooth",
                         "--switch-probability", "1.5"], capsys)  # fmt: skip
    assert code == 2 and "between 0 and 1" in err


def test_a_smoother_without_smooth_is_refused(sample, tmp_path, capsys):
    out = tmp_path / "x.csv"
    code, _, err = _run([sample, "--out", out, "--smoother", "track"], capsys)
    assert code == 2 and "--smoother track chooses the --smooth model: add --smooth." in err
    assert not out.exists()


def test_a_file_that_is_not_parquet_is_named(tmp_path, capsys):
    bad = tmp_path / "poses.parquet"
    bad.write_bytes(b"video,frame\n0001,1\n")  # a CSV under a Parquet name
    code, _, err = _run([bad, "--out", tmp_path / "x.csv"], capsys)
    assert code == 2 and f"{bad}: not a readable Parquet file (" in err


def test_linker_settings_reach_link_tracks(sample, model_file, tmp_path, capsys):
    out = tmp_path / "linked.csv"
    _ok([sample, "--out", out, "--model", model_file, "--max-distance", "0.05", "--max-gap", "1"],
        capsys)  # fmt: skip
    got = pd.read_csv(out)
    poses = read_openpose(sample)
    expected = pd.concat(
        [link_tracks(part, max_distance=0.05, max_gap=1) for _, part in poses.groupby("video")]
    )
    assert got["track"].tolist() == expected["track"].tolist()
    default = tmp_path / "default.csv"
    _ok([sample, "--out", default, "--model", model_file], capsys)
    n_tracks = lambda t: len(t.groupby(["video", "track"]))  # noqa: E731
    assert n_tracks(got) > n_tracks(pd.read_csv(default))
    code, _, err = _run([sample, "--out", out, "--max-gap", "0"], capsys)
    assert code == 2


def _table(sample):
    poses = read_openpose(sample)
    return poses[[c for c in poses.columns if not c.endswith("_c")]]


def test_normalized_tables_are_refused_or_declared(sample, model_file, tmp_path, capsys):
    pixels = _table(sample)
    xs = [c for c in pixels.columns if c.endswith("_x")]
    ys = [c for c in pixels.columns if c.endswith("_y")]
    unit = pixels.copy()
    unit[xs] = pixels[xs] / 1920
    unit[ys] = pixels[ys] / 1080
    pixels.to_csv(tmp_path / "pixels.csv", index=False)
    unit.to_csv(tmp_path / "unit.csv", index=False)
    base = ["--model", model_file, "--track-column", "none"]
    _ok([tmp_path / "pixels.csv", "--out", tmp_path / "p.csv", *base], capsys)
    code, _, err = _run([tmp_path / "unit.csv", "--out", tmp_path / "u.csv", *base], capsys)
    assert code != 0 and "lie in [0, 1]" in err and "--coordinates" in err
    assert not (tmp_path / "u.csv").exists()
    _ok([tmp_path / "unit.csv", "--out", tmp_path / "u.csv", *base,
         "--coordinates", "image-normalized", "--image-size", "1920x1080"], capsys)  # fmt: skip
    expected, got = pd.read_csv(tmp_path / "p.csv"), pd.read_csv(tmp_path / "u.csv")
    assert (got["state"].fillna("") == expected["state"].fillna("")).all()
    assert got["track"].tolist() == expected["track"].tolist()
    # an isotropic normalization is read as it is, once declared
    square = pixels.copy()
    square[xs + ys] = pixels[xs + ys] / 2000
    square.to_csv(tmp_path / "square.csv", index=False)
    _ok([tmp_path / "square.csv", "--out", tmp_path / "sq.csv", *base,
         "--coordinates", "normalized"], capsys)  # fmt: skip
    assert (
        pd.read_csv(tmp_path / "sq.csv")["state"].fillna("") == expected["state"].fillna("")
    ).all()
    # the declarations' own needs, before the model loads
    for extra, message in (
        (["--coordinates", "image-normalized"], "needs the frame size"),
        (["--coordinates", "crop-normalized"], "box columns"),
        (["--image-size", "1920x1080"], "--image-size is for"),
    ):
        code, _, err = _run([tmp_path / "unit.csv", "--out", tmp_path / "e.csv", *base, *extra],
                            capsys)  # fmt: skip
        assert code != 0 and message in err, (extra, err)


def test_plot_writes_a_figure_per_track_and_a_summary(sample, model_file, tmp_path, capsys):
    poses = read_openpose(sample / "video_0066").iloc[:12]
    table = poses.assign(track=np.arange(len(poses)) % 3, label="C")  # 3 tracks, labelled
    table.to_csv(tmp_path / "poses.csv", index=False)
    figures = tmp_path / "figures" / "new"  # a missing folder is created
    out = tmp_path / "states.csv"
    _ok([tmp_path / "poses.csv", "--out", out, "--model", model_file, "--smooth",
         "--plot", figures], capsys)  # fmt: skip
    written = sorted(p.name for p in figures.iterdir())
    assert written == [
        "_manifest.json",
        "summary.png",
        *(f"video_0066_track-{track}.png" for track in range(3)),
    ]
    code, _, err = _run([sample, "--out", out, "--frames", tmp_path], capsys)
    assert code != 0 and "add --plot" in err


def test_plot_draws_over_the_frames(sample, model_file, tmp_path, capsys):
    from matplotlib.image import imread, imsave

    poses = read_openpose(sample / "video_0066").iloc[:6]
    poses.to_csv(tmp_path / "poses.csv", index=False)
    frames = tmp_path / "frames" / "video_0066"
    frames.mkdir(parents=True)
    for frame in poses["frame"]:  # a dark frame, any zero padding
        imsave(frames / f"{frame:05d}.png", np.zeros((1080, 1920, 3), dtype=np.uint8))
    blank, over = tmp_path / "blank", tmp_path / "over"
    run = [tmp_path / "poses.csv", "--model", model_file, "--track-column", "none"]
    _ok([*run, "--out", tmp_path / "a.csv", "--plot", blank], capsys)
    _ok([*run, "--out", tmp_path / "b.csv", "--plot", over, "--frames", tmp_path / "frames"],
        capsys)  # fmt: skip
    on_blank = imread(blank / "video_0066_track-0.png")[..., :3]
    on_frames = imread(over / "video_0066_track-0.png")[..., :3]
    assert on_blank.shape == on_frames.shape
    # the skeleton panels (the lower half) are dark where the frames are drawn
    half = on_blank.shape[0] // 2
    assert on_frames[half:].mean() < on_blank[half:].mean() - 0.2


def test_predict_without_plot_does_not_import_matplotlib(sample, model_file, tmp_path):
    script = (
        "import sys; from skcross.cli import main; "
        f"main(['predict', {str(sample)!r}, '--out', {str(tmp_path / 'o.csv')!r}, "
        f"'--model', {str(model_file)!r}, '--quiet']); "
        "print('matplotlib' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=ROOT, check=True)  # fmt: skip
    assert done.stdout.strip().splitlines()[-1] == "False"


def test_video_files_get_run_a_pose_estimator_first(tmp_path, capsys):
    video = tmp_path / "clip.mp4"
    video.write_bytes(b"\x00\x00\x00\x18ftypmp42")
    folder = tmp_path / "videos"
    folder.mkdir()
    (folder / "a.avi").write_bytes(b"RIFF")
    for source in (video, folder):
        code, _, err = _run([source, "--out", tmp_path / "o.csv"], capsys)
        assert code != 0
        assert "Run a pose estimator first" in err and "OpenPose *_keypoints.json" in err


def test_table_without_keypoint_columns_is_an_error(tmp_path, capsys):
    table = pd.DataFrame({"video": ["v"], "frame": [0], "a": [1.0], "b": [2.0]})
    table.to_csv(tmp_path / "t.csv", index=False)
    code, _, err = _run([tmp_path / "t.csv", "--out", tmp_path / "o.csv"], capsys)
    assert code != 0 and "no keypoint columns" in err and "'a', 'b'" in err
    # in Python: a model fitted on a pose table refuses one without keypoint columns
    bunch = make_crossing_poses(90, as_frame=True, random_state=0)
    X, y = bunch.data, bunch.target
    pipe = make_logreg_baseline().fit(X, y)
    unnamed = pd.DataFrame(X.to_numpy(), columns=[f"v{i}" for i in range(X.shape[1])])
    with pytest.raises(ValueError, match=r"no keypoint columns of layout 'coco18'.*'v0'"):
        pipe.predict(unnamed)


def test_out_in_a_missing_folder_is_created(sample, model_file, tmp_path, capsys):
    # the rule of skcross._io: missing parent folders of an output are created
    for out in (tmp_path / "a" / "b" / "states.csv", tmp_path / "c" / "d" / "states"):
        _ok([sample, "--out", out, "--model", model_file, "--quiet"], capsys)
        assert out.exists()
    data = tmp_path / "e" / "f" / "poses.csv"
    assert main(["data", "synth", "--n", "30", "--out", str(data)]) == 0
    assert data.exists()


def test_readme_states_what_predict_prints(jaad_sample_dir, tmp_path, capsys, monkeypatch):
    """The README's predict --smooth figures are what its documented commands print
    with the built-in model today: run here and compared with the text, never pinned
    to an older model's output (rebuild the model, then refresh the README)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(
        r"<!-- predict-smooth-figures -->(.*?)<!-- /predict-smooth-figures -->", text, re.S
    )
    assert block, "README lacks the marked predict --smooth figures"
    commands = re.findall(r"^skcross (.*)$", block[1], re.M)
    assert [c.split()[:2] for c in commands] == [["data", "jaad"], ["predict", "jaad.csv"]]
    monkeypatch.chdir(tmp_path)
    root = jaad_sample_dir.resolve()
    printed = ""
    for command in commands:
        args = command.replace("tests/data/jaad_sample", str(root)).split()
        assert main(args) == 0
        printed = capsys.readouterr().out
    match = SUMMARY.search(printed)
    assert match, printed
    switches = re.search(r"label switches [\d,]+ -> [\d,]+ smoothed", printed)[0]
    accuracy = re.search(r"accuracy [\d.]+ -> [\d.]+\s+smoothed", printed)[0]
    prose = " ".join(block[1].split())
    assert switches in prose, (switches, prose)
    assert accuracy in prose, (accuracy, prose)
    # the same command with the track model, as the text says
    assert main([*args, "--smoother", "track"]) == 0
    printed = capsys.readouterr().out
    switches = re.search(r"label switches ([\d,]+) -> ([\d,]+) smoothed", printed)
    accuracy = re.search(r"accuracy [\d.]+ -> ([\d.]+)\s+smoothed", printed)
    track = f"`--smoother track` gives {switches[1]} -> {switches[2]} and {accuracy[1]}"
    assert track in prose, (track, prose)


def test_keypoint_columns_of_every_layout_have_edges():
    for name in skcross.available_layouts():
        layout = skcross.get_layout(name)
        assert layout.edges, name
        assert {kp for edge in layout.edges for kp in edge} == set(layout.keypoints)
        assert all(a != b for a, b in layout.edge_indices())
    with pytest.raises(ValueError, match="edges must be pairs of its keypoints"):
        skcross.KeypointLayout("mine", ("a", "b"), edges=(("a", "c"),))
    assert keypoint_columns("coco18")[:2] == ["nose_x", "nose_y"]


def test_crop_normalized_table_with_boxes(jaad_sample_dir, model_file, tmp_path, capsys):
    from skcross.datasets import load_jaad

    table = load_jaad(jaad_sample_dir, jaad_sample_dir / "openpose")
    table = table[[c for c in table.columns if c != "label"]]
    xs = [c for c in table.columns if c.endswith("_x")]
    ys = [c for c in table.columns if c.endswith("_y")]
    crop = table.copy()
    width = (table["xbr"] - table["xtl"]).to_numpy()[:, None]
    height = (table["ybr"] - table["ytl"]).to_numpy()[:, None]
    crop[xs] = (table[xs].to_numpy() - table[["xtl"]].to_numpy()) / width
    crop[ys] = (table[ys].to_numpy() - table[["ytl"]].to_numpy()) / height
    table.to_csv(tmp_path / "pixels.csv", index=False)
    crop.to_csv(tmp_path / "crop.csv", index=False)
    base = ["--model", model_file, "--quiet"]
    _ok([tmp_path / "pixels.csv", "--out", tmp_path / "p.csv", *base], capsys)
    code, _, err = _run([tmp_path / "crop.csv", "--out", tmp_path / "c.csv", *base], capsys)
    assert code != 0 and "lie in [0, 1]" in err
    _ok([tmp_path / "crop.csv", "--out", tmp_path / "c.csv", *base,
         "--coordinates", "crop-normalized"], capsys)  # fmt: skip
    expected, got = pd.read_csv(tmp_path / "p.csv"), pd.read_csv(tmp_path / "c.csv")
    assert (got["state"].fillna("") == expected["state"].fillna("")).all()
    np.testing.assert_allclose(got["p_C"], expected["p_C"], atol=1e-6)


def test_the_summary_accuracy_skips_rows_without_a_label():
    from skcross.deploy._predict_report import RunSummary

    # JAAD's mappings leave the rows they do not label empty: no label, not a wrong answer
    states, labels = ["C", "C", "NC", "C"], ["C", "", "NC", None]
    result = pd.DataFrame(
        {
            "video": "v",
            "frame": range(4),
            "track": 0,
            "usable": True,
            "state": states,
            "label": labels,
        }
    )
    summary = RunSummary()
    summary.add("v", result)
    assert "accuracy 1.000 (on 'label')" in summary.line()


def test_normalized_coordinates_with_the_compiled_predictor_say_which_model_to_load():
    from skcross import load_model
    from skcross.deploy._predict_report import declare_coordinates

    with pytest.raises(ValueError, match=r"load_model\(kind='pipeline'\).*CompiledPipeline"):
        declare_coordinates(load_model(), "normalized")
    pipeline = declare_coordinates(load_model(kind="pipeline"), "normalized")
    assert pipeline.get_params()["select__coordinates"] == "normalized"


def test_ctrl_c_while_plotting_keeps_the_previous_output(sample, model_file, tmp_path, monkeypatch):
    from skcross import load_model, predict_to_file
    from skcross.deploy import _predict_to_file

    out = tmp_path / "states.csv"
    out.write_text("the previous run's output\n")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(_predict_to_file, "write_plots", interrupted)
    with pytest.raises(KeyboardInterrupt):
        predict_to_file(sample, out, load_model(model_file), plot=tmp_path / "plots", verbose=0)
    assert out.read_text() == "the previous run's output\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["states.csv"]  # nothing half-written


def test_a_model_of_a_richer_layout_reads_poses_that_lack_only_what_it_does_not_read(
    sample, jaad_alphapose_path, tmp_path, capsys
):
    # trained on Halpe-26 (the JAAD AlphaPose set): BODY_25 has no Halpe 'head' or small
    # toes, which the model does not read, and every stable keypoint (as every layout has)
    from skcross.datasets import load_pose_table
    from skcross.models import make_trainable_model

    X, y, _ = load_pose_table(jaad_alphapose_path, label_column="label_paper")
    model = make_trainable_model("logreg", X.attrs["layout"]).fit(X, y)
    path = tmp_path / "halpe.skcross"
    skcross.save_model(model, path)
    out = tmp_path / "op.csv"
    code, _, err = _run([sample, "--out", out, "--model", path, "--quiet"], capsys)
    assert code == 0, err
    table = pd.read_csv(out)
    assert table["usable"].mean() > 0.5 and set(table["state"]) <= {"C", "NC", "LONG"}


def test_the_summary_and_the_pictures_count_an_unusable_pose_as_no_state():
    from skcross.deploy._predict_report import RunSummary

    usable = pd.array([True, True, pd.NA, False], dtype="boolean")  # NA: not usable either
    states = ["C", "NC", "LONG", "LONG"]
    result = pd.DataFrame(
        {"video": "v", "frame": range(4), "track": 0, "usable": usable, "state": states}
    ).assign(label="C")
    summary = RunSummary()
    summary.add("v", result)
    line = summary.line()
    assert "C 1, NC 1, no state 2" in line and "label switches 1" in line
    assert "accuracy 0.500 (on 'label')" in line  # over the two usable poses
    from skcross.metrics import plot_state_summary, plot_track_states

    plot_track_states(result)  # a nullable usable column with NA draws
    ax = plot_state_summary(result)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["C", "NC", "no state"]
