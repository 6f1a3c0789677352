"""Do link_tracks' tracks agree with JAAD's pedestrian ids on the real OpenPose sample?

``link_tracks`` runs on every OpenPose detection of the sample (no ids);
``load_jaad`` then joins JAAD's annotated pedestrian boxes with their
detections (``attrs["pose_index"]``), which gives a true pedestrian for the
JAAD-matched detections. The figure is ``track_agreement``: each pedestrian
is assigned one track and each track at most one pedestrian so that as many
matched detections as possible are in their pedestrian's track (an optimal
assignment); the agreement is that number over all matched detections.
Goal: >= 0.95.

Two joins: ``load_jaad``'s defaults (boxes wider than 60 px, not fully
occluded, confident poses: the data the classifiers see) and a loose one
(every box width and confidence; only fully occluded boxes dropped), where
the join itself is less sure of its pose. The defaults of ``link_tracks`` are
measured, and a small grid of ``max_distance`` x ``max_gap`` for context.

    python benchmarks/eval_tracks.py                 # ~30 s
    python benchmarks/eval_tracks.py --root PATH     # another JAAD + openpose/ folder
"""

import inspect
import sys
import time
from pathlib import Path

from _bench import REPO_ROOT, base_parser, environment, peak_rss_mb, pin_threads, write_json

SAMPLE = REPO_ROOT.parent / "shared" / "data" / "jaad-openpose-sample"
GOAL = 0.95
GRID = {"max_distance": (0.2, 0.3, 0.5), "max_gap": (5, 15, 30)}
JOINS = {
    "default": {},
    "loose": {"min_box_width": None, "min_mean_confidence": None, "min_keypoint_confidence": None},
}


def agreement(linked, joined):
    """Agreement and per-pedestrian detail of one join."""
    from skcross.tracking import track_agreement

    tracks = linked["track"].loc[joined.attrs["pose_index"]].to_numpy()
    pedestrians = list(zip(joined["video"], joined["ped_id"], strict=True))
    detail = (
        joined[["video", "ped_id"]]
        .assign(track=tracks)
        .groupby(["video", "ped_id"])
        .track.agg(detections="size", tracks="nunique", main_track_share=_main_share)
        .reset_index()
    )
    return track_agreement(pedestrians, tracks), detail


def _main_share(tracks):
    return float(tracks.value_counts().iloc[0] / len(tracks))


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=SAMPLE, help="JAAD root with openpose/")
    args = parser.parse_args(argv)
    print(pin_threads(args.threads))
    if not (args.root / "openpose").is_dir():
        print(f"eval_tracks: no JAAD sample with openpose/ at {args.root}", file=sys.stderr)
        return 2
    from skcross.datasets import load_jaad, read_openpose
    from skcross.tracking import link_tracks

    poses = read_openpose(args.root / "openpose")
    joins = {name: load_jaad(args.root, poses, **kw) for name, kw in JOINS.items()}
    defaults = {
        name: p.default
        for name, p in inspect.signature(link_tracks).parameters.items()
        if name in GRID
    }
    rows = []
    settings = [defaults] + [
        {"max_distance": d, "max_gap": g} for d in GRID["max_distance"] for g in GRID["max_gap"]
    ]
    for params in settings:
        start = time.perf_counter()
        linked = link_tracks(poses, **params)
        seconds = time.perf_counter() - start
        row = {"params": params, "n_tracks": int(linked["track"].nunique())}
        row["detections_per_s"] = round(len(poses) / seconds)
        for name, joined in joins.items():
            row[f"agreement_{name}"], detail = agreement(linked, joined)
            if params is defaults:
                row[f"pedestrians_{name}"] = detail.to_dict("records")
        rows.append(row)

    print(f"\n{len(poses)} OpenPose detections in {poses['video'].nunique()} videos; JAAD-matched:")
    for name, joined in joins.items():
        n_peds = joined["ped_id"].nunique()
        print(f"  {name:8s} join: {len(joined)} detections of {n_peds} pedestrians")
    print(f"\n{'max_distance':>12s} {'max_gap':>8s} {'tracks':>7s} {'default':>8s} {'loose':>8s}")
    for row in rows:
        p = row["params"]
        tag = "  <- link_tracks defaults" if row is rows[0] else ""
        print(
            f"{p['max_distance']:12g} {p['max_gap']:8d} {row['n_tracks']:7d} "
            f"{row['agreement_default']:8.3f} {row['agreement_loose']:8.3f}{tag}"
        )
    print("\nper pedestrian, defaults, default join:")
    for ped in rows[0]["pedestrians_default"]:
        print(
            f"  {ped['video']} {ped['ped_id']:10s} {ped['detections']:4d} detections in "
            f"{ped['tracks']} track(s), {ped['main_track_share']:.3f} in the main one"
        )
    targets = [
        {
            "goal": f"track agreement on JAAD-matched detections (default join) >= {GOAL}",
            "value": round(rows[0]["agreement_default"], 3),
            "met": bool(rows[0]["agreement_default"] >= GOAL),
        }
    ]
    for t in targets:
        print(f"  [{'met' if t['met'] else 'NOT met'}] {t['goal']}: {t['value']}")
    result = {
        "quick": args.quick,
        "environment": environment(f"torch.set_num_threads({args.threads})"),
        "config": {
            "root": str(args.root),
            "n_detections": len(poses),
            "joins": {
                name: {
                    "load_jaad_kwargs": JOINS[name],
                    "n_matched": len(joined),
                    "n_pedestrians": int(joined["ped_id"].nunique()),
                }
                for name, joined in joins.items()
            },  # fmt: skip
            "defaults": defaults,
        },
        "rows": rows,
        "targets": targets,
        "peak_rss_mb": peak_rss_mb(),
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "tracks.json", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
