"""Errors: each raises its mocapdb.Error subclass with the C++ message naming the value at
fault, and nothing of the archive changes."""

import hashlib
import pathlib

import numpy as np
import pytest

import mocapdb


def _digest(path):
    """The archive file's bytes, to show that a failed call changed nothing."""
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def test_the_classes_form_one_hierarchy():
    for cls, builtin, code in ((mocapdb.InvalidInput, ValueError, "InvalidArgument"),
                               (mocapdb.NotFound, LookupError, "NotFound"),
                               (mocapdb.IOError, OSError, "IOError"),
                               (mocapdb.Corruption, Exception, "Corruption"),
                               (mocapdb.Busy, Exception, "Busy"),
                               (mocapdb.NotSupported, Exception, "NotSupported"),
                               (mocapdb.Internal, Exception, "Internal")):
        assert issubclass(cls, mocapdb.Error) and issubclass(cls, builtin)
        assert cls.code == code and cls.__module__ == "mocapdb"


@pytest.mark.parametrize("array,message", [
    (np.zeros((5, 3), dtype=np.int64),
     "dtw(): argument a: expected a float32 or float64 array, got int64"),
    (np.zeros(5), r"dtw\(\): argument a: expected shape \(frames, dims\), got \(5,\)"),
    (np.zeros((0, 3)), r"dtw\(\): argument a: expected at least one frame and one dimension, "
                       r"got shape \(0, 3\)"),
    (np.array([[0.0, np.nan, 0.0]]),
     r"dtw\(\): argument a: value at row 0, column 1 is nan \(finite values are needed\)"),
    ([[0.0, 1.0, 2.0]], "dtw(): argument a: expected a numpy array, got list"),
])
def test_a_wrong_array_names_the_argument(array, message):
    with pytest.raises(mocapdb.InvalidInput, match=message if "\\" in message else
                       message.replace("(", r"\(").replace(")", r"\)")):
        mocapdb.dtw(array, np.zeros((4, 3)))


def test_unequal_dims_and_bad_partial_raise_invalid_input():
    with pytest.raises(mocapdb.InvalidInput,
                       match=r"^altk\(\): a has 3 dims per row, b has 4: they must be equal$"):
        mocapdb.altk(np.zeros((4, 3)), np.zeros((4, 4)))
    with pytest.raises(mocapdb.InvalidInput, match="query has 9 frames, motion has 4"):
        mocapdb.partial(np.ones((9, 2)), np.ones((4, 2)), measure="dtw")
    with pytest.raises(mocapdb.InvalidInput, match='unknown measure "dtx"'):
        mocapdb.partial(np.ones((2, 2)), np.ones((4, 2)), measure="dtx")


def test_a_missing_archive_or_file_is_not_found(tmp_path):
    missing = tmp_path / "nothing.mocapdb"
    with pytest.raises(mocapdb.NotFound, match=f"^{missing}: no such archive$"):
        mocapdb.open(missing)
    assert not missing.exists()
    with pytest.raises(mocapdb.IOError, match="nothing.bvh: No such file or directory"):
        mocapdb.read(tmp_path / "nothing.bvh")
    not_archive = tmp_path / "text.mocapdb"
    not_archive.write_text("hello, this is not SQLite " * 100)
    with pytest.raises(mocapdb.Corruption, match="not a mocapdb archive"):
        mocapdb.open(not_archive)


def test_a_bad_where_is_invalid_input_and_changes_nothing(small_archive):
    db = small_archive
    before, digest = db.list(), _digest(db.path)
    with pytest.raises(mocapdb.InvalidInput, match="^--where: no such column: contnt$"):
        db.list(where="contnt = 'walk'")
    with pytest.raises(mocapdb.InvalidInput, match="^--where: no such column: contnt$"):
        db.query(1, where="contnt = 'walk'")
    with pytest.raises(mocapdb.InvalidInput, match='^--where: near ";": syntax error$'):
        db.list(where="1; DELETE FROM motions")
    assert db.list() == before
    assert _digest(db.path) == digest
    with pytest.raises(mocapdb.NotFound, match=r"motion 999$"):
        db.info(999)
    with pytest.raises(mocapdb.NotFound, match='no motion with id or name "nobody"'):
        db.motion("nobody")


def test_writes_to_a_read_only_archive_raise_not_supported(small_archive, bandai, tmp_path):
    path = pathlib.Path(small_archive.path)
    small_archive.close()
    digest = _digest(path)
    db = mocapdb.open(path, read_only=True)
    before = db.list()
    message = f"^{path}: archive opened read-only$"
    with pytest.raises(mocapdb.NotSupported, match=message):
        db.import_files([bandai / "dataset-1_run_normal_001.bvh"])
    with pytest.raises(mocapdb.NotSupported, match=message):
        db.remove(1)
    with pytest.raises(mocapdb.NotSupported, match=message):
        db.set_label(1, "quality", "bad")
    with pytest.raises(mocapdb.NotSupported):
        db.config(preset="paper")
    with pytest.raises(mocapdb.NotSupported, match=message):
        db.sql("DELETE FROM motions", write=True)
    with pytest.raises(mocapdb.InvalidInput, match="read-only: pass write=True"):
        db.sql("DELETE FROM motions")
    assert db.list() == before and len(before) == 15
    db.close()
    assert _digest(path) == digest


def test_bad_arguments_name_the_value(small_archive):
    with pytest.raises(mocapdb.InvalidInput, match='^query\\(\\): measure: measure: unknown'):
        small_archive.query(1, measure="fast")
    with pytest.raises(mocapdb.InvalidInput, match=r"query: k must be at least 1, got 0"):
        small_archive.query(1, k=0)
    with pytest.raises(mocapdb.InvalidInput, match=r"candidates -1: must be 0"):
        small_archive.query(1, candidates=-1)
    with pytest.raises(mocapdb.InvalidInput, match=r'preset "fancy": expected default'):
        mocapdb.prepare(small_archive.motion(1), preset="fancy")
    with pytest.raises(mocapdb.InvalidInput, match="expected a motion id, a file path"):
        small_archive.query(1.5)
    with pytest.raises(mocapdb.InvalidInput, match=r"^archive: closed$"):
        small_archive.close()
        small_archive.list()
