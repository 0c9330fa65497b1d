"""Safe file output: nothing half-written is ever left where a result is expected."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from shipid.errors import InputError


def _process_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _process_umask()  # read once at import: temporary files are created private (0600)


@contextmanager
def atomic_output(path: str | Path) -> Iterator[str]:
    """Yield a temporary path beside ``path``; move it into place only if the block succeeds.

    The temporary name keeps the extension of ``path`` so that writers choosing their format
    by extension (matplotlib) still work.  A failed write leaves no file behind.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise InputError(f"output folder {str(path.parent)!r} does not exist")
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}"
    )
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


@contextmanager
def staged_directory(path: str | Path, force: bool) -> Iterator[Path]:
    """Yield an empty staging folder beside ``path`` that replaces ``path`` only on success.

    An existing ``path`` is replaced only when ``force`` is true (checked before any work);
    a failure leaves ``path`` as it was and removes the staging folder.
    """
    path = Path(path)
    if path.exists() and not force:
        raise InputError(f"output folder {str(path)!r} exists; use --force to overwrite it")
    if path.exists() and not path.is_dir():
        raise InputError(f"output folder {str(path)!r} is a file, not a folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        yield stage
        os.chmod(stage, 0o777 & ~_UMASK)
        if path.exists():
            shutil.rmtree(path)
        os.replace(stage, path)
    finally:
        if stage.exists():
            shutil.rmtree(stage)
