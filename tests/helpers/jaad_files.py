"""A tiny hand-written JAAD root and OpenPose files, for loader and CLI tests."""

import json

import numpy as np
import pandas as pd

# a standing pedestrian in the box (100, 100)-(200, 300): COCO-18 keypoints
POSE = [
    (150, 110), (150, 130), (130, 130), (120, 170), (115, 200), (170, 130), (180, 170),
    (185, 200), (140, 200), (140, 250), (140, 290), (160, 200), (160, 250), (160, 290),
    (145, 105), (155, 105), (140, 108), (160, 108),
]  # fmt: skip


def jaad_box(frame, ped_id, action="standing", x=100):
    """One CVAT ``<box>`` of a 100 x 200 px pedestrian box at ``x``."""
    attrs = {"id": ped_id, "action": action, "cross": "not-crossing", "occlusion": "none"}
    children = "".join(f'<attribute name="{k}">{v}</attribute>' for k, v in attrs.items())
    return (
        f'<box frame="{frame}" xtl="{x}" ytl="100" xbr="{x + 100}" ybr="300" outside="0" '
        f'occluded="0">{children}</box>'
    )


def write_jaad(root, videos):
    """A JAAD root; ``videos`` maps a name to ``[(track label, [box xml, ...]), ...]``."""
    (root / "annotations").mkdir(parents=True)
    (root / "annotations_attributes").mkdir()
    for name, tracks in videos.items():
        xml = "".join(f'<track label="{label}">{"".join(b)}</track>' for label, b in tracks)
        (root / "annotations" / f"{name}.xml").write_text(f"<annotations>{xml}</annotations>")
        peds = {b.split('"id">')[1].split("<")[0] for _, boxes in tracks for b in boxes}
        attrs = "".join(f'<pedestrian id="{p}" motion_direction="LAT"/>' for p in sorted(peds))
        (root / "annotations_attributes" / f"{name}_attributes.xml").write_text(
            f"<ped_attributes>{attrs}</ped_attributes>"
        )
    return root


def write_openpose_frame(folder, video, frame, people):
    """One OpenPose ``*_keypoints.json``; ``people`` is ``[(pose, x offset), ...]``."""
    folder.mkdir(parents=True, exist_ok=True)
    entries = [
        {"pose_keypoints_2d": [v for x, y in pose for v in (x + dx, y, 0.9)]} for pose, dx in people
    ]
    path = folder / f"{video}_{frame:012d}_keypoints.json"
    path.write_text(json.dumps({"people": entries}))
    return path


def tte_frames(rfs):
    """Per-frame table of NC -> C tracks whose predictions respond at ``rfs`` frames."""
    labels = ["NC"] * 10 + ["C"] * 40
    parts = []
    for ped, rf in enumerate(rfs):
        pred = list(labels)
        if rf < 0:
            pred[10 + rf : 10] = ["C"] * -rf
        else:
            pred[10 : 10 + rf] = ["NC"] * rf
        part = pd.DataFrame(
            {"video": f"video_{ped % 2:04d}", "ped_id": ped // 2, "frame": range(50),
             "label": labels, "pred": pred}
        )  # fmt: skip
        part["neck_x"] = np.where(part["pred"] == "C", 1.0, -1.0)
        parts.append(part)
    return pd.concat(parts, ignore_index=True)
