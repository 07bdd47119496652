"""Type stubs of mocapdb.archive (Archive, Rows, QueryResult, open)."""

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._mocapdb import Motion, _Archive

_MotionRef = Union[int, str]
_Path = Union[str, os.PathLike]
_Clip = Union[int, _Path, Motion, npt.NDArray[Union[np.float32, np.float64]]]

class Rows(List[Dict[str, Any]]):
    """A list of dicts that turns into a pandas DataFrame."""
    def to_pandas(self) -> Any:
        """A pandas.DataFrame, labels as "labels.<key>" columns (needs pandas)."""

class QueryResult(Rows):
    """Ranked results (rank, motion_id, name, labels, score, raw_score, segment, path) and what
    `mocapdb query --json` reports beside them."""
    query: Dict[str, Any]
    configuration: Dict[str, Any]
    measure: str
    k: int
    where: str
    partial: bool
    timing: Dict[str, float]
    passed_filter: int
    candidates: int
    skipped_short: int
    other_layouts: int
    comparison: str
    coarse: bool
    coarse_filter: Optional[str]
    exact: bool
    def __init__(self, answer: Dict[str, Any]) -> None: ...
    def as_dict(self) -> Dict[str, Any]:
        """Everything in the layout of `mocapdb query --json`."""

class Archive:
    """An open archive (open())."""
    def __init__(self, handle: _Archive) -> None: ...
    @property
    def path(self) -> str:
        """The path or URI given to open()."""
    @property
    def read_only(self) -> bool:
        """True when every write raises NotSupported."""
    def close(self) -> None:
        """Closes the archive."""
    def __enter__(self) -> "Archive": ...
    def __exit__(self, *exc: Any) -> None: ...
    def import_files(self, paths: Union[_Path, Iterable[_Path]], labels: Optional[str] = None,
                     tags: Optional[Mapping[str, str]] = None, sidecars: bool = True,
                     jobs: int = 0, fps: Optional[float] = None,
                     asf: Optional[_Path] = None) -> Dict[str, Any]:
        """Imports files and folders; the summary of `mocapdb import --json`."""
    def list(self, where: Optional[str] = None) -> Rows:
        """Motions passing the filter, as `mocapdb list --json`."""
    def info(self, id_or_name: _MotionRef) -> Dict[str, Any]:
        """One motion's row."""
    def motion(self, id_or_name: _MotionRef) -> Motion:
        """The stored motion with its positions."""
    def remove(self, ids: Union[_MotionRef, Iterable[_MotionRef]]) -> None:
        """Removes motions in one transaction."""
    def set_label(self, id_or_name: _MotionRef, key: str, value: str) -> None:
        """Sets one label."""
    def accept_suggested_label(self, id_or_name: _MotionRef, key: str) -> str:
        """A suggested label becomes a given one; returns its value."""
    def reject_suggested_label(self, id_or_name: _MotionRef, key: str) -> None:
        """Removes a suggested label."""
    def config(self, preset: Optional[str] = None, key: Optional[str] = None,
               summary: Optional[str] = None, segments: Optional[int] = None,
               default: bool = False) -> Dict[str, Any]:
        """Shows or changes the search configuration, as `mocapdb config --json`."""
    def reindex(self) -> Dict[str, Any]:
        """Prepares what the current configuration lacks, as `mocapdb reindex --json`."""
    def query(self, clip: _Clip, measure: str = "altk", k: int = 10,
              where: Optional[str] = None, partial: bool = False, slide: Optional[int] = None,
              candidates: Optional[int] = None, exact: bool = False, path: bool = False,
              frames: Optional[Sequence[int]] = None, skeleton: Optional[_MotionRef] = None,
              fps: Optional[float] = None, timeout: Optional[float] = None) -> QueryResult:
        """Ranks the archive against a clip, as `mocapdb query --json`; Cancelled after
        `timeout` seconds, KeyboardInterrupt on Ctrl-C (the engine stops either way)."""
    def sql(self, statement: str, write: bool = False) -> Rows:
        """SQL with mocapdb's functions, as `mocapdb sql --json`."""
    def eval(self, label: str, experiment: str = "loo",
             measures: Sequence[str] = ("altk", "dtw", "amss"), preset: str = "default",
             key: Optional[str] = None, composites: int = 30, seed: int = 1,
             slide: int = 20, bootstrap_seed: int = 1) -> Dict[str, Any]:
        """The paper's experiments, as `mocapdb eval --json`."""

def open(path: _Path, create: bool = False, read_only: bool = False) -> Archive:
    """Opens (or with create=True creates) an archive."""
