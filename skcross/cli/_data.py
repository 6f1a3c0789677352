"""``skcross data``: write a labelled pose table (synthetic or JAAD) to CSV.

::

    skcross data synth --out poses.csv [--n 5000] [--seed 0] [--layout coco18]
    skcross data synth --out tracks.csv --sequences 40 [--fps 30]
    skcross data jaad --root JAAD --openpose OPENPOSE_DIR --out poses.csv
    skcross data jaad --root JAAD --alphapose video_0054.json ... --out poses.csv

The table is written atomically with a sidecar ``<out>.manifest.json``
(:func:`skcross._io.write_data_table`), which ``skcross compare --data`` and
``skcross tte --data`` check, so a copy cut short is refused.
"""

from pathlib import Path

from .._io import check_not_an_input, check_output_file, write_data_table
from .._memory import check_memory
from ..datasets._jaad import MAPPINGS
from ..pose._layouts import available_layouts
from ._common import (
    CommandError,
    fraction,
    nonnegative_float,
    nonnegative_int,
    positive_float,
    positive_int,
)

__all__ = ["jaad_inputs", "register"]

_DEFAULT_SYNTHETIC = 12_756
# what load_jaad reads under its root
_JAAD_FOLDERS = ("annotations", "annotations_attributes")
_FEWER = "ask for fewer, or write several tables with different --seed"


def _synth(args):
    check_output_file(args.out)
    kw = dict(layout=args.layout, with_confidence=not args.no_confidence)
    if args.sequences is not None:
        from ..datasets import make_crossing_sequences

        # default tracks: frames_before=15 + frames_after=30
        check_memory(args.sequences * 45, f"--sequences {args.sequences}", _FEWER)
        table = make_crossing_sequences(args.sequences, fps=args.fps, random_state=args.seed, **kw)
        what = f"{args.sequences} tracks, {len(table)} frames"
    else:
        from ..datasets import load_synthetic, make_crossing_poses

        if args.n is None:
            bunch = load_synthetic(as_frame=True, random_state=args.seed, **kw)
        else:
            check_memory(args.n, f"--n {args.n}", _FEWER)
            bunch = make_crossing_poses(args.n, as_frame=True, random_state=args.seed, **kw)
        table = bunch.frame
        what = f"{len(table)} poses of {table.ped_id.nunique()} pedestrians"
    from ..datasets._filters import label_counts

    write_data_table(table, args.out, command=args.command_line)
    counts = ", ".join(f"{k} {n}" for k, n in label_counts(table.label).items())
    print(f"wrote {what} ({counts}) to {args.out}")
    return 0


def _alphapose_table(files):
    import pandas as pd

    from ..datasets._frames import merged_frames
    from ..datasets._readers import read_alphapose

    # one results file per video, named after it (video_0054.json)
    tables = [read_alphapose(p) for p in files]
    poses = pd.concat(tables, ignore_index=True)
    poses.attrs = {"layout": tables[0].attrs["layout"], "frames": merged_frames(tables)}
    return poses


def jaad_inputs(root, option):
    """The folders of a JAAD root that are read (for
    :func:`skcross._io.check_not_an_input`): its annotations, not the root itself,
    so that ``--out JAAD/poses.csv`` is fine."""
    if root is None:
        return []
    return [(f"{option} {name}", Path(root) / name) for name in _JAAD_FOLDERS]


def _jaad(args):
    check_output_file(args.out)
    inputs = [*jaad_inputs(args.root, "--root"), ("--openpose", args.openpose)]
    check_not_an_input(args.out, inputs + [("--alphapose file", p) for p in args.alphapose or ()])
    for path in args.alphapose or ():
        if not path.is_file():
            raise FileNotFoundError(f"AlphaPose results not found: {path}")
    if len(set(args.alphapose or ())) < len(args.alphapose or ()):
        raise CommandError("--alphapose names a file twice; list each results file once.")
    from ..datasets._jaad import load_jaad

    poses = args.openpose if args.openpose is not None else _alphapose_table(args.alphapose)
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
    print(report)
    if data.empty:
        raise CommandError(
            "no pose is left after the filters above, so nothing was written; relax "
            "--min-box-width / --min-mean-confidence / --min-keypoint-confidence or check "
            "--videos and the pose files."
        )
    write_data_table(data, args.out, command=args.command_line)
    print(f"wrote {len(data)} poses of {data.ped_id.nunique()} pedestrians to {args.out}")
    return 0


