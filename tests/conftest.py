"""Shared fixtures."""

from pathlib import Path

import pytest
import torch

# The test models are tiny: a second intra-op thread only adds synchronisation
# (and on a busy 2-core machine makes training several times slower).
torch.set_num_threads(1)

JAAD_SAMPLE = Path(__file__).resolve().parent / "data" / "jaad_sample"


@pytest.fixture(scope="session")
def jaad_sample_dir():
    """The real JAAD + OpenPose sample vendored in ``tests/data/jaad_sample``.

    A trimmed copy (see its README): every test runs on a fresh clone.
    """
    return JAAD_SAMPLE
