"""The one atomic writer: errors name the path, nothing is half-written, nothing is left behind."""

import os

import pytest

from core.formats import atomic, correlation


def test_write_errors_name_the_path(tmp_path):
    (tmp_path / "a_file").write_text("x")
    folder = tmp_path / "folder"
    folder.mkdir()
    cases = [
        (folder, f"{folder}: cannot write: it is a directory"),
        (tmp_path / "a_file" / "below.txt",
         f"{tmp_path / 'a_file' / 'below.txt'}: cannot write: {tmp_path / 'a_file'} is not a folder"),
    ]
    for path, message in cases:
        with pytest.raises(atomic.WriteError) as info:
            atomic.write_text(path, "hello")
        assert str(info.value) == message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "folder"]
    assert list(folder.iterdir()) == []


def test_an_operating_system_refusal_is_a_write_error(tmp_path, monkeypatch):
    """What a read-only folder gives (root bypasses permissions, so the refusal is simulated at
    the rename): a WriteError naming the path, no temporary file left."""
    def refuse(src, dst):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(atomic.os, "replace", refuse)
    with pytest.raises(atomic.WriteError) as info:
        atomic.write_text(tmp_path / "x.txt", "hello")
    assert str(info.value) == f"{tmp_path / 'x.txt'}: cannot write: Permission denied"
    assert list(tmp_path.iterdir()) == []


def test_missing_folders_are_made_and_a_failure_keeps_the_old_file(tmp_path):
    target = tmp_path / "new" / "deeper" / "c.txt"
    correlation.write(target, correlation.Correlation(1, "cmu41.txt", (("A", "LFWT", ""),)))
    assert target.read_text().startswith("1 WANDS")
    with pytest.raises(ValueError):
        with atomic.atomic_open(target, "w", encoding="utf-8") as fh:
            fh.write("half")
            raise ValueError("stop")
    assert target.read_text().startswith("1 WANDS") and sorted(os.listdir(target.parent)) == ["c.txt"]


def test_atomic_path_needs_the_writer_to_write(tmp_path):
    target = tmp_path / "out.bvh"
    with pytest.raises(atomic.WriteError) as info:
        with atomic.atomic_path(target):
            pass
    assert str(info.value) == f"{target}: the writer wrote nothing"
    with atomic.atomic_path(target) as tmp:
        tmp.write_text("HIERARCHY")
    assert target.read_text() == "HIERARCHY" and sorted(os.listdir(tmp_path)) == ["out.bvh"]
