"""Scene files (FBX, glTF, Collada; issue 19) from Python: import_files stores each animation of a
file holding several as its own motion, as `mocapdb import` does (the same search::ImportFiles),
and the installed package starts the helper program mocapdb-scene-parse that python/setup.py
put beside the extension module (importers/isolated_parse.h), not one of a build tree."""

import json
import os
import pathlib
import shutil
import subprocess
import sys

import mocapdb

from conftest import PATTERN

CLIP = "dataset-1_walk_active_001"


def _two_animation_gltf(tmp_path, bandai, cli):
    """A .gltf holding two animations, frames 0-69 ("Start") and 70-145 ("End") of a real clip:
    each part written by `mocapdb export --format gltf` (assimp), the documents merged here."""
    db = tmp_path / "source.mocapdb"
    cli("import", db, bandai / f"{CLIP}.bvh", "--no-sidecar", "-q")
    merged = None
    for k, (name, frames) in enumerate((("Start", "0:69"), ("End", "70:145"))):
        part = tmp_path / f"part{k}.gltf"
        cli("export", db, 1, "--format", "gltf", "--frames", frames, "-o", part)
        doc = json.loads(part.read_text())
        animation = dict(doc["animations"][0], name=name)
        if merged is None:
            merged = dict(doc, animations=[animation])
            continue
        buffers, views, accessors = (len(merged[key]) for key in
                                     ("buffers", "bufferViews", "accessors"))
        merged["buffers"] += doc["buffers"]
        merged["bufferViews"] += [dict(v, buffer=v["buffer"] + buffers) for v in doc["bufferViews"]]
        merged["accessors"] += [dict(a, bufferView=a["bufferView"] + views)
                                for a in doc["accessors"]]
        animation["samplers"] = [dict(s, input=s["input"] + accessors,
                                      output=s["output"] + accessors)
                                 for s in animation["samplers"]]
        assert [n.get("name") for n in doc["nodes"]] == [n.get("name") for n in merged["nodes"]]
        merged["animations"].append(animation)
    path = tmp_path / f"{CLIP}.gltf"
    path.write_text(json.dumps(merged))
    return path


def test_each_animation_is_its_own_motion(tmp_path, bandai, cli):
    path = _two_animation_gltf(tmp_path, bandai, cli)
    by_cli = tmp_path / "cli.mocapdb"
    want = cli("import", by_cli, path, "--labels", PATTERN, "--json")
    db = mocapdb.open(tmp_path / "py.mocapdb", create=True)
    got = db.import_files([path], labels=PATTERN)
    assert (got["files"], got["inserted"], got["failed"], got["formats"]) == (1, 2, 0, {"gltf": 1})
    for key in ("files", "inserted", "updated", "skipped", "failed", "formats", "failures"):
        assert got[key] == want[key], key
    assert got["results"] == want["results"]
    assert [(r["name"], r["frames"]) for r in got["results"]] == [
        (f"{CLIP}#Start", 70), (f"{CLIP}#End", 76)]
    listed = db.list()
    assert [m["source"] for m in listed] == [f"{path}#Start", f"{path}#End"]
    assert all(m["labels"]["content"] == "walk" and m["labels"]["take"] == "001" for m in listed)
    again = db.import_files([path])
    assert [r["status"] for r in again["results"]] == ["skipped", "skipped"]


def test_the_installed_package_starts_the_helper_beside_its_module(tmp_path, bandai, cli):
    package = pathlib.Path(mocapdb.__file__).resolve().parent
    helper = package / "mocapdb-scene-parse"
    assert helper.is_file() and os.access(helper, os.X_OK), f"{helper}: not installed"
    # A copy of the package whose helper records that it was started, then runs the real one.
    copy = tmp_path / "site" / "mocapdb"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    marker = tmp_path / "started"
    wrapper = copy / "mocapdb-scene-parse"
    wrapper.write_text(f"#!/bin/sh\necho \"$0\" >> '{marker}'\nexec '{helper}' \"$@\"\n")
    wrapper.chmod(0o755)
    path = _two_animation_gltf(tmp_path, bandai, cli)
    code = ("import sys, mocapdb; db = mocapdb.open(sys.argv[1], create=True); "
            "r = db.import_files([sys.argv[2]]); print(r['inserted'], r['failed'])")
    env = {k: v for k, v in os.environ.items() if k != "MOCAPDB_SCENE_PARSE_HELPER"}
    env["PYTHONPATH"] = str(copy.parent)
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "w.mocapdb"), str(path)],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["2", "0"]
    assert marker.read_text().split() == [str(wrapper)]
