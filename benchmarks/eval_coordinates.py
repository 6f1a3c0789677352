"""What 0..1 coordinates did to the states, before and after they had to be declared.

The JAAD + OpenPose sample (``load_jaad``: pixels, with the pedestrians'
boxes), rewritten as a pose pipeline might write it:

- ``crop``: relative to the box, ``(x - xtl) / box width``, ``(y - ytl) / box height``;
- ``image``: ``x / 1920``, ``y / 1080``.

For each, the share of the pixel poses' states (built-in model, usable poses)
that stay the same:

- ``before``: read as they are (what skcross did before it knew the unit; the
  selector's ``coordinates="normalized"`` reads them so today);
- ``refused``: whether the default (``coordinates="pixels"``) refuses them;
- ``after``: declared, brought back with :func:`skcross.to_pixels`.

And ``zeros``: the detections of the OpenPose sample without confidences, each
keypoint OpenPose did not find written as (0, 0) (as OpenPose and MMPose
write it): the share of the states with confidences that stay the same
(0.932 before (0, 0) meant "not found", at commit cfb784b; 1.0 since).

Run: ``python benchmarks/eval_coordinates.py [--quick] [--json out.json]``.
"""

import _bench
import numpy as np


def _states(model, table):
    return np.asarray(model.predict(table), dtype=object)


def _zeros_unchanged(root, model):
    """Share of the sample's states unchanged when its missing keypoints are (0, 0)
    and it has no confidences (``skcross predict`` fills them in as 1 / 0). The
    model's confidence threshold is set aside on both sides: without confidences
    nothing is below it, and the question here is the (0, 0) convention alone."""
    import copy

    import pandas as pd

    from skcross import convert_layout, keypoint_columns, usable_mask

    model = copy.deepcopy(model).set_params(select__min_confidence=None)
    from skcross.datasets import read_openpose
    from skcross.pose._input import model_input, read_keypoints
    from skcross.pose._layouts import layout_columns

    poses = read_openpose(root / "openpose")
    layout, target = poses.attrs["layout"], model.named_steps["select"].layout
    columns = keypoint_columns(target, confidence=True)
    full = convert_layout(poses[keypoint_columns(layout, confidence=True)], layout, target)
    zeros = convert_layout(poses[keypoint_columns(layout)].fillna(0.0), layout, target)
    # the confidences skcross predict fills in
    keypoints = read_keypoints(zeros, layout_columns(target))
    filled = pd.DataFrame(model_input(keypoints, zeros, None, len(columns), source="")[0],
                          columns=columns)  # fmt: skip
    states = [
        np.where(usable_mask(model, X[columns]), model.predict(X[columns]), None)
        for X in (full, filled)
    ]
    return float(np.mean(states[0] == states[1]))


def main(argv=None):
    parser = _bench.base_parser(__doc__.splitlines()[0])
    args = parser.parse_args(argv)
    print(_bench.pin_threads(args.threads))
    import warnings

    from skcross import keypoint_columns, load_model, to_pixels, usable_mask
    from skcross.datasets import load_jaad

    root = _bench.jaad_sample_root(quick=args.quick)
    table = load_jaad(root, root / "openpose")
    model = load_model(kind="pipeline")
    layout = model.named_steps["select"].layout
    xy = [c for c in keypoint_columns(layout) if c in table.columns]
    xs, ys = [c for c in xy if c.endswith("_x")], [c for c in xy if c.endswith("_y")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        usable = usable_mask(model, table)
        base = _states(model, table)[usable]
        width = (table["xbr"] - table["xtl"]).to_numpy()[:, None]
        height = (table["ybr"] - table["ytl"]).to_numpy()[:, None]
        crop, image = table.copy(), table.copy()
        crop[xs] = (table[xs].to_numpy() - table[["xtl"]].to_numpy()) / width
        crop[ys] = (table[ys].to_numpy() - table[["ytl"]].to_numpy()) / height
        image[xs] = table[xs].to_numpy() / 1920
        image[ys] = table[ys].to_numpy() / 1080
        rows = {}
        for name, variant, declared in (
            ("crop", crop, {"coordinates": "crop-normalized"}),
            ("image", image, {"coordinates": "image-normalized", "image_size": (1920, 1080)}),
        ):
            try:
                model.predict(variant)
                refused = False
            except ValueError as error:
                refused = "lie in [0, 1]" in str(error)
            model.set_params(select__coordinates="normalized")
            before = _states(model, variant)[usable]
            model.set_params(select__coordinates="pixels")
            after = _states(model, to_pixels(variant, **declared))[usable]
            rows[name] = {
                "unchanged_before": float(np.mean(before == base)),
                "refused": bool(refused),
                "unchanged_after": float(np.mean(after == base)),
                "C_share_before": float(np.mean(before == "C")),
                "LONG_share_before": float(np.mean(before == "LONG")),
            }
    result = {
        "quick": args.quick,
        "environment": _bench.environment(f"torch.set_num_threads({args.threads})"),
        "root": str(root),
        "zeros_unchanged": _zeros_unchanged(root, model),
        "poses": int(usable.sum()),
        "C_share_pixels": float(np.mean(base == "C")),
        "LONG_share_pixels": float(np.mean(base == "LONG")),
        **rows,
    }
    print(f"{result['poses']} usable JAAD sample poses, built-in model")
    print(f"{'rewritten as':<14}{'unchanged before':>18}{'refused':>9}{'unchanged after':>17}")
    for name, row in rows.items():
        print(
            f"{name:<14}{row['unchanged_before']:>18.1%}{str(row['refused']):>9}"
            f"{row['unchanged_after']:>17.1%}"
        )
    zeros = result["zeros_unchanged"]
    print(f"keypoints not found written as (0, 0), no confidences: {zeros:.1%} unchanged")
    _bench.write_json(args.json or _bench.REPO_ROOT / "benchmarks/results/coordinates.json", result)
    return result


if __name__ == "__main__":
    main()
