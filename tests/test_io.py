"""skcross._io: outputs appear whole, with the permissions any file of the user gets."""

import os
import stat

import pandas as pd
import pytest

from skcross._io import atomic_output, output_folder, write_data_table


@pytest.fixture
def umask_027():
    previous = os.umask(0o027)
    yield 0o027
    os.umask(previous)


def _mode(path):
    return stat.S_IMODE(path.stat().st_mode)


def test_outputs_get_the_umask_not_the_temporary_names_0600(tmp_path, umask_027):
    with atomic_output(tmp_path / "a.txt") as tmp:
        tmp.write_text("x")
    write_data_table(pd.DataFrame({"x": [1, 2]}), tmp_path / "t.csv", command="test")
    with output_folder(tmp_path / "run", command="test") as folder:
        (folder / "b.txt").write_text("y")
    assert _mode(tmp_path / "a.txt") == 0o640
    assert _mode(tmp_path / "t.csv") == _mode(tmp_path / "t.csv.manifest.json") == 0o640
    assert _mode(tmp_path / "run") == 0o750
    assert _mode(tmp_path / "run" / "b.txt") == 0o640
    # nothing hidden left behind, and the umask itself is untouched
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert os.umask(0o027) == 0o027


def test_a_failed_write_leaves_neither_the_file_nor_a_temporary(tmp_path):
    with pytest.raises(RuntimeError), atomic_output(tmp_path / "a.txt") as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
