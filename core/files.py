"""Reading input files: an unreadable file is a CoreError naming it and why."""

from pathlib import Path

from .errors import CoreError

ASSETS = Path(__file__).resolve().parents[1] / "assets"
"""The bundled figure, meshes and marker sets (the one assets path every layer uses)."""


def read_bytes(path):
    """The bytes of ``path``; an unreadable file is a CoreError naming it and why."""
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise CoreError(f"{path}: cannot read: {exc.strerror or exc}") from None


def read_text(path):
    """The text of ``path`` (UTF-8, undecodable bytes replaced), or a CoreError naming it."""
    return read_bytes(path).decode("utf-8", errors="replace")
