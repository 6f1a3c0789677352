"""Model files cannot exhaust memory, and a damaged one is one clear error (issue 22).

Every member of a model file (and of the skops archive inside it) is checked
against the documented limits on the sizes the ZIP directory declares, before
anything is inflated (skcross.models._files._check_members)."""

import json
import warnings
import zipfile

import numpy as np
import pandas as pd
import pytest

from skcross import load_model, make_logreg_baseline, read_model_metadata, save_model
from skcross.cli import main
from skcross.datasets import make_crossing_poses
from skcross.models import _files


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    X, y, _ = make_crossing_poses(120, random_state=0)
    path = tmp_path_factory.mktemp("model") / "logreg.skcross"
    return save_model(make_logreg_baseline().fit(X, y), path)


def _members(path):
    with zipfile.ZipFile(path) as archive:
        return {info.filename: archive.read(info) for info in archive.infolist()}


def _write(path, members, compression=zipfile.ZIP_DEFLATED):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # zipfile: "Duplicate name"
        with zipfile.ZipFile(path, "w", compression=compression) as archive:
            for name, data in members:
                archive.writestr(name, data)
    return path


def _declare_size(path, name, size):
    """Patch the uncompressed size the local and central headers of ``name`` declare."""
    data = bytearray(path.read_bytes())
    encoded = name.encode()
    for signature, offset, name_at in ((b"PK\x03\x04", 22, 30), (b"PK\x01\x02", 24, 46)):
        start = 0
        while (start := data.find(signature, start)) != -1:
            if data[start + name_at : start + name_at + len(encoded)] == encoded:
                data[start + offset : start + offset + 4] = size.to_bytes(4, "little")
            start += 4
    path.write_bytes(bytes(data))


def _no_inflating(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("a member was inflated")

    monkeypatch.setattr(_files, "_read_member", fail)
    monkeypatch.setattr(_files, "_check_skops_members", fail)


@pytest.mark.parametrize("member", ["estimator.skops", "metadata.json"])
def test_a_member_declared_huge_is_refused_before_inflating(model_file, tmp_path, member,
                                                            monkeypatch):  # fmt: skip
    bomb = _write(tmp_path / "bomb.skcross", _members(model_file).items())
    _declare_size(bomb, member, 3 << 30)  # 3 GiB
    _no_inflating(monkeypatch)
    for read in (load_model, read_model_metadata):
        with pytest.raises(ValueError, match=f"{member} would inflate to 3,221,225,472 bytes"):
            read(bomb)


def test_a_member_that_inflates_a_thousand_times_is_refused(model_file, tmp_path, monkeypatch):
    members = _members(model_file)
    members["metadata.json"] = json.dumps(
        {**json.loads(members["metadata.json"]), "padding": " " * (8 << 20)}
    ).encode()
    bomb = _write(tmp_path / "bomb.skcross", members.items())
    _no_inflating(monkeypatch)
    with pytest.raises(ValueError, match=r"metadata.json inflates [\d,]+ times"):
        read_model_metadata(bomb)


def test_the_limits_hold_for_every_member(model_file, tmp_path, monkeypatch):
    """Any member, of any name (such as one a later format adds), and their total."""
    members = [*_members(model_file).items(), ("arrays/weights.npy", np.zeros(1 << 21).tobytes())]
    bomb = _write(tmp_path / "bomb.skcross", members)
    with pytest.raises(ValueError, match="arrays/weights.npy inflates"):
        load_model(bomb)
    monkeypatch.setattr(_files, "TOTAL_LIMIT", 1000)
    with pytest.raises(ValueError, match="inflate to [\\d,]+ bytes together"):
        load_model(model_file)


def test_the_skops_archive_inside_is_held_to_the_same_limits(model_file, tmp_path):
    members = _members(model_file)
    inner = tmp_path / "inner.zip"
    _write(inner, [*_members_of_bytes(members["estimator.skops"]), ("x.npy", bytes(1 << 22))])
    members["estimator.skops"] = inner.read_bytes()
    bomb = _write(tmp_path / "bomb.skcross", members.items(), compression=zipfile.ZIP_STORED)
    with pytest.raises(ValueError, match=r"\(estimator.skops\): its member x.npy inflates"):
        load_model(bomb)


def _members_of_bytes(data):
    import io

    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        return [(info.filename, archive.read(info)) for info in archive.infolist()]


def test_two_metadata_members_are_refused(model_file, tmp_path):
    members = _members(model_file)
    other = json.dumps({**json.loads(members["metadata.json"]), "classes": ["X"]})
    twice = _write(tmp_path / "twice.skcross", [*members.items(), ("metadata.json", other)])
    for read in (load_model, read_model_metadata):
        with pytest.raises(ValueError, match="holds metadata.json more than once"):
            read(twice)


def test_metadata_classes_must_be_the_models(model_file, tmp_path):
    members = _members(model_file)
    metadata = json.loads(members["metadata.json"])
    members["metadata.json"] = json.dumps({**metadata, "classes": ["C", "NC", "X"]}).encode()
    edited = _write(tmp_path / "edited.skcross", members.items())
    with pytest.raises(ValueError, match=r"metadata says classes \['C', 'NC', 'X'\] but its"):
        load_model(edited)


def test_every_flipped_byte_is_a_clear_error_or_harmless(model_file, tmp_path):
    data = model_file.read_bytes()
    damaged = tmp_path / "damaged.skcross"
    refused = 0
    for position in range(0, len(data), max(len(data) // 60, 1)):
        flipped = bytearray(data)
        flipped[position] ^= 0xFF
        damaged.write_bytes(bytes(flipped))
        for read in (read_model_metadata, load_model):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    read(damaged)
            except ValueError as error:
                assert str(damaged) in str(error), (position, error)
                refused += 1
    assert refused > 60  # most bytes matter


def test_predict_with_a_damaged_model_is_one_line(model_file, tmp_path, capsys):
    from helpers import write_poses_csv

    data = bytearray(model_file.read_bytes())
    with zipfile.ZipFile(model_file) as archive:
        info = archive.getinfo("estimator.skops")
    data[info.header_offset + 30 + len(info.filename) + 100] ^= 0x01  # inside its data
    damaged = tmp_path / "damaged.skcross"
    damaged.write_bytes(bytes(data))
    poses = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=2, poses_per_pedestrian=2)
    # predict reads its first video before the model: a table of frames
    table = pd.read_csv(poses)
    table.assign(video="v", frame=range(len(table))).to_csv(poses, index=False)
    out = tmp_path / "s.csv"
    code = main(["predict", str(poses), "--model", str(damaged), "--out", str(out), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("skcross predict: error: "), err
    assert f"{damaged} is damaged" in err[0] and not out.exists()
