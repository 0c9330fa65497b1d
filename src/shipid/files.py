"""Safe file output: nothing half-written is ever left where a result is expected."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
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
    with atomic_outputs(path) as (temporary,):
        yield temporary


@contextmanager
def _staged(path: Path) -> Iterator[str]:
    """A temporary file beside ``path`` (same extension), removed if still there at the end."""
    if not path.parent.is_dir():
        raise InputError(f"output folder {str(path.parent)!r} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}"
        )
    except OSError as err:
        raise InputError(f"{path}: cannot be written ({err.strerror})") from None
    os.close(fd)
    try:
        yield tmp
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


def check_output_paths(outputs: dict[str, tuple[Path | None, tuple[str, ...]]]) -> None:
    """Refuse, before any work, output paths that could not be written.

    Parameters
    ----------
    outputs : dict
        CLI flag (e.g. ``"--out"``) -> (path or None when not given, allowed suffixes such as
        ``(".csv", ".parquet")``; empty: any).

    Raises
    ------
    InputError
        Naming the flag and the path: a suffix not allowed, a missing or unwritable folder, a
        path that is a folder, or two flags naming the same file.
    """
    seen: dict[Path, str] = {}
    for flag, (path, suffixes) in outputs.items():
        if path is None:
            continue
        if suffixes and path.suffix.lower() not in suffixes:
            raise InputError(f"{flag} {path}: use a {' or '.join(suffixes)} file name")
        folder = path.parent
        if not folder.is_dir():
            raise InputError(f"{flag} {path}: output folder {str(folder)!r} does not exist")
        try:
            tempfile.TemporaryFile(dir=folder).close()  # the only sure test, also for root
        except OSError as err:
            raise InputError(
                f"{flag} {path}: cannot write in folder {str(folder)!r} ({err.strerror})"
            ) from None
        if path.is_dir():
            raise InputError(f"{flag} {path}: is a folder, not a file name")
        if path.exists() and not os.access(path, os.W_OK):
            raise InputError(f"{flag} {path}: the existing file is not writable")
        key = path.resolve()
        if key in seen:
            raise InputError(
                f"{flag} {path}: the same file as {seen[key]}; give two different files"
            )
        seen[key] = flag


@contextmanager
def atomic_outputs(*paths: str | Path) -> Iterator[list[str]]:
    """:func:`atomic_output` for several files written together: all or none move into place.

    Yields one temporary path per entry of ``paths``, in order; every file is moved into place
    only after the whole block succeeded.
    """
    with ExitStack() as stack:
        temporaries = [stack.enter_context(_staged(Path(p))) for p in paths]
        yield [str(t) for t in temporaries]
        for temporary, path in zip(temporaries, paths, strict=True):
            os.chmod(temporary, 0o666 & ~_UMASK)
            os.replace(temporary, path)
