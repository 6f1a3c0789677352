"""Shared fixtures."""

import os

# scikit-learn's check_array_api_input runs only with scipy's array API
# support on, which scipy reads when it is first imported (below: before the
# tests import it). Without array-api-strict installed it runs on numpy.
os.environ.setdefault("SCIPY_ARRAY_API", "1")

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402
import torch  # noqa: E402

# The test models are tiny: a second intra-op thread only adds synchronisation
# (and on a busy 2-core machine makes training several times slower).
torch.set_num_threads(1)

JAAD_SAMPLE = Path(__file__).resolve().parent / "data" / "jaad_sample"
JAAD_ALPHAPOSE = Path(__file__).resolve().parent / "data" / "jaad_alphapose" / "poses.parquet"


@pytest.fixture(scope="session")
def jaad_sample_dir():
    """The real JAAD + OpenPose sample vendored in ``tests/data/jaad_sample``.

    A trimmed copy (see its README): every test runs on a fresh clone.
    """
    return JAAD_SAMPLE


@pytest.fixture(scope="session")
def jaad_alphapose_path():
    """The real, labelled JAAD + AlphaPose poses vendored in ``tests/data/jaad_alphapose``.

    A trimmed copy of ``../shared/data/jaad-alphapose`` (1,141 poses of 7 videos, see its
    README): every test runs on a fresh clone.
    """
    return JAAD_ALPHAPOSE
