"""``skcross data``: write a labelled pose table (synthetic or JAAD) to CSV.

::

    skcross data synth --out poses.csv [--n 5000] [--seed 0] [--layout coco18]
    skcross data synth --out tracks.csv --sequences 40 [--fps 30]
    skcross data jaad --root JAAD --openpose OPENPOSE_DIR --out poses.csv
    skcross data jaad --root JAAD --alphapose video_0054.json ... --out poses.csv
"""

import sys

import pandas as pd

from ..pose._layouts import available_layouts
from ._jaad import MAPPINGS, load_jaad
from ._readers import read_alphapose
from ._sequences import make_crossing_sequences
from ._synthetic import load_synthetic, make_crossing_poses

__all__ = ["register"]


def _counts(labels):
    counts = pd.Series(labels).value_counts()
    return ", ".join(f"{k} {int(counts.get(k, 0))}" for k in ("C", "NC", "LONG"))


def _synth(args):
    kw = dict(layout=args.layout, with_confidence=not args.no_confidence)
    if args.sequences is not None:
        table = make_crossing_sequences(args.sequences, fps=args.fps, random_state=args.seed, **kw)
        what = f"{args.sequences} tracks, {len(table)} frames"
    else:
        if args.n is None:
            bunch = load_synthetic(as_frame=True, random_state=args.seed, **kw)
        else:
            bunch = make_crossing_poses(args.n, as_frame=True, random_state=args.seed, **kw)
        table = bunch.frame
        what = f"{len(table)} poses of {table.ped_id.nunique()} pedestrians"
    table.to_csv(args.out, index=False)
    print(f"wrote {what} ({_counts(table.label)}) to {args.out}")
    return 0


def _jaad(args):
    if args.openpose is not None:
        poses = args.openpose
    else:
        # one results file per video, named after it (video_0054.json)
        tables = [read_alphapose(p) for p in args.alphapose]
        poses = pd.concat(tables, ignore_index=True)
        poses.attrs = {
            "layout": tables[0].attrs["layout"],
            "frames": sorted({f for t in tables for f in t.attrs["frames"]}),
        }
    try:
        data, report = load_jaad(
            args.root,
            poses,
            mapping=args.mapping,
            min_box_width=args.min_box_width,
            drop_occluded=None if args.drop_occluded == "none" else args.drop_occluded,
            min_mean_confidence=args.min_mean_confidence,
            min_keypoint_confidence=args.min_keypoint_confidence,
            layout=args.layout,
            videos=args.videos,
            return_report=True,
        )
    except (FileNotFoundError, ValueError) as exc:
        print(f"skcross data jaad: {exc}", file=sys.stderr)
        return 1
    print(report)
    data.to_csv(args.out, index=False)
    print(f"wrote {len(data)} poses of {data.ped_id.nunique()} pedestrians to {args.out}")
    return 0


def register(subparsers):
    """Add ``skcross data synth`` and ``skcross data jaad``."""
    data = subparsers.add_parser(
        "data", description="Write a labelled pose table (synthetic or JAAD) to CSV."
    )
    sub = data.add_subparsers(dest="data_command", metavar="SOURCE", required=True)

    synth = sub.add_parser("synth", help="synthetic poses (default: the 12,756-pose set)")
    synth.add_argument("--out", required=True, help="CSV file to write")
    synth.add_argument("--n", type=int, help="number of poses (default: load_synthetic's 12,756)")
    synth.add_argument(
        "--sequences",
        type=int,
        metavar="N",
        help="write N state-change tracks instead of independent poses",
    )
    synth.add_argument("--fps", type=float, default=30, help="frame rate of --sequences")
    synth.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    synth.add_argument("--layout", choices=available_layouts(), default="coco18")
    synth.add_argument("--no-confidence", action="store_true", help="omit the <kp>_c columns")
    synth.set_defaults(func=_synth)

    jaad = sub.add_parser("jaad", help="JAAD annotations joined with pose-estimator output")
    jaad.add_argument("--root", required=True, help="JAAD folder with annotations/")
    source = jaad.add_mutually_exclusive_group(required=True)
    source.add_argument("--openpose", help="folder of OpenPose *_keypoints.json files")
    source.add_argument(
        "--alphapose",
        nargs="+",
        metavar="FILE",
        help="AlphaPose results, one file per video named video_XXXX.json",
    )
    jaad.add_argument("--out", required=True, help="CSV file to write")
    jaad.add_argument("--mapping", choices=MAPPINGS, default="paper")
    jaad.add_argument("--min-box-width", type=float, default=60)
    jaad.add_argument(
        "--drop-occluded",
        choices=("full", "part", "none"),
        default="full",
        help="drop boxes JAAD marks occluded (default: fully occluded)",
    )
    jaad.add_argument("--min-mean-confidence", type=float, default=0.6)
    jaad.add_argument("--min-keypoint-confidence", type=float, default=0.5)
    jaad.add_argument("--layout", choices=available_layouts(), default="coco18")
    jaad.add_argument("--videos", nargs="+", help="only these videos (video_0054 ...)")
    jaad.set_defaults(func=_jaad)
