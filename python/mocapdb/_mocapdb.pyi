"""Type stubs of the extension module mocapdb._mocapdb (python/src/*.cc): the engine on arrays,
motions, and the C++ archive handle behind mocapdb.Archive (archive.py)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Array = npt.NDArray[Union[np.float32, np.float64]]
_Sequence = Union["Prepared", _Array]
_MotionRef = Union[int, str]
_Path = Union[str, os.PathLike]

class Error(Exception):
    """Base class of every mocapdb error; str(e) is the C++ message, e.code the status name."""
    code: str

class InvalidInput(Error, ValueError):
    """The caller's input is malformed: a bad file, argument, array or SQL filter."""

class NotFound(Error, LookupError):
    """A named archive, file, motion, joint or label does not exist."""

class Corruption(Error):
    """Stored data fails its own checks."""

class IOError(Error, OSError):  # noqa: A001  (mocapdb.IOError, the status code's name)
    """The operating system or SQLite could not read or write."""

class Busy(Error):
    """The archive is locked by another writer beyond the busy timeout."""

class NotSupported(Error):
    """Valid input this version cannot handle, or a write to an archive opened read-only."""

class Internal(Error):
    """A bug: an invariant of mocapdb failed."""

class Cancelled(Error):
    """The engine stopped on request before it finished (a cancelled query). A Ctrl-C during a
    call raises KeyboardInterrupt instead; Cancelled is a stop the engine itself reports."""

class Motion:
    """A motion: skeleton, frame rate, joint world positions and labels."""

    def __init__(self, positions: _Array, joints: Sequence[str], parents: Sequence[int],
                 fps: float, name: str = "array",
                 end_sites: Optional[Sequence[bool]] = None) -> None:
        """A motion from joint positions (frames, joints, 3); NaN marks a gap. End Sites
        default to the joints named "*_End". Raises InvalidInput naming the argument."""
    @property
    def id(self) -> int:
        """Archive id; 0 when not stored."""
    @property
    def name(self) -> str:
        """Display name (the file stem)."""
    @property
    def source(self) -> str:
        """Where it came from (a path)."""
    @property
    def format(self) -> str:
        """"bvh", "asf/amc", "c3d", "trc" or "array"."""
    @property
    def fps(self) -> float:
        """Frames per second."""
    @property
    def frames(self) -> int:
        """Number of frames."""
    @property
    def joints(self) -> List[str]:
        """Joint names in skeleton order."""
    @property
    def parents(self) -> List[int]:
        """Parent index of each joint; -1 for the root."""
    @property
    def end_sites(self) -> List[bool]:
        """Whether each joint is an End Site (no channels)."""
    @property
    def positions(self) -> npt.NDArray[np.float32]:
        """Read-only float32 (frames, joints, 3), no copy; NaN marks a marker gap."""
    @property
    def labels(self) -> Dict[str, str]:
        """Labels (content, style, ...)."""

class Prepared:
    """A motion prepared for comparison (prepare())."""

    @property
    def poses(self) -> npt.NDArray[np.float32]:
        """Normalised poses of every frame (frames, dims): what DTW and AMSS compare."""
    @property
    def pose_frames(self) -> npt.NDArray[np.int64]:
        """Original frame of each pose row."""
    @property
    def features(self) -> npt.NDArray[np.float32]:
        """A-LTK local features at the keypoints (keypoints, dims)."""
    @property
    def keypoints(self) -> npt.NDArray[np.int64]:
        """Original frame of each keypoint."""
    @property
    def joints(self) -> List[int]:
        """Indices of the joints used."""
    @property
    def key(self) -> str:
        """The preparation options as PrepareOptionsKey text."""

class Score:
    """One pair's similarity."""

    @property
    def measure(self) -> str:
        """"altk", "dtw" or "amss"."""
    @property
    def score(self) -> float:
        """Normalised score; larger = more similar for every measure."""
    @property
    def raw_score(self) -> float:
        """The measure's own value (SIM sum, summed distance, AMSS DP value)."""
    @property
    def path_cells(self) -> int:
        """Cells on the best path."""
    @property
    def path(self) -> Optional[npt.NDArray[np.int64]]:
        """(L, 2) pairs of (a frame, b frame) with path=True, else None."""
    @property
    def segment(self) -> Optional[Tuple[int, int]]:
        """(start_frame, end_frame) of the best segment (partial), else None."""

def read(path: _Path, fps: Optional[float] = None, asf: Optional[_Path] = None) -> Motion:
    """Reads a motion file (BVH, ASF/AMC, C3D, TRC)."""

def prepare(motion: Motion, preset: str = "default", key: Optional[str] = None) -> Prepared:
    """Prepares a motion as `mocapdb compare` does (preset default, paper, positions or key)."""

def dtw(a: _Sequence, b: _Sequence, path: bool = False, band: int = -1) -> Score:
    """DTW: score = -(summed distance / path cells)."""

def altk(a: _Sequence, b: _Sequence, path: bool = False) -> Score:
    """A-LTK: score = SIM / path cells, in [-1, 1]."""

def amss(a: _Sequence, b: _Sequence, path: bool = False, form: str = "unconstrained") -> Score:
    """AMSS of the frame differences, score in [0, 1]."""

def partial(query: _Sequence, motion: _Sequence, measure: str = "altk",
            slide: Optional[int] = None, path: bool = False) -> Score:
    """The best segment of `motion` for the whole `query`."""

class _Archive:
    """The C++ handle behind mocapdb.Archive."""

    @staticmethod
    def open(path: str, create: bool = False, read_only: bool = False) -> "_Archive": ...
    @property
    def path(self) -> str: ...
    @property
    def read_only(self) -> bool: ...
    def list(self, where: str = "") -> List[Dict[str, Any]]: ...
    def info(self, id_or_name: _MotionRef) -> Dict[str, Any]: ...
    def motion(self, id_or_name: _MotionRef) -> Motion: ...
    def remove(self, ids: List[_MotionRef]) -> None: ...
    def set_label(self, id_or_name: _MotionRef, key: str, value: str) -> None: ...
    def accept_suggested_label(self, id_or_name: _MotionRef, key: str) -> str: ...
    def reject_suggested_label(self, id_or_name: _MotionRef, key: str) -> None: ...
    def config(self, preset: Optional[str] = None, key: Optional[str] = None,
               summary: Optional[str] = None, segments: Optional[int] = None,
               default: bool = False) -> Dict[str, Any]: ...
    def reindex(self) -> Dict[str, Any]: ...
    def import_files(self, paths: List[str], labels: str = "", tags: Dict[str, str] = ...,
                     sidecars: bool = True, jobs: int = 0, fps: Optional[float] = None,
                     asf: Optional[_Path] = None) -> Dict[str, Any]: ...
    def query(self, clip: Any, measure: str = "altk", k: int = 10, where: Optional[str] = None,
              partial: bool = False, slide: Optional[int] = None,
              candidates: Optional[int] = None, exact: bool = False, path: bool = False,
              frames: Optional[Tuple[int, int]] = None, skeleton: Optional[_MotionRef] = None,
              fps: Optional[float] = None, timeout: Optional[float] = None) -> Dict[str, Any]: ...
    def sql(self, statement: str, write: bool = False) -> List[Dict[str, Any]]: ...
    def eval(self, label: str, experiment: str = "loo", measures: List[str] = ...,
             preset: str = "default", key: Optional[str] = None, composites: int = 30,
             seed: int = 1, slide: int = 20, bootstrap_seed: int = 1) -> Dict[str, Any]: ...
