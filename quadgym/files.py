"""Files written so that none is ever half-written, and directories that never collide.

Every file quadgym writes (run directories, results, plots, exports) goes through
:func:`atomic_write_bytes`; :func:`unique_dir` names a new output directory
(:func:`quadgym.config.check_writable` refuses an unwritable one before any work starts).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def unique_dir(base: str | os.PathLike, create: bool = True) -> Path:
    """``base``, else ``base-2``, ``base-3``, ... : the first that does not exist, created
    atomically (two processes started in the same second get different directories)."""
    base = Path(base)
    path, k = base, 1
    while True:
        try:
            if not create:
                if not path.exists():
                    return path
                raise FileExistsError
            path.mkdir(parents=True, exist_ok=False)
            return path
        except FileExistsError:
            k += 1
            path = base.with_name(f"{base.name}-{k}")


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` via a temp file + rename, so no half-written file remains."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (same-directory temp file, fsync, rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, file_mode())  # mkstemp makes 0600; give the usual file mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def file_mode() -> int:
    """The mode a newly created file gets (``0o666`` less the umask); temp files made by
    ``mkstemp`` (``0600``) get it before they are renamed into place."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask
