"""Do link_tracks' tracks agree with JAAD's pedestrian ids on the real OpenPose sample?

``link_tracks`` runs on every OpenPose detection of the sample (no ids);
``load_jaad`` then joins JAAD's annotated pedestrian boxes with their
detections (``attrs["pose_index"]``), which gives a true pedestrian for the
JAAD-matched detections. The figure is ``track_agreement``: each pedestrian
is assigned one track and each track at most one pedestrian so that as many
matched detections as possible are in their pedestrian's track (an optimal
assignment); the agreement is that number over all matched detections.
Goal: >= 0.95.

Three joins: ``load_jaad``'s defaults (boxes wider than 60 px, not fully
occluded, confident poses: the data the classifiers see), a loose one
(every box width and confidence; only fully occluded boxes dropped) and
"all" (every box with a detection in it: the sample's 9 pedestrians), where
the join itself is less sure of its pose. For each, how well the tracks
keep pedestrians apart: the distinct tracks of the pedestrians' main parts
(fewer than the pedestrians: some were folded together) and the tracks
holding more than one pedestrian. With the shared PIE set 05 beside the
checkout, the tracks of its poses without their ``ped_id``: a row without a
pose belongs to no track. The defaults of ``link_tracks`` are
measured, and a small grid of ``max_distance`` x ``max_gap`` (with and
without the constant-velocity prediction) for context.

The defaults are chosen on synthetic scenes, not on the sample:
``make_crossing_sequences`` pedestrians, six to a video entering at random
frames, 10% of the detections dropped at random and five frames in a row for
a third of the pedestrians (``synthetic_scene``); two seeds, agreement with
the generator's ``ped_id``. Throughput is timed on 16 copies of one such
scene as separate videos (about 100k detections, coco18), and on the same
detections as one long video (the videos are linked side by side, so one
video is the slow case).

    python benchmarks/eval_tracks.py                 # ~1 min
    python benchmarks/eval_tracks.py --root PATH     # another JAAD + openpose/ folder
"""

import inspect
import sys
import time
from pathlib import Path

from _bench import REPO_ROOT, base_parser, environment, peak_rss_mb, pin_threads, write_json

SAMPLE = REPO_ROOT.parent / "shared" / "data" / "jaad-openpose-sample"
GOAL = 0.95
GRID = {
    "max_distance": (0.2, 0.3, 0.5),
    "max_gap": (5, 15, 30),
    "constant_velocity": (True, False),
}
SYNTHETIC_SEEDS = (1, 2)
THROUGHPUT_COPIES = 16
JOINS = {
    "default": {},
    "loose": {"min_box_width": None, "min_mean_confidence": None, "min_keypoint_confidence": None},
    # every annotated box with a detection in it, occluded or not: all 9 pedestrians
    "all": {
        "min_box_width": None,
        "min_mean_confidence": None,
        "min_keypoint_confidence": None,
        "drop_occluded": None,
        "min_keypoints_in_box": 1,
    },
}
PIE = REPO_ROOT.parent / "shared" / "data" / "pie-openpose-set05" / "poses.csv"


def agreement(linked, joined):
    """Agreement and per-pedestrian detail of one join."""
    from skcross.tracking import track_agreement

    # a track is (video, track): link_tracks numbers them within each video
    index = joined.attrs["pose_index"]
    tracks = list(zip(linked["video"].loc[index], linked["track"].loc[index], strict=True))
    pedestrians = list(zip(joined["video"], joined["ped_id"], strict=True))
    detail = (
        joined[["video", "ped_id"]]
        .assign(track=tracks)
        .groupby(["video", "ped_id"])
        .track.agg(detections="size", tracks="nunique", main_track_share=_main_share)
        .reset_index()
    )
    return track_agreement(pedestrians, tracks), detail


def kept_apart(linked, joined):
    """How the tracks keep pedestrians apart: the pedestrians, the distinct tracks
    of their main parts (fewer: pedestrians folded together), and the tracks that
    hold detections of more than one pedestrian."""
    index = joined.attrs["pose_index"]
    table = joined[["video", "ped_id"]].assign(track=linked["track"].loc[index].to_numpy())
    main = table.groupby(["video", "ped_id"]).track.agg(lambda t: t.value_counts().index[0])
    per_track = table.groupby(["video", "track"]).ped_id.nunique()
    return {
        "pedestrians": len(main),
        "main_tracks": int(main.reset_index().groupby("video").track.nunique().sum()),
        "tracks_with_several_pedestrians": int((per_track > 1).sum()),
    }


def pie_figures(path):
    """link_tracks on PIE's poses (their ped_id left out): tracks, rows without a
    pose (which belong to no track), pedestrians, agreement on the posed rows."""
    import pandas as pd

    from skcross.tracking import link_tracks, track_agreement

    poses = pd.read_csv(path)
    linked = link_tracks(poses.drop(columns="ped_id"), layout="coco18")
    held = linked["track"].to_numpy() >= 0
    tracks = list(zip(linked["video"][held], linked["track"][held], strict=True))
    truth = list(zip(poses["video"][held], poses["ped_id"][held], strict=True))
    return {
        "rows": len(poses),
        "rows_without_a_pose_no_track": int((~held).sum()),
        "tracks": len(set(tracks)),
        "pedestrians": int(poses.groupby(["video", "ped_id"]).ngroups),
        "agreement_posed_rows": track_agreement(truth, tracks),
    }


def _main_share(tracks):
    return float(tracks.value_counts().iloc[0] / len(tracks))


def synthetic_scene(seed, n_videos=20, per_video=6, drop=0.1):
    """Synthetic videos of several pedestrians, ``truth`` their generator id."""
    import numpy as np

    from skcross.datasets import make_crossing_sequences

    rng = np.random.default_rng(seed)
    poses = make_crossing_sequences(n_videos * per_video, frames_after=45, random_state=seed)
    poses = poses.rename(columns={"ped_id": "truth"})
    poses["video"] = poses["truth"] // per_video
    entry = rng.integers(0, 40, size=poses["truth"].max() + 1)
    poses["frame"] += entry[poses["truth"]]
    dropped = rng.random(len(poses)) < drop
    # five missed frames in a row for every third pedestrian
    own_frame = poses["frame"] - entry[poses["truth"]]
    dropped |= (poses["truth"] % 3 == 0) & own_frame.between(20, 24)
    scene = poses[~dropped].sort_values(["video", "frame"]).reset_index(drop=True)
    scene.attrs = {"layout": poses.attrs.get("layout", "coco18")}
    return scene


