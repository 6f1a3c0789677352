"""Rebuild the built-in model file: ``python -m skcross.models.build_builtin``.

Trains :data:`skcross.models.BUILTIN_RECIPE` on the real JAAD x AlphaPose
poses (``--data``: their folder or ``poses.parquet``, default
``../shared/data/jaad-alphapose`` beside the checkout) and the synthetic
default set, prints its scores on the held-out val videos and writes
``skcross/models/builtin/default.skcross`` (or ``--out FILE``) atomically.
"""

import argparse
import sys
import time
from pathlib import Path

__all__ = ["main"]


def _recalls(recall):
    return ", ".join(f"{label} {value:.3f}" for label, value in recall.items())


def main(argv=None):
    """Train the built-in model and write it; returns the exit code."""
    from ._builtin import BUILTIN_RECIPE, DEFAULT_REAL_DATA, build_builtin_model
    from ._files import BUILTIN_MODEL, save_model

    parser = argparse.ArgumentParser(
        prog="python -m skcross.models.build_builtin", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--out", type=Path, default=BUILTIN_MODEL, help=f"file to write (default {BUILTIN_MODEL})"
    )
    parser.add_argument(
        "--data",
        type=Path,
        default=DEFAULT_REAL_DATA,
        help="the real JAAD x AlphaPose poses: folder or poses.parquet "
        f"(default {DEFAULT_REAL_DATA})",
    )
    args = parser.parse_args(argv)
    started = time.perf_counter()
    print(f"training the built-in model: {BUILTIN_RECIPE}", file=sys.stderr)
    model, metadata = build_builtin_model(data=args.data)
    scores = metadata["scores"]
    print(
        f"held-out ({scores['split']}: {scores['n_test']} poses of "
        f"{scores['n_test_pedestrians']} pedestrians in {scores['n_test_videos']} videos, "
        f"{scores['usable']:.1%} usable)"
    )
    for name in ("per_pose", "smoothed"):
        part = scores[name]
        print(
            f"  {name.replace('_', ' ')}: balanced accuracy {part['balanced_accuracy']:.3f}, "
            f"accuracy {part['accuracy']:.3f}; recall {_recalls(part['recall'])}"
        )
    path = save_model(model, args.out, metadata=metadata)
    size = path.stat().st_size
    print(f"wrote {path} ({size / 1e6:.2f} MB) in {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
