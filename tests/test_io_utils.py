"""Atomic writes: a writer that fails leaves nothing behind (no partial file, no temporary), one that succeeds leaves
exactly its output, and the temporary path keeps the final suffix for writers that infer the format from it."""

from __future__ import annotations

import pytest

from pose6daug.core.io_utils import atomic, atomic_write_text, write_json


class Boom(Exception):
    pass


def test_a_file_replaces_the_old_one_and_no_temporary_stays(tmp_path):
    final = tmp_path / "table.parquet"
    final.write_text("old")
    with atomic(final) as tmp:
        assert (
            tmp.parent == final.parent and tmp.name.startswith(".table.parquet.tmp-") and tmp.suffix == ".parquet"
        )
        assert not tmp.exists()
        tmp.write_text("new")
    assert final.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.parquet"]


def test_a_failed_write_leaves_no_partial_file(tmp_path):
    final = tmp_path / "out.h5"
    with pytest.raises(Boom), atomic(final) as tmp:
        tmp.write_text("half")
        raise Boom
    assert list(tmp_path.iterdir()) == []
    final.write_text("old")
    with pytest.raises(Boom), atomic(final) as tmp:
        tmp.write_text("half")
        raise Boom
    assert final.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.h5"]


def test_a_folder_replaces_the_old_one_or_nothing_changes(tmp_path):
    final = tmp_path / "episode"
    (final / "stale").mkdir(parents=True)
    with atomic(final, folder=True) as tmp:
        assert tmp.is_dir()
        (tmp / "meta.json").write_text("{}")
    assert [p.name for p in final.iterdir()] == ["meta.json"]
    with pytest.raises(Boom), atomic(final, folder=True) as tmp:
        (tmp / "frames.npz").write_text("half")
        raise Boom
    assert [p.name for p in final.iterdir()] == ["meta.json"]
    assert [p.name for p in tmp_path.iterdir()] == ["episode"]


def test_a_folder_its_writer_creates_itself(tmp_path):
    """``folder=False`` for a folder: the writer (lerobot's dataset writer) makes it, the rename publishes it."""
    final = tmp_path / "dataset"
    with atomic(final) as tmp:
        (tmp / "meta").mkdir(parents=True)
        (tmp / "meta" / "info.json").write_text("{}")
    assert (final / "meta" / "info.json").exists() and [p.name for p in tmp_path.iterdir()] == ["dataset"]
    with pytest.raises(Boom), atomic(tmp_path / "other") as tmp:
        (tmp / "data").mkdir(parents=True)
        raise Boom
    assert [p.name for p in tmp_path.iterdir()] == ["dataset"]


def test_the_text_writers_leave_no_temporary(tmp_path):
    atomic_write_text(tmp_path / "a" / "notes.md", "hello\n")
    write_json(tmp_path / "a" / "x.json", {"k": 1})
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["notes.md", "x.json"]