def synthetic_rows(settings):
    """Agreement on the synthetic scenes, and throughput on their copies."""
    import pandas as pd

    from skcross.tracking import link_tracks, track_agreement

    scenes = {seed: synthetic_scene(seed) for seed in SYNTHETIC_SEEDS}
    rows = []
    for params in settings:
        row = {"params": params}
        for seed, scene in scenes.items():
            linked = link_tracks(scene, **params)
            tracks = list(zip(linked["video"], linked["track"], strict=True))
            row[f"agreement_seed{seed}"] = track_agreement(linked["truth"], tracks)
        rows.append(row)
    scene = scenes[SYNTHETIC_SEEDS[0]]
    big = pd.concat(
        [scene.assign(video=scene["video"] + 1000 * i) for i in range(THROUGHPUT_COPIES)],
        ignore_index=True,
    )
    big.attrs = scene.attrs
    # the same detections as one long video (the videos one after another)
    one_video = big.assign(video=0, frame=big["frame"] + 1000 * big["video"])
    throughput = {"n_detections": len(big), "n_videos": int(big["video"].nunique())}
    runs = {
        "constant_velocity": (big, True),
        "static": (big, False),
        "one_video": (one_video, True),
    }
    for name, (table, constant_velocity) in runs.items():
        start = time.perf_counter()
        link_tracks(table, constant_velocity=constant_velocity)
        throughput[f"detections_per_s_{name}"] = round(len(big) / (time.perf_counter() - start))
    info = {seed: {"n_detections": len(s), "n_pedestrians": int(s["truth"].nunique())}
            for seed, s in scenes.items()}  # fmt: skip
    return rows, throughput, info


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
        {"max_distance": d, "max_gap": g, "constant_velocity": v}
        for v in GRID["constant_velocity"]
        for d in GRID["max_distance"]
        for g in GRID["max_gap"]
    ]
    for params in settings:
        start = time.perf_counter()
        linked = link_tracks(poses, **params)
        seconds = time.perf_counter() - start
        # a track is (video, track); -1 is no track
        held = linked[linked["track"] >= 0]
        row = {"params": params, "n_tracks": int(held.groupby(["video", "track"]).ngroups)}
        row["detections_per_s"] = round(len(poses) / seconds)
        for name, joined in joins.items():
            row[f"agreement_{name}"], detail = agreement(linked, joined)
            if params is defaults:
                row[f"pedestrians_{name}"] = detail.to_dict("records")
                row[f"kept_apart_{name}"] = kept_apart(linked, joined)
        rows.append(row)

    print(f"\n{len(poses)} OpenPose detections in {poses['video'].nunique()} videos; JAAD-matched:")
    for name, joined in joins.items():
        n_peds = joined["ped_id"].nunique()
        print(f"  {name:8s} join: {len(joined)} detections of {n_peds} pedestrians")
    synthetic, throughput, synthetic_info = synthetic_rows(settings)
    print(
        f"\n{'velocity':>8s} {'max_distance':>12s} {'max_gap':>8s} {'tracks':>7s} {'default':>8s} "
        f"{'loose':>8s} {'all':>8s} {'synth 1':>8s} {'synth 2':>8s}"
    )
    for row, synth in zip(rows, synthetic, strict=True):
        p = row["params"]
        row.update({k: v for k, v in synth.items() if k != "params"})
        tag = "  <- link_tracks defaults" if row is rows[0] else ""
        print(
            f"{p['constant_velocity']!s:>8s} {p['max_distance']:12g} {p['max_gap']:8d} "
            f"{row['n_tracks']:7d} {row['agreement_default']:8.3f} {row['agreement_loose']:8.3f} "
            f"{row['agreement_all']:8.3f} "
            f"{row['agreement_seed1']:8.3f} {row['agreement_seed2']:8.3f}{tag}"
        )
    print(
        f"\nthroughput on {throughput['n_detections']} synthetic detections "
        f"({throughput['n_videos']} videos): "
        f"{throughput['detections_per_s_constant_velocity']} detections/s "
        f"(static: {throughput['detections_per_s_static']}; "
        f"as one video: {throughput['detections_per_s_one_video']})"
    )
    print("\nper pedestrian, defaults, default join:")
    for ped in rows[0]["pedestrians_default"]:
        print(
            f"  {ped['video']} {ped['ped_id']:10s} {ped['detections']:4d} detections in "
            f"{ped['tracks']} track(s), {ped['main_track_share']:.3f} in the main one"
        )
    print("\npedestrians kept apart, defaults (--track-column none):")
    for name in joins:
        kept = rows[0][f"kept_apart_{name}"]
        print(
            f"  {name:8s} join: {kept['pedestrians']} pedestrians -> {kept['main_tracks']} "
            f"distinct main tracks; {kept['tracks_with_several_pedestrians']} track(s) hold "
            "more than one pedestrian"
        )
    pie = pie_figures(PIE) if PIE.is_file() and not args.quick else None
    if pie is not None:
        print(
            f"\nPIE set 05 (its ped_id left out): {pie['rows']} rows, "
            f"{pie['rows_without_a_pose_no_track']} without a pose (no track), {pie['tracks']} "
            f"tracks for {pie['pedestrians']} pedestrians, agreement on the posed rows "
            f"{pie['agreement_posed_rows']:.3f} (its poses are 0..1 crop coordinates)"
        )
    targets = [
        {
            "goal": f"track agreement on JAAD-matched detections (default join) >= {GOAL}",
            "value": round(rows[0]["agreement_default"], 3),
            "met": bool(rows[0]["agreement_default"] >= GOAL),
        },
        {
            "goal": "throughput on the synthetic table > 3900 detections/s (norfair's best)",
            "value": throughput["detections_per_s_constant_velocity"],
            "met": bool(throughput["detections_per_s_constant_velocity"] > 3900),
        },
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
            "synthetic_scenes": synthetic_info,
        },
        "rows": rows,
        "pie": pie,
        "throughput": throughput,
        "targets": targets,
        "peak_rss_mb": peak_rss_mb(),
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "tracks.json", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
