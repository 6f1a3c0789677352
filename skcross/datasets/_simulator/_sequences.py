"""Synthetic tracks whose crossing state changes: :func:`make_crossing_sequences`."""

from numbers import Integral, Real

import numpy as np
import pandas as pd
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

from ...pose._layouts import available_layouts, get_layout, keypoint_columns
from ._estimator_noise import (
    ESTIMATOR_NAMES,
    EstimatorErrorModel,
    resolve_estimator,
    sample_occlusion,
)
from ._motion import cadence, pedestrian_posture
from ._render import (
    FEET_BELOW_CENTRE_PX,
    LOOKING_PROBABILITY,
    TRACK_MAX_BEARING_DEG,
    render,
    sample_heading,
    sample_pedestrians,
    subset,
)

__all__ = ["TRANSITIONS", "make_crossing_sequences"]

#: The state changes a sequence can show.
TRANSITIONS = ("NC->C", "C->NC", "NC->LONG", "LONG->NC", "LONG->C")

#: A standing pedestrian about to walk, or who just stopped, faces within
#: this many degrees of their walking heading.
STAND_TURN_DEG = 40.0
#: Share of LONG->NC stoppers who turn to face the road (to cross it), within
#: ``ROAD_FACING_JITTER_DEG`` of square to it; the others keep facing their way.
STOP_TO_ROAD = 0.5
ROAD_FACING_JITTER_DEG = 30.0
#: Shortest distance to the camera, metres (LONG walkers approaching it).
MIN_DISTANCE_M = 3.0
#: Period of the standing sway, seconds, uniform.
SWAY_PERIOD_S = (3.0, 6.0)
#: Per-frame variation of a track's image quality (its persistent part is
#: ``N(0, 0.25)``).
FRAME_QUALITY_SD = 0.1


