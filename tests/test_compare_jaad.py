"""The harness on the real JAAD + OpenPose sample."""

import pandas as pd
import pytest

from skcross import keypoint_columns
from skcross.cli import main
from skcross.datasets import load_jaad, make_crossing_poses, read_openpose
from skcross.model_selection import compare_models


@pytest.fixture(scope="module")
def real_poses(jaad_sample_dir):
    return load_jaad(jaad_sample_dir, read_openpose(jaad_sample_dir / "openpose"))


def test_compare_on_the_sample_names_the_missing_classes(jaad_sample_dir, real_poses, capsys):
    # the sample's pose-estimated videos only hold crossing (LAT) pedestrians
    present = sorted(set(real_poses["label"]))
    missing = [label for label in ("C", "NC", "LONG") if label not in present]
    assert missing, "the sample now has every class: test a full run instead"
    code = main(
        [
            "compare",
            "--jaad",
            str(jaad_sample_dir),
            "--openpose",
            str(jaad_sample_dir / "openpose"),
            "--quick",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert "JAAD filters:" in err and f"= {len(real_poses)} kept" in err
    assert f"the JAAD label column (--mapping paper) has no poses of class {missing}" in err


def _real_with_synthetic_others(real_poses):
    """Real C poses plus synthetic NC and LONG pedestrians, one pose table."""
    columns = keypoint_columns("coco18", confidence=True)
    real = real_poses.assign(pedestrian=real_poses["video"] + "/" + real_poses["ped_id"])
    synthetic = make_crossing_poses(240, random_state=0, as_frame=True).frame
    synthetic = synthetic[synthetic["label"] != "C"]
    synthetic = synthetic.assign(pedestrian="synthetic/" + synthetic["ped_id"].astype(str))
    both = pd.concat(
        [real[["pedestrian", "label", *columns]], synthetic[["pedestrian", "label", *columns]]],
        ignore_index=True,
    )
    return both[columns], both["label"].to_numpy(dtype=object), both["pedestrian"].to_numpy()


def test_real_openpose_poses_flow_through_every_model(real_poses):
    X, y, groups = _real_with_synthetic_others(real_poses)
    result = compare_models(
        None,
        X,
        y,
        groups=groups,
        cv=3,
        random_state=0,
        param_grids={
            "mlp": {"mlp__hidden_layer_sizes": [(16, 16)], "mlp__max_epochs": [10]},
            "svm": {"svm__C": [1.0]},
            "logreg": {"logreg__C": [1.0]},
        },
    )
    for model in result.models:
        rows = result.predictions[result.predictions["model"] == model]
        assert sorted(rows["sample"]) == list(range(len(y)))
        assert set(rows["y_pred"]) <= {"C", "NC", "LONG"}
    n_groups = len(set(groups))
    message = f"50 folds need at least 50 pedestrians .* the data has {n_groups}"
    with pytest.raises(ValueError, match=message):
        compare_models(["logreg"], X, y, groups=groups, cv=50)
