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


def test_errors_name_the_output_path_not_the_temporary_one(tmp_path, monkeypatch):
    import errno

    import skcross._io as io

    out = tmp_path / "states.csv"
    # failing while writing the temporary file
    with pytest.raises(OSError) as caught:
        with atomic_output(out) as tmp:
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp))
    assert caught.value.filename == str(out) and ".part" not in str(caught.value)
    with pytest.raises(OSError) as caught:
        with output_folder(tmp_path / "run") as folder:
            raise OSError(errno.ENOSPC, "No space left on device", str(folder / "a.parquet"))
    assert caught.value.filename == str(tmp_path / "run" / "a.parquet")
    # failing to create it (a folder where nothing can be created, like /proc)

    def refuse(path):
        raise FileNotFoundError(errno.ENOENT, "No such file or directory", str(path))

    monkeypatch.setattr(io, "_new_file", refuse)
    for write in (lambda: atomic_output(out).__enter__(),
                  lambda: write_data_table(pd.DataFrame({"a": [1]}), out)):  # fmt: skip
        with pytest.raises(FileNotFoundError) as caught:
            write()
        assert caught.value.filename == str(out) and ".part" not in str(caught.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
