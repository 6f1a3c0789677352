"""skcross._io: outputs appear whole, with the permissions any file of the user gets."""

import os
import signal
import stat

import pandas as pd
import pytest

from skcross._io import atomic_output, output_folder, read_table, write_data_table, write_table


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

    # failing while writing a table and its sidecar
    def full(self, path, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(pd.DataFrame, "to_csv", full)
    with pytest.raises(OSError) as caught:
        write_data_table(pd.DataFrame({"a": [1]}), out)
    assert caught.value.filename == str(out) and ".part" not in str(caught.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_parquet_error_names_the_output_in_its_message(tmp_path, monkeypatch):
    import errno

    # pyarrow puts the path in the message, not in OSError.filename
    def fail(self, path, *args, **kwargs):
        raise OSError(errno.ENOTDIR, f"Failed to open local file '{path}'. Detail: [errno 20]")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", fail)
    out = tmp_path / "states.parquet"
    with pytest.raises(OSError) as caught:
        write_table(pd.DataFrame({"a": [1]}), out)
    assert f"'{out}'" in str(caught.value) and ".part" not in str(caught.value)


def test_a_staging_folder_that_cannot_be_made_is_named_as_the_output(tmp_path, monkeypatch):
    import errno
    from pathlib import Path

    make = Path.mkdir

    def full(self, *args, **kwargs):  # no inode left for the hidden staging folder
        if self.name.startswith("."):
            raise OSError(errno.ENOSPC, "No space left on device", str(self))
        make(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", full)
    with pytest.raises(OSError) as caught, output_folder(tmp_path / "run"):
        pass
    assert caught.value.filename == str(tmp_path / "run")


@pytest.fixture
def ctrl_c_raises():
    """A suite started in the background gets SIGINT ignored; a user's Ctrl-C raises."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _ctrl_c_after_renaming(first, monkeypatch):
    """A real SIGINT right after ``os.replace`` has moved the file or folder named
    ``first(name)``: the moment between the two renames that swap an output in."""
    rename = os.replace

    def replace(src, dst):
        rename(src, dst)
        if first(os.path.basename(src)):
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(os, "replace", replace)


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")
def test_ctrl_c_between_the_renames_keeps_a_whole_run_folder(tmp_path, monkeypatch, ctrl_c_raises):
    out = tmp_path / "run"
    with output_folder(out) as folder:
        (folder / "a.txt").write_text("old")
    _ctrl_c_after_renaming(lambda name: name == "run", monkeypatch)  # the old run moved aside
    with pytest.raises(KeyboardInterrupt), output_folder(out) as folder:
        (folder / "a.txt").write_text("new")
    assert (out / "a.txt").read_text() in ("old", "new")


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")
def test_ctrl_c_between_the_renames_keeps_a_table_and_its_sidecar_together(
    tmp_path, monkeypatch, ctrl_c_raises
):
    out = tmp_path / "t.csv"
    write_data_table(pd.DataFrame({"x": [1, 2]}), out)
    # the new table renamed in, its sidecar not yet
    _ctrl_c_after_renaming(lambda name: name.endswith(".part.csv"), monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        write_data_table(pd.DataFrame({"x": [1, 2, 3]}), out)
    assert len(read_table(out)) in (2, 3)  # a table that matches its sidecar
