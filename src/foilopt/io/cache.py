"""The on-disk cache of finished points (fronts and sweeps): rerun an interrupted study and it
resumes where it stopped, ending with the same table.

A point is stored as one ``.npz`` file named by a hash of everything it depends on: what
the caller puts in the key (the problem spec, the path of limits leading to the point),
foilopt's own source code and the versions of CasADi, NumPy and SciPy. A point computed by
other code is therefore never reused as if this code had computed it.
"""

from __future__ import annotations

import hashlib
import io
import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from foilopt.io.results import atomic_write, jsonable


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of foilopt's own source and the versions of CasADi, NumPy and SciPy."""
    import casadi
    import scipy

    h = hashlib.sha256(f"casadi {casadi.__version__} numpy {np.__version__} scipy {scipy.__version__}".encode())
    package = Path(__file__).parents[1]
    for path in sorted(package.rglob("*.py")):
        h.update(str(path.relative_to(package)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_key(payload: dict[str, Any]) -> str:
    """The file name (without suffix) of a point described by ``payload`` (JSON-able)."""
    from foilopt.version import __version__

    blob = json.dumps({"v": __version__, "code": code_fingerprint(), **payload}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


class PointCache:
    """Finished points in one folder: a table row and, optionally, named arrays each.

    Parameters
    ----------
    folder : Path or None
        Where the points live; None disables the cache (every lookup misses, nothing is written).
    """

    def __init__(self, folder: str | Path | None) -> None:
        self.folder = Path(folder) if folder else None

    def _path(self, key: str) -> Path | None:
        return self.folder / f"{key}.npz" if self.folder else None

    def has(self, key: str) -> bool:
        """Whether a point is cached (without reading it)."""
        path = self._path(key)
        return path is not None and path.exists()

    def load(self, key: str) -> tuple[dict[str, Any], dict[str, Any]] | None:
        """The row and the arrays of a cached point, or None."""
        path = self._path(key)
        if path is None or not path.exists():
            return None
        with np.load(path) as data:
            row = json.loads(str(data["row"]))
            arrays = {
                k: (json.loads(str(data[k])) if data[k].dtype.kind == "U" else data[k]) for k in data if k != "row"
            }
        row = {k: (np.nan if v is None or v == "nan" else v) for k, v in row.items()}
        return row, arrays

    def save(self, key: str, row: dict[str, Any], arrays: dict[str, Any] | None = None) -> None:
        """Store a point (atomically: a killed run leaves the old file or none)."""
        path = self._path(key)
        if path is None:
            return
        payload: dict[str, np.ndarray] = {"row": np.array(json.dumps(jsonable(row)))}
        for name, value in (arrays or {}).items():
            payload[name] = np.asarray(value) if isinstance(value, np.ndarray) else np.array(json.dumps(value))

        def write(tmp: Path) -> None:
            buf = io.BytesIO()
            np.savez(buf, **payload)
            tmp.write_bytes(buf.getvalue())

        atomic_write(path, write)


def cache_size(folder: str | Path) -> tuple[int, int]:
    """Number of cached points and their total size in bytes under ``folder`` (recursively)."""
    files = [p for p in Path(folder).rglob("*.npz") if p.is_file()]
    return len(files), sum(p.stat().st_size for p in files)


def clear_cache(folder: str | Path) -> int:
    """Delete every cached point under ``folder`` (the lock files of running studies stay);
    returns the number of points deleted."""
    files = [p for p in Path(folder).rglob("*.npz") if p.is_file()]
    for p in files:
        p.unlink(missing_ok=True)
    return len(files)
