"""Reading input files: an unreadable file is a CoreError naming it and why."""

from pathlib import Path

from .errors import CoreError

ASSETS = Path(__file__).resolve().parents[1] / "assets"
"""The bundled figure, meshes and marker sets (the one assets path every layer uses)."""


def read_bytes(path):
    """The bytes of a file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bytes

    Raises
    ------
    CoreError
        Naming the file and why it cannot be read.
    """
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise CoreError(f"{path}: cannot read: {exc.strerror or exc}") from None


def read_text(path):
    """The text of a file (UTF-8, undecodable bytes replaced).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str

    Raises
    ------
    CoreError
        Naming the file and why it cannot be read.
    """
    return read_bytes(path).decode("utf-8", errors="replace")
