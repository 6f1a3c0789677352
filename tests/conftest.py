"""Shared fixtures."""

import os
from pathlib import Path

import pytest
import torch

# The test models are tiny: a second intra-op thread only adds synchronisation
# (and on a busy 2-core machine makes training several times slower).
torch.set_num_threads(1)

REPO_ROOT = Path(__file__).resolve().parents[1]
JAAD_SAMPLE = REPO_ROOT.parent / "shared" / "data" / "jaad-openpose-sample"


@pytest.fixture(scope="session")
def jaad_sample_dir():
    """The real JAAD + OpenPose sample at ``../shared`` from the repo root.

    CI always provides it, so there a missing sample fails the test; on a
    developer's machine without it the test is skipped.
    """
    if not JAAD_SAMPLE.is_dir():
        message = f"real data sample not found at {JAAD_SAMPLE}"
        if os.environ.get("CI"):
            pytest.fail(f"{message}; CI must have ../shared beside the clone")
        pytest.skip(message)
    return JAAD_SAMPLE
