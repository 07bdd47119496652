"""mocapdb.Archive: an archive opened from Python, over the C++ handle (_mocapdb._Archive).

Every method returns plain Python values in the shapes of the CLI's JSON (`mocapdb list --json`,
`query --json`, `import --json`, `config --json`, `eval --json`), so a notebook and the command
line agree field for field. Errors are mocapdb.Error subclasses carrying the C++ message. Long
calls (import_files, query, reindex, sql, eval) release the GIL and stop at Ctrl-C.
"""

import os

from . import _mocapdb


class Rows(list):
    """A list of dicts (one per motion, row or result) that turns into a pandas DataFrame."""

    def to_pandas(self):
        """The rows as a pandas.DataFrame; a `labels` dict becomes one column per label key
        ("labels.content", ...). Needs pandas (optional: Debian's python3-pandas)."""
        try:
            import pandas
        except ImportError as e:  # pandas is optional
            raise ImportError("to_pandas() needs pandas (apt install python3-pandas)") from e
        records = []
        for row in self:
            flat = {k: v for k, v in row.items() if k != "labels"}
            for key, value in (row.get("labels") or {}).items():
                flat["labels." + key] = value
            records.append(flat)
        return pandas.DataFrame.from_records(records)


class QueryResult(Rows):
    """The ranked results of Archive.query (dicts with rank, motion_id, name, labels, score,
    raw_score, segment, path), best first, and what `mocapdb query --json` reports beside
    them as attributes: query, configuration, measure, k, where, partial, timing (prepare_ms,
    filter_ms, coarse_ms, rerank_ms, total_ms), passed_filter, candidates, skipped_short,
    other_layouts, comparison, coarse, coarse_filter (None when every motion was scored), exact."""

    def __init__(self, answer):
        super().__init__(answer["results"])
        self._answer = {k: v for k, v in answer.items() if k != "results"}
        for key, value in self._answer.items():
            setattr(self, key, value)

    def as_dict(self):
        """Everything as one dict, in the layout of `mocapdb query --json`."""
        out = dict(self._answer)
        out["results"] = list(self)
        return out


def _paths(paths):
    if isinstance(paths, (str, os.PathLike)):
        return [os.fspath(paths)]
    return [os.fspath(p) for p in paths]


