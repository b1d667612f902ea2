"""Marker association ("correlation") files: capture label -> marker-set label (FORMATS.md).

    41 WANDS
    MARKERSET cmu41.txt
    Jim:RTHI = RTHI Right thigh
    Jim:Root = unknown
"""

from dataclasses import dataclass
from pathlib import Path

from .atomic import write_text
from .errors import CoreError, FormatError
from .files import read_text

UNKNOWN = "unknown"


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


def strip_subject(label):
    """'Jim:RTHI' -> 'RTHI'."""
    return label.rpartition(":")[2] or label


def read(path):
    path = Path(path)
    lines = read_text(path).splitlines()
    body = [(n, line.split("//")[0].split("#")[0].strip()) for n, line in enumerate(lines, start=1)]
    body = [(n, line) for n, line in body if line]
    if len(body) < 2:
        raise FormatError(path, "line 1", "'N WANDS' and 'MARKERSET file' on the first two lines")
    (n1, first), (n2, second) = body[0], body[1]
    words = first.split()
    if len(words) != 2 or words[1].upper() != "WANDS" or not words[0].isdigit():
        raise FormatError(path, f"line {n1}", f"'N WANDS' (the capture's marker count), got {first!r}")
    words = second.split(maxsplit=1)
    if len(words) != 2 or words[0].upper() != "MARKERSET":
        raise FormatError(path, f"line {n2}", f"'MARKERSET file', got {second!r}")
    pairs, seen = [], {}
    for n, line in body[2:]:
        left, eq, rest = line.partition("=")
        left, rest = left.strip(), rest.split(maxsplit=1)
        if not eq or len(left.split()) != 1 or not rest:
            raise FormatError(path, f"line {n}", f"'capture_label = markerset_label [description]', got {line!r}")
        if left in seen:
            raise FormatError(path, f"line {n}", f"each capture label once; {left!r} is on line {seen[left]}")
        seen[left] = n
        right = rest[0]
        pairs.append((left, None if right.lower() == UNKNOWN else right, rest[1] if len(rest) > 1 else ""))
    return Correlation(int(first.split()[0]), words[1].strip(), tuple(pairs), str(path))


def dumps(corr):
    out = [f"{corr.count} WANDS", f"MARKERSET {corr.markerset}"]
    for left, right, desc in corr.pairs:
        out.append(f"{left} = {right or UNKNOWN} {desc}".rstrip())
    return "\n".join(out) + "\n"


def write(path, corr):
    write_text(path, dumps(corr))


def template(labels, markerset, markerset_file=None, kinds=None):
    """"Save Temp Correlation": each capture label matched to the marker set as the solver
    matches it (:func:`core.markerset.match`: subject prefix, case and separators ignored);
    unmatched labels and points that are not markers (``kinds``) are 'unknown'."""
    from .markerset import match
    mapping = match(labels, markerset, kinds).mapping
    pairs = []
    for i, label in enumerate(labels):
        m = mapping.get(i)
        pairs.append((label, m.label if m else None, m.description if m else ""))
    name = markerset_file or (Path(markerset.path).name if markerset.path else f"{markerset.name}.txt")
    return Correlation(len(labels), name, tuple(pairs))


def resolve(corr, labels, markerset):
    """{capture marker index: marker-set Marker} and warnings.

    Capture labels the file names but the capture lacks, or marker-set labels it does not know,
    are warnings; two capture labels on one marker-set label is an error.
    """
    known = markerset.by_label()
    index = {label: i for i, label in enumerate(labels)}
    out, warnings, used = {}, [], {}
    for left, right, _ in corr.pairs:
        if right is None:
            continue
        if left not in index:
            warnings.append(f"correlation names {left!r}, which the capture lacks")
            continue
        if right not in known:
            warnings.append(f"correlation maps {left!r} to {right!r}, which marker set "
                            f"{markerset.name!r} does not know; left out")
            continue
        if right in used:
            raise CoreError(f"{corr.path or 'correlation'}: {left!r} and {used[right]!r} both map to "
                            f"{right!r}; each marker-set label takes one capture marker")
        used[right] = left
        out[index[left]] = known[right]
    if corr.count != len(labels):
        warnings.append(f"correlation is for {corr.count} markers; the capture has {len(labels)}")
    return out, warnings


def markerset_path(corr, directory, allow_outside=False):
    """The marker-set file a correlation names, inside ``directory`` unless ``allow_outside``."""
    folder = Path(directory).resolve()
    target = (folder / corr.markerset).resolve()
    if not allow_outside and folder not in target.parents:
        raise CoreError(f"{corr.path or 'correlation'}: MARKERSET {corr.markerset!r} points outside "
                        f"the marker-set directory {folder}")
    return target
