"""Safe file output: nothing half-written is ever left where a result is expected."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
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
def staged_directory(
    path: str | Path, force: bool, inputs: Iterable[str | Path] = ()
) -> Iterator[Path]:
    """Yield an empty staging folder beside ``path`` that replaces ``path`` only on success.

    ``path`` is checked first (:func:`check_output_folder`, with the ``inputs``); a failure
    leaves ``path`` as it was and removes the staging folder.
    """
    path = Path(path)
    check_output_folder(path, force, inputs)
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


def check_output_folder(path: str | Path, force: bool, inputs: Iterable[str | Path] = ()) -> None:
    """Refuse an output folder that exists (unless ``force``), is a file, or is or holds one
    of the ``inputs`` (files or folders the command reads), which replacing it would delete.
    Commands call it before any work; :func:`staged_directory` again before writing."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"output folder {str(path)!r} is a file, not a folder")
    _check_not_an_input("output folder", path, inputs, folder=True)
    if path.exists() and not force:
        raise InputError(f"output folder {str(path)!r} exists; use --force to overwrite it")


def _check_not_an_input(what: str, path: Path, inputs: Iterable[str | Path], folder: bool) -> None:
    """Refuse ``path`` when it is one of ``inputs`` or, for a ``folder``, holds one."""
    target = path.resolve()
    for given in inputs:
        if not Path(given).exists():  # e.g. a built-in ship's name
            continue
        source = Path(given).resolve()
        if source == target or (folder and target in source.parents):
            relation = "is" if source == target else "holds"
            raise InputError(
                f"{what} {str(path)!r} {relation} the input {str(given)!r}, which writing it "
                "would destroy; give another"
            )


def check_output_paths(
    outputs: dict[str, tuple[Path | None, tuple[str, ...]]], inputs: Iterable[str | Path] = ()
) -> None:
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
        path that is a folder, one of the ``inputs`` (files the command reads), or two flags
        naming the same file.
    """
    inputs = list(inputs)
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
        _check_not_an_input(flag, path, inputs, folder=False)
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
