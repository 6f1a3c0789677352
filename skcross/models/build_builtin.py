"""Rebuild the built-in model file: ``python -m skcross.models.build_builtin``.

Trains :data:`skcross.models.BUILTIN_RECIPE` on the synthetic default data set
(4 to 8 minutes on 2 cores), prints its held-out scores and writes
``skcross/models/builtin/default.skcross`` (or ``--out FILE``) atomically.
"""

import argparse
import sys
import time
from pathlib import Path

__all__ = ["main"]


def main(argv=None):
    """Train the built-in model and write it; returns the exit code."""
    from ._builtin import BUILTIN_RECIPE, build_builtin_model
    from ._files import BUILTIN_MODEL, save_model

    parser = argparse.ArgumentParser(
        prog="python -m skcross.models.build_builtin", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--out", type=Path, default=BUILTIN_MODEL, help=f"file to write (default {BUILTIN_MODEL})"
    )
    args = parser.parse_args(argv)
    started = time.perf_counter()
    print(f"training the built-in model: {BUILTIN_RECIPE}", file=sys.stderr)
    model, metadata = build_builtin_model()
    scores = metadata["scores"]
    print(
        f"held-out ({scores['split']}): accuracy {scores['accuracy']:.3f}, balanced accuracy "
        f"{scores['balanced_accuracy']:.3f}, macro F1 {scores['f1_macro']:.3f} on "
        f"{scores['n_test']} poses of {scores['n_test_pedestrians']} pedestrians"
    )
    path = save_model(model, args.out, metadata=metadata)
    size = path.stat().st_size
    print(f"wrote {path} ({size / 1e6:.2f} MB) in {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
