"""Atomic file output, the one writer every layer uses: write beside the target, then rename
into place. A failure leaves an existing file untouched and no temporary file behind; an
operating-system error is a :class:`WriteError` naming the path."""

import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import CoreError


class WriteError(CoreError):
    """A file could not be written (missing permission, a directory in the way, a full disk)."""


def _write_error(path, exc):
    return WriteError(f"{path}: cannot write: {exc.strerror or exc}")


def prepare(path):
    """Make a file's folder where missing, and check the file can be made there.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    None

    Raises
    ------
    WriteError
        When a parent is a file, ``path`` is a folder, or the folder cannot be made.
    """
    existing = next((p for p in path.parents if p.exists()), None)
    if existing is not None and not existing.is_dir():
        raise WriteError(f"{path}: cannot write: {existing} is not a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _write_error(path, exc) from None
    if path.is_dir():
        raise WriteError(f"{path}: cannot write: it is a directory")


def _mode_for(path):
    """The existing file's permissions, else what a plain ``open`` would give under the umask."""
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def atomic_open(path, mode="wb", encoding=None):
    """Open a temporary file beside ``path`` that replaces it when the block succeeds; on any
    exception the temporary file is removed and an existing ``path`` is left untouched.

    Parameters
    ----------
    path : str or Path
    mode : {'w', 'wb'}
    encoding : str or None

    Returns
    -------
    context manager
        Yields the open temporary file.

    Raises
    ------
    WriteError
        When the file cannot be made or put in place.
    """
    path = Path(path)
    prepare(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    except OSError as exc:
        raise _write_error(path, exc) from None
    try:
        os.chmod(tmp, _mode_for(path))
        with os.fdopen(fd, mode, encoding=encoding, newline="" if "b" not in mode else None) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise _write_error(path, exc) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_path(path):
    """A temporary path beside ``path`` (same suffix) for writers that take a path (Blender's
    exporters, renders); when the block succeeds the file written there replaces ``path``.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    context manager
        Yields the temporary Path.

    Raises
    ------
    WriteError
        When the writer wrote nothing or the file cannot be put in place.
    """
    path = Path(path).resolve()
    prepare(path)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        yield tmp
        if not tmp.is_file():
            raise WriteError(f"{path}: the writer wrote nothing")
        try:
            os.chmod(tmp, _mode_for(path))
            os.replace(tmp, path)
        except OSError as exc:
            raise _write_error(path, exc) from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_bytes(path, data):
    """Write bytes to a file atomically.

    Parameters
    ----------
    path : str or Path
    data : bytes

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def write_text(path, text):
    """Write text (UTF-8, newlines as given) to a file atomically.

    Parameters
    ----------
    path : str or Path
    text : str

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
