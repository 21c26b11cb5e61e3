"""Writing outputs: atomic files, strict JSON. The one place the package writes files from.

Every output of a run, plan, sweep, campaign or experiment is written through this module:

- :func:`atomic_write_bytes` / :func:`atomic_write_text`: the data goes to a temporary file in
  the target's folder and is moved into place with :func:`os.replace` (atomic on POSIX and
  Windows), so a reader never sees a half-written file and an interrupted write leaves the
  old file (or none);
- :func:`atomic_write_files`: several files of one result, all staged first and then moved
  into place, so that a failure while producing any of them (a figure, say) leaves none of
  them half-written and the files already there untouched;
- :func:`to_json`: strict JSON (NaN and infinities become ``null``, NumPy scalars and arrays
  become numbers and lists).

New files get the mode ``open(path, "w")`` would give them (``0o666`` less the umask), not the
``0o600`` of :func:`tempfile.mkstemp`.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import IO, Any

import numpy as np

FileWriter = Callable[[IO[bytes]], None]  # writes one file's content into an open binary file


def _new_file_mode() -> int:
    """``0o666`` less the process umask: the mode ``open(path, "w")`` gives a new file."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _staged(folder: Path, name: str) -> tuple[int, Path]:
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
    os.chmod(tmp, _new_file_mode())
    return fd, Path(tmp)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (parent folders are created); returns the path."""
    return atomic_write_files(Path(path).parent, [(Path(path).name, lambda fh: fh.write(data))])[0]


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; returns the path."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_files(folder: str | Path, writers: Iterable[tuple[str, FileWriter]], *,
                       fsync: bool = False, stale: Iterable[str] = ()) -> list[Path]:
    """Write every ``(name, writer)`` to a staged file in ``folder``, then move them all into place.

    If a writer raises, nothing is moved: the staged files are removed and the files already in
    ``folder`` are left as they were. ``fsync`` flushes each file to disk before the moves.
    ``stale``: names removed from ``folder`` once everything is staged, before the moves (an
    earlier result's completion marker, files this result does not have). Returns the final
    paths, in the order given (the last is moved last: make it the completion marker).
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    staged: list[tuple[str, Path]] = []
    try:
        for name, writer in writers:
            fd, tmp = _staged(out, name)
            staged.append((name, tmp))
            with os.fdopen(fd, "wb") as fh:
                writer(fh)
                if fsync:
                    fh.flush()
                    os.fsync(fh.fileno())
        for name in stale:
            (out / name).unlink(missing_ok=True)
        written = []
        for name, tmp in staged:
            os.replace(tmp, out / name)
            written.append(out / name)
        return written
    finally:
        for _, tmp in staged:
            tmp.unlink(missing_ok=True)  # only those not moved into place


_HELD_LOCKS: dict[Path, int] = {}  # folder -> open descriptor holding its lock, released at exit


class FolderLockedError(OSError):
    """Another process holds the output folder's lock."""


def lock_folder(folder: str | Path) -> Path:
    """Take the exclusive lock of an output folder for the rest of this process (created if
    missing); a second process asking for it gets :class:`FolderLockedError` at once, so two
    runs never write into one folder. POSIX ``flock`` on the folder itself (no lock file;
    advisory: ecoacc's writers honour it; on other systems no lock is taken).
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    key = out.resolve()
    if key in _HELD_LOCKS:
        return out
    try:
        import fcntl
    except ImportError:  # not POSIX
        return out
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise FolderLockedError(f"{out} is locked by another ecoacc process") from None
    _HELD_LOCKS[key] = fd
    return out


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.floating | np.integer | np.bool_):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _finite_or_none(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite_or_none(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite_or_none(v) for v in x]
    return x


def to_json(data: Any) -> str:
    """Indented strict JSON of ``data`` (NaN/inf turned into ``null``)."""
    plain = json.loads(json.dumps(data, default=_json_default))
    return json.dumps(_finite_or_none(plain), indent=2, allow_nan=False)


def json_number(x: Any) -> float | None:
    """``x`` as a float, or ``None`` where JSON has no number for it (inf, NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None
