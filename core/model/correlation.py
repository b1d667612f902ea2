"""A correlation: which capture label is which marker-set label."""

from dataclasses import dataclass


@dataclass(frozen=True, eq=False)
class Correlation:
    """Which capture label is which marker-set label.

    Attributes
    ----------
    count : int
        The capture's marker count (line 1 of the file).
    markerset : str
        The marker-set file named on line 2.
    pairs : tuple of (str, str or None, str)
        (capture label, marker-set label or None for unknown, description) in file order.
    path : str
        The file it came from.
    """

    count: int
    markerset: str
    pairs: tuple
    path: str = ""

    def mapping(self):
        return {left: right for left, right, _ in self.pairs if right is not None}