def register(subparsers):
    """Add ``skcross data synth`` and ``skcross data jaad``."""
    data = subparsers.add_parser(
        "data", description="Write a labelled pose table (synthetic or JAAD) to CSV."
    )
    sub = data.add_subparsers(dest="data_command", metavar="SOURCE", required=True)

    synth = sub.add_parser(
        "synth",
        help="synthetic poses (default: the 12,756-pose set)",
        description="Write synthetic labelled poses (or state-change tracks) to a CSV, "
        "with a sidecar <out>.manifest.json that later reads check.",
    )
    synth.add_argument("--out", type=Path, required=True, metavar="CSV", help="CSV file to write")
    synth.add_argument(
        "--n",
        type=positive_int,
        help=f"number of poses (default: load_synthetic's {_DEFAULT_SYNTHETIC:,}); a size "
        "that cannot fit in memory is refused up front",
    )
    synth.add_argument(
        "--sequences",
        type=positive_int,
        metavar="N",
        help="write N state-change tracks instead of independent poses",
    )
    synth.add_argument(
        "--fps", type=positive_float, default=30, help="frame rate of --sequences (default 30)"
    )
    synth.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    synth.add_argument(
        "--layout",
        choices=available_layouts(),
        default="coco18",
        help="keypoint layout of the columns (default coco18)",
    )
    synth.add_argument("--no-confidence", action="store_true", help="omit the <kp>_c columns")
    synth.set_defaults(func=_synth)

    jaad = sub.add_parser(
        "jaad",
        help="JAAD annotations joined with pose-estimator output",
        description="Join JAAD 2.0 pedestrian boxes with OpenPose or AlphaPose poses, label "
        "them C / NC / LONG, apply the paper's filters (each counted in the printed report) "
        "and write the kept poses to a CSV. No kept pose is an error.",
    )
    jaad.add_argument(
        "--root", type=Path, required=True, metavar="DIR", help="JAAD folder with annotations/ and "
        "annotations_attributes/"
    )  # fmt: skip
    source = jaad.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--openpose", type=Path, metavar="DIR", help="folder of OpenPose *_keypoints.json files"
    )
    source.add_argument(
        "--alphapose",
        nargs="+",
        type=Path,
        metavar="FILE",
        help="AlphaPose results, one file per video named video_XXXX.json",
    )
    jaad.add_argument("--out", type=Path, required=True, metavar="CSV", help="CSV file to write")
    jaad.add_argument(
        "--mapping",
        choices=MAPPINGS,
        default="paper",
        help="how JAAD attributes become labels: 'paper' (action + motion direction, the "
        "paper's Sec. IV-B) or 'cross' (the per-frame cross attribute); default paper",
    )
    jaad.add_argument(
        "--min-box-width",
        type=nonnegative_float,
        metavar="PIXELS",
        default=60,
        help="keep boxes wider than this many pixels (default 60, as in the paper)",
    )
    jaad.add_argument(
        "--drop-occluded",
        choices=("full", "part", "none"),
        default="full",
        help="drop boxes JAAD marks occluded: full, part (and full) or none (default full)",
    )
    jaad.add_argument(
        "--min-mean-confidence",
        type=fraction,
        metavar="C",
        default=0.6,
        help="drop poses whose 9 stable keypoints have a lower mean confidence "
        "(0 to 1; default 0.6, as in the paper)",
    )
    jaad.add_argument(
        "--min-keypoint-confidence",
        type=fraction,
        metavar="C",
        default=0.5,
        help="drop poses with any stable keypoint below this confidence "
        "(0 to 1; default 0.5, as in the paper)",
    )
    jaad.add_argument(
        "--layout",
        choices=available_layouts(),
        default="coco18",
        help="keypoint layout of the written columns, converted from the estimator's "
        "(default coco18)",
    )
    jaad.add_argument(
        "--videos",
        nargs="+",
        metavar="VIDEO",
        help="only these videos (video_0054 ...; default all)",
    )
    jaad.set_defaults(func=_jaad)
