"""Exceptions raised by ``core``: every one is a :class:`CoreError`, itself a ``ValueError``."""


class CoreError(ValueError):
    """Base class of every error ``core`` raises for bad input or unsolvable data."""


class FormatError(CoreError):
    """A file does not follow its format.

    The message names the file, the place (byte offset or line) and what was expected.
    """

    def __init__(self, path, place, expected):
        self.path = str(path)
        self.place = place
        self.expected = expected
        super().__init__(f"{self.path}: {place}: {expected}")


class NoPerson(CoreError):
    """A capture in which the motion finds no articulated person (:mod:`core.maths.discovery`)."""


class FitError(CoreError):
    """Samples cannot determine the requested fit (too few, stationary, collinear, non-finite)."""