def _smoothstep(t, duration):
    """0 before ``-duration / 2``, 1 after ``+duration / 2``, C1-smooth between."""
    x = np.clip(t / max(duration, 1e-9) + 0.5, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _lerp_angle(a, b, w):
    """Turn from angle ``a`` to ``b`` the short way, a fraction ``w``."""
    return a + w * ((b - a + np.pi) % (2 * np.pi) - np.pi)


@validate_params(
    {
        "n_pedestrians": [Interval(Integral, 1, None, closed="left")],
        "fps": [Interval(Real, 0, None, closed="neither")],
        "frames_before": [Interval(Integral, 1, None, closed="left")],
        "frames_after": [Interval(Integral, 1, None, closed="left")],
        "transitions": ["array-like", StrOptions(set(TRANSITIONS)), None],
        "transition_duration": [Interval(Real, 0, None, closed="left")],
        "layout": [StrOptions(set(available_layouts()))],
        "with_confidence": ["boolean"],
        "estimator": [StrOptions(set(ESTIMATOR_NAMES)), EstimatorErrorModel],
        "noise": [Interval(Real, 0, None, closed="left")],
        "occlusion_rate": [Interval(Real, 0, 1, closed="both"), None],
        "nc_behaviours": [dict, None],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def make_crossing_sequences(
    n_pedestrians=20,
    *,
    fps=30,
    frames_before=15,
    frames_after=30,
    transitions=None,
    transition_duration=0.5,
    layout="coco18",
    with_confidence=True,
    estimator="clean",
    noise=1.0,
    occlusion_rate=None,
    nc_behaviours=None,
    random_state=None,
):
    """Generate pose tracks of pedestrians whose crossing state changes.

    Each pedestrian is simulated frame by frame with the body, scene and
    pose-estimator model of :func:`make_crossing_poses`, through one state
    change:

    - ``"NC->C"`` starts to cross (from the kerb toward the road, i.e. the
      camera axis), ``"NC->LONG"`` starts to walk along the road: the gait
      fades in and the body turns from its standing facing (within 40
      degrees of the heading) to the walking heading;
    - ``"C->NC"`` stops at the kerb (coming from the road), ``"LONG->NC"``
      stops: the gait fades
      out and the body turns to its standing facing (half of the LONG
      walkers who stop turn to face the road, +-30 degrees);
    - ``"LONG->C"`` turns to cross toward the road: the heading swings from
      along the camera axis to across it while walking.

    Tracks start at most 25 degrees off the camera axis (independent poses
    may be anywhere the body is in the image) and tracks that would come so
    close that the feet leave the image are set back, but a fast crosser may
    still leave the image sideways late in a long track (its keypoints are
    then missing).

    The change blends the two states smoothly over ``transition_duration``
    seconds centred on the event frame ``frames_before`` (the paper's
    Time-To-Event frame, TTEF): the label is the old state before it and the
    new state from it on. The gait phase advances with the current speed,
    positions integrate the velocity, standing pedestrians sway (period
    3-6 s) and pace in place if that is their behaviour. Each track keeps
    its estimator, image quality and scene occlusion; estimator jitter is
    per frame, and so are whole-skeleton misses: a frame in which the
    estimator finds no skeleton stays in the track, every keypoint NaN with
    confidence 0 (the frame grid of a track is fixed).

    Parameters
    ----------
    n_pedestrians : int, default=20
        Number of tracks.
    fps : float, default=30
        Frame rate (JAAD is filmed at 30 fps).
    frames_before : int, default=15
        Frames before the event frame; the event frame has this index.
    frames_after : int, default=30
        Frames from the event frame on (it included).
    transitions : str or list of str, optional
        Which state changes to generate, cycled over the pedestrians in a
        random order; default all of :data:`TRANSITIONS`.
    transition_duration : float, default=0.5
        Seconds over which one state blends into the other (0 is a jump).
    layout : {"coco18", "coco17", "body25", "halpe26"}, default="coco18"
        Keypoint layout of the output.
    with_confidence : bool, default=True
        Include the ``<kp>_c`` columns.
    estimator : {"clean", "openpose", "topdown", "alphapose", "mixed"} or \
            EstimatorErrorModel, default="clean"
        The pose estimator's error model, as in :func:`make_crossing_poses`
        (``"mixed"``: each track seen by ``"openpose"`` or ``"topdown"``).
    noise : float, default=1.0
        Scales the pose estimator's position errors.
    occlusion_rate : float, optional
        Probability that a track's body is hidden by the scene from the feet
        up; default the estimator model's.
    nc_behaviours : dict, optional
        Probabilities of the standing behaviours, as in
        :func:`make_crossing_poses`.
    random_state : int, RandomState instance or None, default=None
        Seed for reproducible output.

    Returns
    -------
    frame : pandas.DataFrame
        One row per pedestrian and frame, ordered by ``ped_id`` then
        ``frame``: ``ped_id`` (int), ``frame`` (int, from 0), ``label``
        (``"C"``, ``"NC"``, ``"LONG"``), then the keypoint columns of
        ``keypoint_columns(layout, confidence=with_confidence)``.
        ``frame.attrs["transitions"]`` maps each ``ped_id`` to its state
        change, ``frame.attrs["event_frame"]`` is the event frame and
        ``frame.attrs["fps"]`` the frame rate.

    See Also
    --------
    make_crossing_poses : Independent labelled poses.

    Examples
    --------
    >>> from skcross.datasets import make_crossing_sequences
    >>> seq = make_crossing_sequences(5, random_state=0)
    >>> seq.shape
    (225, 57)
    >>> seq.columns[:4].tolist()
    ['ped_id', 'frame', 'label', 'nose_x']
    >>> seq.attrs["transitions"][0], seq.attrs["event_frame"]
    ('NC->LONG', 15)
    >>> seq[seq.ped_id == 0].label.iloc[[14, 15]].tolist()
    ['NC', 'LONG']
    """
    rng = check_random_state(random_state)
    layout = get_layout(layout)
    models, shares = zip(*resolve_estimator(estimator), strict=True)
    if transitions is None:
        transitions = TRANSITIONS
    elif isinstance(transitions, str):
        transitions = (transitions,)
    unknown = sorted(set(transitions) - set(TRANSITIONS))
    if unknown or len(transitions) == 0:
        raise ValueError(f"Unknown transitions {unknown}; choose from {list(TRANSITIONS)}.")
    kinds = np.array([transitions[i % len(transitions)] for i in range(n_pedestrians)])
    kinds = kinds[rng.permutation(n_pedestrians)]
    before = np.array([k.split("->")[0] for k in kinds])
    after = np.array([k.split("->")[1] for k in kinds])

    peds = sample_pedestrians(
        rng, before, nc_behaviours=nc_behaviours, max_bearing_deg=TRACK_MAX_BEARING_DEG
    )
    # walking heading of the track (the state that walks), standing facing near it
    walk_state = np.where(before == "NC", after, before)
    walk_heading = sample_heading(rng, walk_state)
    turn_to = sample_heading(rng, after)  # LONG->C: the crossing heading
    # crossing starts from the pedestrian's kerb toward the road (the camera
    # axis) and a stop at the kerb comes from the road: a heading of +90
    # walks toward +X
    toward_axis = -np.sign(peds["lateral"]) * np.sign(np.sin(walk_heading))
    flip = np.where(before == "C", -toward_axis, toward_axis) < 0
    walk_heading = np.where((walk_state == "C") & flip, -walk_heading, walk_heading)
    turn_flip = np.sign(peds["lateral"]) * np.sign(np.sin(turn_to)) > 0
    turn_to = np.where(turn_flip, -turn_to, turn_to)
    stand_facing = walk_heading + np.deg2rad(
        rng.uniform(-STAND_TURN_DEG, STAND_TURN_DEG, size=n_pedestrians)
    )
    # the road is toward the camera axis: pedestrians right of it (X > 0) face -90
    road = np.deg2rad(
        np.where(peds["lateral"] > 0, -90.0, 90.0)
        + rng.uniform(-ROAD_FACING_JITTER_DEG, ROAD_FACING_JITTER_DEG, size=n_pedestrians)
    )
    to_road = (kinds == "LONG->NC") & (rng.uniform(size=n_pedestrians) < STOP_TO_ROAD)
    stand_facing = np.where(to_road, road, stand_facing)
    quality = rng.normal(0.0, 0.25, size=n_pedestrians)
    family = rng.choice(len(models), size=n_pedestrians, p=np.array(shares) / sum(shares))
    occlusion = np.zeros((n_pedestrians, 2), dtype=int)
    for index, model in enumerate(models):
        tracks = np.flatnonzero(family == index)
        occlusion[tracks] = sample_occlusion(rng, tracks.size, model, occlusion_rate)
    sway_period = rng.uniform(*SWAY_PERIOD_S, size=n_pedestrians)

    n_frames = frames_before + frames_after
    t = (np.arange(n_frames) - frames_before) / fps  # seconds from the event
    w = _smoothstep(t, transition_duration)[None, :]  # (1, T): 0 old -> 1 new
    starts, stops, turns = (
        (before == "NC")[:, None],
        (after == "NC")[:, None],
        (kinds == "LONG->C")[:, None],
    )
    amplitude = np.where(starts, w, np.where(stops, 1 - w, 1.0))  # walking share
    facing = np.where(
        starts,
        _lerp_angle(stand_facing[:, None], walk_heading[:, None], w),
        np.where(
            stops,
            _lerp_angle(walk_heading[:, None], stand_facing[:, None], w),
            np.where(
                turns,
                _lerp_angle(walk_heading[:, None], turn_to[:, None], w),
                walk_heading[:, None],
            ),
        ),
    )
    speed = peds["speed"][:, None] * amplitude
    stature = peds["body"]["stature"][:, None]
    # gait phase and position integrate cadence and velocity frame by frame
    strides = 0.5 * cadence(np.maximum(speed, 0.05), stature) * (amplitude > 0) / fps
    phase = peds["phase"][:, None] + np.cumsum(strides, axis=1) - strides[:, [frames_before]]
    step = np.stack([np.sin(facing), np.cos(facing)], axis=2) * (speed / fps)[:, :, None]
    travel = np.cumsum(step, axis=1) - np.cumsum(step, axis=1)[:, [frames_before]]
    position = np.stack([peds["lateral"], peds["distance"]], axis=1)[:, None, :] + travel
    # a track that comes closer than its first frame allows is set back, so
    # the feet stay in the image (see make_crossing_poses' scene)
    nearest = peds["camera"]["focal"] * peds["camera"]["height"] / FEET_BELOW_CENTRE_PX
    nearest = np.maximum(nearest, MIN_DISTANCE_M)
    position[:, :, 1] += np.maximum(0.0, nearest - position[:, :, 1].min(axis=1))[:, None]

    # flatten (pedestrian, frame) to rows
    ped = np.repeat(np.arange(n_pedestrians), n_frames)
    flat = {
        name: arr.reshape(-1)
        for name, arr in dict(amplitude=amplitude, facing=facing, phase=phase).items()
    }
    time = np.tile(t, n_pedestrians)
    p = subset(peds, ped)
    posture = pedestrian_posture(
        p,
        gait_phase=flat["phase"],
        walking=flat["amplitude"],
        time=time,
        sway_period=sway_period[ped],
    )
    poses, _ = render(
        rng,
        body=p["body"],
        camera=p["camera"],
        posture=posture,
        position=position.reshape(-1, 2),
        facing=flat["facing"],
        looking=rng.uniform(size=ped.size) < LOOKING_PROBABILITY,
        keypoints=layout.keypoints,
        models=models,
        family=family[ped],
        noise=noise,
        quality=quality[ped] + rng.normal(0, FRAME_QUALITY_SD, size=ped.size),
        occlusion=occlusion[ped],
    )
    frame_index = np.tile(np.arange(n_frames), n_pedestrians)
    labels = np.where(frame_index < frames_before, before[ped], after[ped])
    values = poses if with_confidence else poses[:, :, :2]
    df = pd.DataFrame(
        values.reshape(ped.size, -1), columns=keypoint_columns(layout, confidence=with_confidence)
    )
    df.insert(0, "label", pd.array(labels, dtype=object))
    df.insert(0, "frame", frame_index)
    df.insert(0, "ped_id", ped)
    df.attrs["transitions"] = dict(enumerate(kinds.tolist()))
    df.attrs["event_frame"] = int(frames_before)
    df.attrs["fps"] = fps
    return df
