"""Shared fixtures of the Python package's tests (run by scripts/test.sh).

The tests read the real clips of ../shared/data (never copied): MOCAPDB_SHARED_DATA names the
folder (scripts/test.sh passes the CMake cache's value), else <repository>/../shared/data.
Results are compared with the `mocapdb` executable of the same build: MOCAPDB_CLI, else
<repository>/build-python/cli/mocapdb. Without either the tests are skipped, except under CI
(CI=true), where they fail.

The PostgreSQL tests run on a real server: the session fixture `postgres` starts a throwaway
cluster with scripts/test_postgres.sh (in a fresh folder under /tmp, on a Unix socket only) and
stops it whatever happens. Without PostgreSQL's binaries (pg_ctl, initdb) they are skipped,
except under CI, where they fail; a server that does not start fails them.
"""

import atexit
import json
import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import uuid

import pytest

import mocapdb

# The Ctrl-C tests need Python's own SIGINT handler, which Python installs only when SIGINT is
# not ignored at start: a job started in the background by a non-interactive shell inherits it
# ignored (POSIX), and such a CI run would then see no KeyboardInterrupt at all.
signal.signal(signal.SIGINT, signal.default_int_handler)

REPO = pathlib.Path(__file__).resolve().parents[2]
DATA = pathlib.Path(os.environ.get("MOCAPDB_SHARED_DATA") or REPO.parent / "shared" / "data")
BANDAI = DATA / "bandai-namco-1" / "data"
CLI = pathlib.Path(os.environ.get("MOCAPDB_CLI") or REPO / "build-python" / "cli" / "mocapdb")
PATTERN = "{dataset}_{content}_{style}_{take}"


def _need(path, what):
    if path.exists():
        return
    message = f"{what} not found at {path}"
    if os.environ.get("CI") == "true":
        pytest.fail(message)
    pytest.skip(message)


def _postgres_bin():
    """The folder of pg_ctl and initdb as scripts/test_postgres.sh finds them, or None."""
    for folder in (pathlib.Path("/usr/lib/postgresql/15/bin"),
                   pathlib.Path(shutil.which("pg_ctl") or "/nonexistent").parent):
        if (folder / "pg_ctl").exists() and (folder / "initdb").exists():
            return folder
    return None


class Postgres:
    """A running throwaway cluster: `database()` creates an empty database and returns its URI."""

    def __init__(self, folder, bin_folder):
        self.folder = folder
        self.bin = bin_folder
        self.admin = f"postgresql:///postgres?host={folder}/socket&port=5432&user=postgres"

    def database(self):
        name = "py_" + uuid.uuid4().hex[:12]
        done = subprocess.run([str(self.bin / "psql"), "-X", "-q", "-v", "ON_ERROR_STOP=1",
                               "-h", f"{self.folder}/socket", "-p", "5432", "-U", "postgres",
                               "-d", "postgres", "-c", f"CREATE DATABASE {name}"],
                              capture_output=True, text=True)
        assert done.returncode == 0, f"CREATE DATABASE {name}: {done.stderr}"
        return f"postgresql:///{name}?host={self.folder}/socket&port=5432&user=postgres"


@pytest.fixture(scope="session")
def postgres():
    """A PostgreSQL cluster for the session (scripts/test_postgres.sh start ... stop)."""
    bin_folder = _postgres_bin()
    if bin_folder is None:
        message = "PostgreSQL's binaries (pg_ctl, initdb) not found"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    # Not under pytest's tmp folder: as root the server runs as `postgres`, which cannot enter
    # /tmp/pytest-of-root (mode 0700). The script recreates the folder and gives it to postgres.
    folder = tempfile.mkdtemp(prefix="mocapdb-pg-", dir="/tmp")
    script = REPO / "scripts" / "test_postgres.sh"

    def stop():
        subprocess.run(["bash", str(script), "stop", folder], capture_output=True)

    atexit.register(stop)  # also when the session dies before its teardown
    try:
        started = subprocess.run(["bash", str(script), "start", folder], capture_output=True,
                                 text=True)
        assert started.returncode == 0, f"test_postgres.sh start {folder}: {started.stderr}"
        yield Postgres(folder, bin_folder)
    finally:
        stop()
        atexit.unregister(stop)


@pytest.fixture(scope="session")
def bandai():
    """The Bandai Namco clips' folder."""
    _need(BANDAI, "the Bandai Namco clips (../shared/data)")
    return BANDAI


@pytest.fixture(scope="session")
def cli():
    """Runs the mocapdb executable and returns its parsed JSON output (exit status 0 asserted)."""
    _need(CLI, "the mocapdb executable (MOCAPDB_CLI)")

    def run(*args, status=0):
        done = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)
        assert done.returncode == status, f"mocapdb {' '.join(map(str, args))}: {done.stderr}"
        return json.loads(done.stdout) if "--json" in args else done.stdout

    return run


@pytest.fixture(scope="session")
def take1_files(bandai):
    """Take 001 of every content and style: 156 clips."""
    files = sorted(bandai.glob("dataset-1_*_001.bvh"))
    assert len(files) == 156
    return files


@pytest.fixture(scope="session")
def archive_path(tmp_path_factory, take1_files):
    """An archive of the 156 take-001 clips, imported by the Python package with labels from
    the names. Tests must not change it (the writing tests make their own)."""
    path = tmp_path_factory.mktemp("archive") / "take1.mocapdb"
    db = mocapdb.open(path, create=True)
    report = db.import_files(take1_files, labels=PATTERN)
    assert (report["files"], report["inserted"], report["failed"]) == (156, 156, 0)
    db.close()
    return path


@pytest.fixture(scope="session")
def three_contents(tmp_path_factory, bandai):
    """An archive of the take-001 clips of bow, run and walk (for the experiments)."""
    path = tmp_path_factory.mktemp("three") / "three.mocapdb"
    db = mocapdb.open(path, create=True)
    files = [f for c in ("bow", "run", "walk") for f in sorted(bandai.glob(f"dataset-1_{c}_*_001.bvh"))]
    assert db.import_files(files, labels=PATTERN)["inserted"] == len(files) == 45
    return db


@pytest.fixture()
def small_archive(tmp_path, bandai):
    """A fresh writable archive of the 15 walk clips of take 001 (for tests that write)."""
    path = tmp_path / "walks.mocapdb"
    db = mocapdb.open(path, create=True)
    db.import_files(sorted(bandai.glob("dataset-1_walk_*_001.bvh")), labels=PATTERN)
    return db
