"""The tutorial's code blocks run as written, in order, on the JAAD sample."""

import re
from pathlib import Path

import pandas as pd

from skcross.cli import main

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.rst"
SAMPLE_IN_TEXT = "tests/data/jaad_sample/openpose"


def _python_blocks(text):
    blocks = re.findall(r"\.\. code-block:: python\n\n((?:(?:   .*)?\n)+)", text)
    return ["\n".join(line[3:] for line in block.splitlines()) for block in blocks]


def test_tutorial_blocks_run(jaad_sample_dir, tmp_path, monkeypatch):
    text = TUTORIAL.read_text()
    assert SAMPLE_IN_TEXT in text
    blocks = _python_blocks(text)
    assert len(blocks) == 5
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for block in blocks:
        code = block.replace(SAMPLE_IN_TEXT, str(jaad_sample_dir / "openpose"))
        exec(compile(code, str(TUTORIAL), "exec"), namespace)  # noqa: S102 - our own docs
    assert (tmp_path / "track_states.png").stat().st_size > 10_000
    tracks = namespace["tracks"]
    assert {"track", "state", "state_smoothed"} <= set(tracks.columns)
    # the tutorial says `skcross predict` does all of the above: same states
    args = ["predict", str(jaad_sample_dir / "openpose"), "--out", "cli.csv", "--smooth"]
    args += ["--smoother", "hmm"]
    assert main(args) == 0
    cli = pd.read_csv(tmp_path / "cli.csv")
    key = ["video", "frame", "person"]  # one detection (track numbers are per video there)
    joined = tracks.merge(cli, on=key, suffixes=("", "_cli"), validate="one_to_one")
    assert len(joined) == len(tracks) == len(cli)
    # an unusable pose is labelled in both, with usable False
    assert joined["state"].notna().all() and (joined["usable"] == joined["usable_cli"]).all()
    assert not joined["usable"].all()
    for column in ("state", "state_smoothed"):
        assert (joined[column].fillna("-") == joined[f"{column}_cli"].fillna("-")).all()
    # rows before a track's first usable pose: no state from no evidence, in both
    assert joined["state_smoothed"].isna().any()
