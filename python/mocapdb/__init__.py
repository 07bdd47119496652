"""mocapdb: a motion capture archive with similarity search, over mocapdb's C++ engine.

    import mocapdb
    db = mocapdb.open("bandai.mocapdb", create=True)
    db.import_files(["../shared/data/bandai-namco-1/data"],
                    labels="{dataset}_{content}_{style}_{take}")
    hits = db.query(1, k=5, path=True)          # like `mocapdb query DB --id 1 -k 5 --json`
    a, b = (mocapdb.prepare(db.motion(i)) for i in (1, hits[0]["motion_id"]))
    print(mocapdb.altk(a, b).score)             # like `mocapdb compare`

Archives: open() and Archive (archive.py). Engine functions on arrays: prepare, dtw, altk, amss,
partial (the C++ module, _mocapdb). Errors: Error and one subclass per status code.
"""

from ._mocapdb import (  # noqa: F401  (re-exported)
    Busy,
    Corruption,
    Error,
    Internal,
    InvalidInput,
    IOError,
    Motion,
    NotFound,
    NotSupported,
    Prepared,
    Score,
    altk,
    amss,
    dtw,
    partial,
    prepare,
    read,
)
from .archive import Archive, QueryResult, Rows, open  # noqa: F401

__version__ = "0.1.0"

__all__ = [
    "Archive", "Busy", "Corruption", "Error", "IOError", "Internal", "InvalidInput", "Motion",
    "NotFound", "NotSupported", "Prepared", "QueryResult", "Rows", "Score", "altk", "amss", "dtw",
    "open", "partial", "prepare", "read",
]
