"""The public surface: every name of mocapdb.__all__ and every public method or property has a
docstring, and the type stubs (.pyi) declare every public name of the modules they describe."""

import ast
import inspect
import pathlib

import mocapdb
from mocapdb import _mocapdb

PACKAGE = pathlib.Path(mocapdb.__file__).parent


def _public(obj):
    return [n for n in dir(obj) if not n.startswith("_")]


def test_every_public_name_has_a_docstring():
    missing = []
    for name in mocapdb.__all__:
        obj = getattr(mocapdb, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member in _public(obj):
                if member in dir(list) and obj in (mocapdb.Rows, mocapdb.QueryResult):
                    continue  # list's own methods
                if not (getattr(obj, member).__doc__ or "").strip():
                    missing.append(f"{name}.{member}")
    assert missing == []


def _stub_names(path):
    tree = ast.parse(path.read_text())
    names = {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names[node.name] = {n.name for n in node.body
                                if isinstance(n, (ast.FunctionDef, ast.AnnAssign)) and
                                hasattr(n, "name")} if isinstance(node, ast.ClassDef) else set()
    return names


def test_the_stubs_declare_every_public_name():
    stubs = _stub_names(PACKAGE / "_mocapdb.pyi")
    for name in _public(_mocapdb):
        assert name in stubs, f"_mocapdb.pyi lacks {name}"
        obj = getattr(_mocapdb, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member in _public(obj):
                assert member in stubs[name], f"_mocapdb.pyi lacks {name}.{member}"
    archive_stubs = _stub_names(PACKAGE / "archive.pyi")
    for name in ("Archive", "Rows", "QueryResult", "open"):
        assert name in archive_stubs
    for member in _public(mocapdb.Archive):
        assert member in archive_stubs["Archive"], f"archive.pyi lacks Archive.{member}"
    assert (PACKAGE / "py.typed").exists()
