"""Writing result files: atomically, readable by others, and one run per folder at a time.

Every file is written to a temporary name in its folder and renamed (POSIX rename is atomic),
so readers see the old file or the whole new one and a killed run leaves no partial file. A
study's files are one set (:class:`ResultFiles`): all are written first, then renamed into place
together, an interrupt waiting until the last rename, so a folder never holds one run's summary
beside another's figures.
Files get the permissions the user's umask gives any new file (``mkstemp`` alone would leave
them owner-only). A run takes a lock on its output folder, so two runs cannot interleave their
files there.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pandas as pd

from foilopt import interrupt

#: Suffix of in-progress files: only a process killed outright (SIGKILL) can leave one behind.
TMP_SUFFIX = ".tmp"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


def remove_stale_temporaries(folder: Path) -> None:
    """Delete in-progress files left in ``folder`` by a killed run (never a running process's)."""
    for p in Path(folder).glob(f".*{TMP_SUFFIX}"):
        parts = p.name.split(".")
        pid = int(parts[-3]) if len(parts) >= 4 and parts[-3].isdigit() else None
        if pid is None or not _alive(pid):
            p.unlink(missing_ok=True)


def _staged(path: Path, write: Callable[[Path], None]) -> Path:
    """``write(tmp)`` on a new temporary file beside ``path``, with the umask's permissions; the
    temporary file (removed again where ``write`` fails). Its name carries the writer's process
    id, so a stale-file sweep can tell a killed run's leftovers from a running job's file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=TMP_SUFFIX)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Write ``path`` by calling ``write(tmp)`` on a temporary file in the same folder, then renaming."""
    path = Path(path)
    tmp = _staged(path, write)
    try:
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _linked_copy(path: Path) -> Path | None:
    """A second name for ``path``'s file (a hard link beside it, a temporary name), so that a set
    whose renames fail midway can be put back; None where the folder takes no hard links."""
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.old.{os.getpid()}.", suffix=TMP_SUFFIX)
    os.close(fd)
    os.unlink(name)
    try:
        os.link(path, name)
    except OSError:
        return None
    return Path(name)


def _put_back(done: list[Path], earlier: dict[Path, Path | None]) -> bool:
    """Undo the renames ``done`` (each file's earlier version back, or a new file removed); whether
    every one was undone."""
    whole = True
    for path in done:
        backup = earlier.get(path)
        try:
            if path in earlier and backup is None:
                whole = False  # it had an earlier version, but no second name to bring it back from
            elif backup is None:
                path.unlink(missing_ok=True)
            else:
                os.replace(backup, path)
        except OSError:
            whole = False
    return whole


class ResultsNotWritten(RuntimeError):
    """A result file could not be written (a one-line message, saying whether the earlier set stands)."""


class ResultFiles:
    """One study's files in one folder, replaced together.

    Each file is added with what it holds (:meth:`csv`, :meth:`json`, :meth:`figure`) and
    rendered by :meth:`commit` to a temporary file; only when all are written are they renamed
    into place, with an interrupt held back until the last rename. The study's files this run
    does not write (``owned``, not added) are removed then, so none of an earlier run's remains
    beside this one's (a panel correction's files from a run that had one, say).

    Parameters
    ----------
    folder : Path
        The results folder.
    owned : tuple of str
        Every file name the study may write there.
    """

    def __init__(self, folder: Path, owned: tuple[str, ...]) -> None:
        self.folder = Path(folder)
        self.owned = owned
        self._writers: dict[str, Callable[[Path], None]] = {}

    def _add(self, name: str, write: Callable[[Path], None]) -> None:
        if name not in self.owned:
            raise ValueError(f"{name} is not one of this study's files {self.owned}")
        self._writers[name] = write

    def csv(self, name: str, frame: pd.DataFrame, exact: str | tuple[str, ...] = ()) -> None:
        """A table, as :func:`write_csv` writes it."""
        self._add(name, _csv_writer(frame, exact))

    def json(self, name: str, data: dict[str, Any]) -> None:
        """A JSON document, as :func:`write_json` writes it."""
        self._add(name, _json_writer(data))

    def figure(self, name: str, fig: Any) -> None:
        """A matplotlib figure, as :func:`write_figure` writes it."""
        self._add(name, _figure_writer(fig))

    def commit(self) -> list[str]:
        """Write every file added, then rename them all into place and remove the study's others.

        Returns
        -------
        list of str
            The names of an earlier run's files this one removed (the study's files it did not write).

        Raises
        ------
        ResultsNotWritten
            Where a file cannot be written (nothing is replaced then, and no temporary file stays).
        """
        staged: dict[Path, Path] = {}
        try:
            for name, write in self._writers.items():
                path = self.folder / name
                if path.is_dir():
                    raise IsADirectoryError(21, "a folder of that name is in the way", str(path))
                staged[path] = _staged(path, write)
        except BaseException as exc:  # an interrupt too: no temporary file stays
            for tmp in staged.values():
                tmp.unlink(missing_ok=True)
            if not isinstance(exc, OSError):
                raise
            where = exc.filename if isinstance(exc.filename, str) and not exc.filename.endswith(TMP_SUFFIX) else path
            raise ResultsNotWritten(
                f"{where}: cannot write it ({exc.strerror or exc}); no result file was replaced"
            ) from None
        with interrupt.deferred():
            earlier = {path: _linked_copy(path) for path in staged if path.is_file()}
            done: list[Path] = []
            try:
                for path, tmp in staged.items():
                    os.replace(tmp, path)
                    done.append(path)
            except OSError as exc:  # rare after the checks above (an immutable file, another user's)
                restored = _put_back(done, earlier)
                for tmp in (*staged.values(), *earlier.values()):
                    if tmp is not None:
                        tmp.unlink(missing_ok=True)
                kept = "no result file was replaced" if restored else "the earlier set could not be put back whole"
                raise ResultsNotWritten(f"{path}: cannot replace it ({exc.strerror or exc}); {kept}") from None
            for backup in earlier.values():
                if backup is not None:
                    backup.unlink(missing_ok=True)
            removed = []
            for name in self.owned:
                old = self.folder / name
                if name not in self._writers and (old.is_file() or old.is_symlink()):  # never a folder: not ours
                    old.unlink()
                    removed.append(name)
        return removed


def writable_folder(folder: Path) -> str | None:
    """Why ``folder`` cannot hold results (None when it can): it is a file, or it cannot be made
    or written. Nothing is left behind but the folder itself."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        return "it is a file, not a folder"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".foilopt-write-test."):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


class FolderInUse(RuntimeError):
    """Another foilopt run holds the lock on an output folder (one-line message)."""


@contextlib.contextmanager
def folder_lock(folder: Path, study: str) -> Iterator[None]:
    """Hold an exclusive lock on ``study``'s files in ``folder`` for the duration of a run
    (released on exit, also when the process dies: the system drops flock locks with their
    process). Different studies write different files and may share a folder."""
    folder = Path(folder)
    locks = folder / ".cache"  # beside the caches (never committed): a lock file must outlive its run
    locks.mkdir(parents=True, exist_ok=True)
    path = locks / f"{study}.lock"
    with open(path, "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            owner = fh.read().strip() or "unknown"
            raise FolderInUse(
                f"{folder}: another foilopt {study} run (pid {owner}) is writing here; wait for it or use another --out"
            ) from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        try:
            yield
        finally:
            fh.seek(0)
            fh.truncate()
            fcntl.flock(fh, fcntl.LOCK_UN)


def provenance(problem: Any, **extra: Any) -> dict[str, Any]:
    """What a result was made from: package and casadi versions and the validated problem
    (``Problem.from_dict(record["problem"])`` re-runs it)."""
    import casadi

    from foilopt.version import __version__

    return {"foilopt_version": __version__, "casadi_version": casadi.__version__, "problem": problem.to_dict(), **extra}


def write_csv(path: Path, frame: pd.DataFrame, exact: str | tuple[str, ...] = ()) -> None:
    """Atomically write a DataFrame as CSV (no index): floats to 12 significant digits, those of
    the ``exact`` columns to the last bit (the shortest text that reads back as the same float).

    A front's limits are ``exact``: a chain of warm-started points run again at limits changed
    by 1e-12 can land a few points on a neighbouring local optimum (1e-4 in CT on paper-st04) or
    another mesh (2e-4), so only the limits themselves retrace it. pandas reads such a column
    back to the bit from 3.1 on; older versions can be 1 ulp off unless given
    ``converters={col: float}``."""
    atomic_write(path, _csv_writer(frame, exact))


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Atomically write a JSON document (NaN and infinity as null: JSON has neither)."""
    atomic_write(path, _json_writer(data))


def write_figure(path: Path, fig: Any) -> None:
    """Atomically save a matplotlib figure as PNG."""
    atomic_write(path, _figure_writer(fig))


def _csv_writer(frame: pd.DataFrame, exact: str | tuple[str, ...]) -> Callable[[Path], None]:
    exact = (exact,) if isinstance(exact, str) else tuple(exact)
    frame = frame.copy() if exact else frame
    for col in exact:
        frame[col] = ["" if pd.isna(v) else repr(float(v)) for v in frame[col]]  # missing: an empty cell
    return lambda tmp: frame.to_csv(tmp, index=False, float_format="%.12g")


def _json_writer(data: dict[str, Any]) -> Callable[[Path], None]:
    text = json.dumps(jsonable(data), indent=2) + "\n"
    return lambda tmp: tmp.write_text(text, encoding="utf-8")


def _figure_writer(fig: Any) -> Callable[[Path], None]:
    return lambda tmp: fig.savefig(tmp, dpi=120, format="png")


def jsonable(obj: Any) -> Any:
    """``obj`` with NumPy scalars as Python numbers and NaN/inf as None (JSON null)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, str):  # numpy scalars
        return jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
