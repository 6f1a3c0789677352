"""Ctrl-C while a file is written leaves no truncated, partial or stale output (issue 12).

Each run starts ``skcross`` in a subprocess through helpers/interrupt_harness.py,
whose writers stop halfway through the N-th file and signal the test, which
then sends SIGINT. The output must then be exactly what it was before the
run: absent, or the previous complete run.
"""

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from skcross._io import read_table
from skcross.cli import main

from helpers import tte_frames, write_poses_csv

HARNESS = Path(__file__).parent / "helpers" / "interrupt_harness.py"
REPO = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")


def _interrupt(tmp_path, nth, *args):
    """Run ``skcross *args``, SIGINT it while its ``nth`` file is half written."""
    marker = tmp_path / f"marker-{nth}"
    marker.unlink(missing_ok=True)
    # faulthandler: a run that outlives its SIGINT is aborted with its threads' stacks
    pythonpath = os.pathsep.join([str(REPO), str(HARNESS.parent)])
    env = dict(os.environ, PYTHONPATH=pythonpath, PYTHONFAULTHANDLER="1")
    process = subprocess.Popen(
        [sys.executable, str(HARNESS), str(marker), str(nth), *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 180
        while not marker.exists():  # polls a file the harness writes; no timing assumption
            if process.poll() is not None or time.monotonic() > deadline:
                _, err = process.communicate()
                pytest.fail(f"the run never reached write {nth}: {err}")
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        try:
            _, err = process.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            process.send_signal(signal.SIGABRT)
            _, err = process.communicate(timeout=60)
            pytest.fail(f"the run did not stop within 120 s of SIGINT; its stacks:\n{err}")
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err
    assert "interrupted; no partial output was kept" in err
    return marker.read_text()


def _snapshot(folder):
    """{relative path: sha256} of every file under ``folder`` (hidden ones included)."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_interrupted_data_synth_keeps_the_previous_table(tmp_path):
    out = tmp_path / "poses.csv"
    markers = tmp_path.parent / f"{tmp_path.name}-markers"
    markers.mkdir()
    _interrupt(markers, 1, "data", "synth", "--out", out, "--n", "200")
    assert list(tmp_path.iterdir()) == []  # no table, no temporary file
    assert main(["data", "synth", "--out", str(out), "--n", "200"]) == 0
    before = _snapshot(tmp_path)
    half = _interrupt(
        tmp_path / "..", 1, "data", "synth", "--out", out, "--n", "300", "--seed", "1"
    )
    assert Path(half).parent == tmp_path and Path(half).name.startswith(".poses.csv.")
    assert _snapshot(tmp_path) == before
    assert len(read_table(out)) == 200  # and it still matches its manifest


def test_interrupted_tte_leaves_no_partial_folder(tmp_path):
    csv = tmp_path / "data" / "frames.csv"
    csv.parent.mkdir()
    tte_frames([-2, 0, 3, 18]).to_csv(csv, index=False)
    out = tmp_path / "runs" / "tte"
    args = ["tte", "--data", csv, "--predictions", "pred", "--by", "video,ped_id", "--out", out]
    _interrupt(tmp_path, 2, *args)  # during the summary, after tte_transitions.csv
    assert not (tmp_path / "runs").exists() or list((tmp_path / "runs").iterdir()) == []
    assert main([str(a) for a in args]) == 0
    before = _snapshot(tmp_path / "runs")
    _interrupt(tmp_path, 4, *args, "--fps", "10")  # during tte_sequence.png, the last figure
    assert _snapshot(tmp_path / "runs") == before


def test_interrupted_compare_keeps_the_previous_run(tmp_path):
    csv = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=9, poses_per_pedestrian=4)
    runs = tmp_path / "runs"
    runs.mkdir()
    out = runs / "compare"
    args = ["compare", "--data", csv, "--quick", "--folds", "2", "--out", out]
    assert main([str(a) for a in [*args, "--models", "svm,logreg"]]) == 0
    before = _snapshot(runs)
    # the 6th of its 11 files: half the run is written when Ctrl-C comes
    _interrupt(tmp_path, 6, *args, "--models", "svm")
    assert _snapshot(runs) == before