class Archive:
    """An open archive (mocapdb.open). Not copied; usable from several threads (calls are
    serialised). The file stays open until the object is gone or close() is called."""

    def __init__(self, handle):
        self._handle = handle

    @property
    def _h(self):
        if self._handle is None:
            raise _mocapdb.InvalidInput("archive: closed")
        return self._handle

    @property
    def path(self):
        """The path or URI given to open()."""
        return self._h.path

    @property
    def read_only(self):
        """True when opened with read_only=True: every write raises NotSupported."""
        return self._h.read_only

    def close(self):
        """Closes the archive (once no call of it is running). Further calls raise InvalidInput."""
        self._handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        state = "closed" if self._handle is None else ("read-only" if self.read_only else "open")
        return f"<mocapdb.Archive {self._handle.path if self._handle else ''!r} {state}>"

    def import_files(self, paths, labels=None, tags=None, sidecars=True, jobs=0, fps=None,
                     asf=None):
        """Imports motion files and folders (searched recursively) as `mocapdb import` does:
        labels from the file name pattern `labels` ('{dataset}_{content}_{style}_{take}'), from
        sidecar NAME.json files (sidecars=True) and from `tags` (dict); parsing on `jobs`
        threads (0 = all cores); each file stored all or nothing (on SQLite up to 32 files in
        one transaction, a savepoint each). AMC files: `fps` (default 120) and
        the `asf` skeleton. Returns the import summary (files, inserted, updated, skipped,
        failed, formats, warnings, failures, seconds, jobs, results: one dict per file with
        path, status and motion_id, name, frames, format, note or error). A bad file fails
        alone (reported in results); NotSupported when read-only."""
        return self._h.import_files(_paths(paths), labels or "", dict(tags or {}), sidecars,
                                    jobs, fps, asf)

    def list(self, where=None):
        """Motions passing the SQL filter `where` (the `list --where` syntax, over id, name,
        source, format, frames, fps, duration, joints, imported_at and one column per label
        key), as Rows of dicts with the fields of `mocapdb list --json`. InvalidInput
        "--where: no such column: x" for a bad filter."""
        return Rows(self._h.list(where or ""))

    def info(self, id_or_name):
        """One motion's row (the fields of `mocapdb info --json`) by id or exact name.
        NotFound when there is none; InvalidInput when a name is ambiguous."""
        return self._h.info(id_or_name)

    def motion(self, id_or_name):
        """The stored motion (mocapdb.Motion: name, fps, joints, parents, positions as a
        float32 array frames x joints x 3, labels). NotFound when there is none."""
        return self._h.motion(id_or_name)

    def remove(self, ids):
        """Removes motions (an id or name, or a list of them) in one transaction; nothing is
        removed when one is unknown (NotFound)."""
        if isinstance(ids, (int, str)):
            ids = [ids]
        self._h.remove(list(ids))

    def set_label(self, id_or_name, key, value):
        """Sets label `key` of a motion to `value` (replacing any previous value)."""
        self._h.set_label(id_or_name, key, value)

    def accept_suggested_label(self, id_or_name, key):
        """Accepts a motion's suggested label `key` (stored by `mocapdb suggest --apply`): it
        becomes a given label with the same value, which is returned. NotFound when the motion
        has no suggestion of that key; NotSupported when read-only."""
        return self._h.accept_suggested_label(id_or_name, key)

    def reject_suggested_label(self, id_or_name, key):
        """Rejects (removes) a motion's suggested label `key`; its given labels are untouched.
        Errors as accept_suggested_label."""
        self._h.reject_suggested_label(id_or_name, key)

    def config(self, preset=None, key=None, summary=None, segments=None, default=False):
        """Shows (no arguments) or changes the archive's search configuration, as `mocapdb
        config --json`: preparation `preset` ("default", "paper", "positions") or a
        PrepareOptionsKey text `key`, summary "paa" (with `segments`) or "statistics";
        default=True restores the default. A change makes stored sequences stale until
        reindex(). Returns configuration (id, key, prepare, summary, created_at), changed,
        motions, prepared, missing, configurations."""
        return self._h.config(preset, key, summary, segments, default)

    def reindex(self):
        """Prepares every motion lacking the current configuration's sequences and rebuilds the
        indexes, as `mocapdb reindex --json`: motions, up_to_date, prepared, failures,
        index_points, window_points, seconds."""
        return self._h.reindex()

    def query(self, clip, measure="altk", k=10, where=None, partial=False, slide=None,
              candidates=None, exact=False, path=False, frames=None, skeleton=None, fps=None,
              timeout=None):
        """Ranks the archive against `clip` as `mocapdb query` does: a stored motion id (it is
        left out of its results), a motion file path, a mocapdb.Motion, or joint positions
        (frames, joints, 3) on the rig of stored motion `skeleton` (default: the first with as
        many joints) at `fps`. `frames=(first, last)` cuts the clip (inclusive). measure
        "altk", "dtw" or "amss"; `where` an SQL filter; partial=True finds each motion's best
        segment (slide: sliding windows instead of the subsequence alignment); `candidates`
        for the coarse filter (None = its default), exact=True skips it; path=True adds each
        hit's alignment path ((L, 2) int64: query clip frame, motion frame). `timeout` in
        seconds stops the engine when it runs longer (Cancelled). Ctrl-C stops the engine too
        and raises KeyboardInterrupt; the archive is untouched either way. Returns a
        QueryResult whose ranks and scores equal `mocapdb query --json`'s."""
        answer = self._h.query(clip, measure, k, where, partial, slide, candidates, exact, path,
                               None if frames is None else tuple(frames), skeleton, fps, timeout)
        return QueryResult(answer)

    def sql(self, statement, write=False):
        """Runs SQL with mocapdb's functions (similarity(), label(), labels(), similar(),
        similar_stats()) as `mocapdb sql` does, read-only unless write=True (then the whole
        text is one transaction). Returns the last statement's rows as Rows of dicts."""
        return Rows(self._h.sql(statement, write))

    def eval(self, label, experiment="loo", measures=("altk", "dtw", "amss"), preset="default",
             key=None, composites=30, seed=1, slide=20, bootstrap_seed=1):
        """The paper's experiments as `mocapdb eval --json`: "loo" (Experiment 1, leave-one-out
        1-NN) or "composite" (Experiment 2: `composites` composites drawn with `seed`, sliding
        windows every `slide` frames, 0 = subsequence) on every motion with label `label`,
        prepared with `preset` or `key`. Returns experiment, label, configuration, motions,
        skipped and measures (accuracy, queries, correct, pairs, us_per_pair, confusions,
        per_label, and for composites the strict and chance accuracies; Experiment 1 adds
        `ranking`: mAP, P@k and R@k for k = 1, 5, 10 and NDCG@10 as {value, lower, upper,
        chance}, the 95 % bootstrap interval over queries seeded with `bootstrap_seed`, and
        per_label)."""
        return self._h.eval(label, experiment, list(measures), preset, key, composites, seed,
                            slide, bootstrap_seed)


def open(path, create=False, read_only=False):  # noqa: A001  (the package's verb)
    """Opens the archive at `path` (a file, or a URI the storage layer accepts), creating an
    empty one with create=True. read_only=True opens it for reading only: every write raises
    NotSupported and nothing is changed. NotFound "<path>: no such archive" when missing;
    Corruption or InvalidInput for a file that is not a mocapdb archive."""
    return Archive(_mocapdb._Archive.open(os.fspath(path), create, read_only))
