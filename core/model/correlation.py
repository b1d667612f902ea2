"""A correlation: which capture label is which marker-set label."""

from dataclasses import dataclass


@dataclass(frozen=True, eq=False)
class Correlation:
    """count: the capture's marker count (line 1); markerset: the marker-set file named on
    line 2; pairs: (capture label, marker-set label or None, description) in file order."""

    count: int
    markerset: str
    pairs: tuple
    path: str = ""

    def mapping(self):
        return {left: right for left, right, _ in self.pairs if right is not None}
