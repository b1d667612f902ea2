"""Marker association ("correlation") files: capture label -> marker-set label (docs/FORMATS.md).

    41 WANDS
    MARKERSET cmu41.txt
    Jim:RTHI = RTHI Right thigh
    Jim:Root = unknown
    "RKNE#25" = unknown              # labels with spaces, '=', '#', '/' or quotes are quoted
"""

from pathlib import Path

from ..errors import CoreError, FormatError
from ..files import ASSETS, read_text
from ..model import fragments
from ..model.correlation import Correlation as Correlation  # read and written here, re-exported
from .atomic import write_text

UNKNOWN = "unknown"


_SPECIAL = set(' \t"=#/\\')


def quote(label):
    r"""A label as a correlation file writes it: as it is, or in double quotes (with ``\"`` and
    ``\\`` escaped) when it holds a space, ``=``, ``#``, ``/``, a quote or a backslash, or is empty.

    Parameters
    ----------
    label : str

    Returns
    -------
    str

    Examples
    --------
    >>> quote("Jim:RKNE"), quote("RKNE#25"), quote('r "asis"')
    ('Jim:RKNE', '"RKNE#25"', '"r \\"asis\\""')
    """
    if label and not (set(label) & _SPECIAL):
        return label
    return '"' + label.replace("\\", "\\\\").replace('"', '\\"') + '"'


def words(line):
    """Tokens of a correlation or bone map line: quoted labels unquoted, ``=`` on its own; a
    ``#`` or ``//`` outside quotes ends the line.

    Parameters
    ----------
    line : str

    Returns
    -------
    list of (str, int)
        Each token and the index just past it in the line.

    Raises
    ------
    ValueError
        For an unclosed quote.
    """
    tokens, i, n = [], 0, len(line)
    while i < n:
        ch = line[i]
        if ch in " \t":
            i += 1
        elif ch == "#" or line.startswith("//", i):
            break
        elif ch == "=":
            tokens.append(("=", i + 1))
            i += 1
        elif ch == '"':
            j, text = i + 1, []
            while j < n and line[j] != '"':
                if line[j] == "\\" and j + 1 < n:
                    j += 1
                text.append(line[j])
                j += 1
            if j >= n:
                raise ValueError("an unclosed quote")
            tokens.append(("".join(text), j + 1))
            i = j + 1
        else:
            j = i
            while j < n and line[j] not in ' \t="' and line[j] != "#" and not line.startswith("//", j):
                j += 1
            tokens.append((line[i:j], j))
            i = j
    return tokens


def strip_comment(line):
    """The line up to a ``#`` or ``//`` outside quotes.

    Parameters
    ----------
    line : str

    Returns
    -------
    str
    """
    inside, i = False, 0
    while i < len(line):
        ch = line[i]
        if ch == "\\" and inside:
            i += 2
            continue
        if ch == '"':
            inside = not inside
        elif not inside and (ch == "#" or line.startswith("//", i)):
            return line[:i]
        i += 1
    return line


def read(path):
    """Read a correlation file; labels may be quoted (:func:`quote`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Correlation

    Raises
    ------
    FormatError
        Naming the file and line: a missing header, a line that is not
        ``capture_label = markerset_label [description]``, a label given twice.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    body = [(n, strip_comment(line).strip()) for n, line in enumerate(lines, start=1)]
    body = [(n, line) for n, line in body if line]
    if len(body) < 2:
        raise FormatError(path, "line 1", "'N WANDS' and 'MARKERSET file' on the first two lines")
    (n1, first), (n2, second) = body[0], body[1]
    parts = first.split()
    if len(parts) != 2 or parts[1].upper() != "WANDS" or not parts[0].isdigit():
        raise FormatError(path, f"line {n1}", f"'N WANDS' (the capture's marker count), got {first!r}")
    parts = second.split(maxsplit=1)
    if len(parts) != 2 or parts[0].upper() != "MARKERSET":
        raise FormatError(path, f"line {n2}", f"'MARKERSET file', got {second!r}")
    pairs, seen = [], {}
    expected = "'capture_label = markerset_label [description]'"
    for n, line in body[2:]:
        try:
            tokens = words(line)
        except ValueError as exc:
            raise FormatError(path, f"line {n}", f"{expected}, got {line!r} ({exc})") from None
        if len(tokens) < 3 or tokens[1][0] != "=" or tokens[0][0] == "=" or tokens[2][0] == "=":
            raise FormatError(path, f"line {n}", f"{expected}, got {line!r}")
        left, right = tokens[0][0], tokens[2][0]
        if left in seen:
            raise FormatError(path, f"line {n}", f"each capture label once; {left!r} is on line {seen[left]}")
        seen[left] = n
        description = line[tokens[2][1]:].strip()
        pairs.append((left, None if right.lower() == UNKNOWN else right, description))
    return Correlation(int(first.split()[0]), parts[1].strip(), tuple(pairs), str(path))


def dumps(corr):
    """Correlation file text (what :func:`write` writes; labels quoted as :func:`quote` does).

    Parameters
    ----------
    corr : Correlation

    Returns
    -------
    str
    """
    out = [f"{corr.count} WANDS", f"MARKERSET {corr.markerset}"]
    for left, right, desc in corr.pairs:
        out.append(f"{quote(left)} = {quote(right) if right else UNKNOWN} {desc}".rstrip())
    return "\n".join(out) + "\n"


def write(path, corr):
    """Write a correlation file atomically.

    Parameters
    ----------
    path : str or Path
    corr : Correlation

    Raises
    ------
    WriteError
        When the file cannot be written (an old file of that name is kept).
    """
    write_text(path, dumps(corr))


def template(labels, markerset, markerset_file=None, kinds=None, descriptions=None):
    """"Save Temp Correlation": each capture label matched to the marker set as the solver
    matches it (:func:`core.formats.markerset.match`: subject prefix, case and separators ignored);
    unmatched labels and points that are not markers are 'unknown'.

    Parameters
    ----------
    labels : sequence of str
        The capture's point labels.
    markerset : MarkerSet
    markerset_file : str
        The name written on line 2.
    kinds : sequence of str or None
        The points' kinds (:func:`core.model.points.kinds`).
    descriptions : sequence of str or None
        The points' POINT:DESCRIPTIONS, as :func:`core.formats.markerset.match` uses them.

    Returns
    -------
    Correlation
    """
    from .markerset import match
    mapping = match(labels, markerset, kinds, descriptions).mapping
    pairs = []
    for i, label in enumerate(labels):
        m = mapping.get(i)
        pairs.append((label, m.label if m else None, m.description if m else ""))
    name = markerset_file or (Path(markerset.path).name if markerset.path else f"{markerset.name}.txt")
    return Correlation(len(labels), name, tuple(pairs))


def found(labels, columns, markerset_file, reasons=None):
    """A correlation of what the motion found (:class:`core.maths.discovery.Discovery`): each
    capture label the marker-set label it was given, with its segment; the rest 'unknown' with
    why.

    Parameters
    ----------
    labels : sequence of str
        The capture's point labels.
    columns : dict
        {capture point index: Marker}.
    markerset_file : str
        The marker-set file written beside it (line 2).
    reasons : dict or None
        {capture label: why it was left out}.

    Returns
    -------
    Correlation
    """
    reasons = reasons or {}
    pairs = []
    for i, label in enumerate(labels):
        m = columns.get(i)
        pairs.append((label, m.label, f"on {m.segment}") if m else (label, None, reasons.get(label, "")))
    return Correlation(len(labels), markerset_file, tuple(pairs))


def write_found(path, labels, columns, markerset, reasons=None):
    """Write what the motion found: the marker set as ``<stem>.markerset.txt`` beside ``path``,
    then the correlation naming it (:func:`found`).

    Parameters
    ----------
    path : str or Path
        The correlation file.
    labels : sequence of str
        The capture's point labels.
    columns : dict
        {capture point index: Marker}.
    markerset : MarkerSet
        The found marker set.
    reasons : dict or None
        {capture label: why it was left out}.

    Returns
    -------
    (Correlation, Path)
        The correlation and the marker-set file written.

    Raises
    ------
    WriteError
        When a file cannot be written (old files of those names are kept).
    """
    from .markerset import write as write_markerset
    path = Path(path)
    ms_path = path.with_name(f"{path.stem}.markerset.txt")
    corr = found(labels, columns, ms_path.name, reasons)
    write_markerset(ms_path, markerset)
    write(path, corr)
    return corr, ms_path


def pieces_apart(corr):
    """Labels ``LABEL#n`` a correlation maps to another marker than it maps ``LABEL`` to: pieces the
    user says are a marker of their own (:func:`core.model.fragments.join` keeps them apart).

    Parameters
    ----------
    corr : Correlation

    Returns
    -------
    set of str
    """
    right_of = {left: right for left, right, _ in corr.pairs if right is not None}
    return {left for left, right in right_of.items()
            if fragments.piece_of(left) in right_of and right_of[fragments.piece_of(left)] != right}


def resolve(corr, labels, markerset):
    """Which capture marker a correlation makes each marker-set marker.

    Capture labels the file names but the capture lacks, or marker-set labels it does not know,
    are warnings. A label ``LABEL#n`` the capture lacks where it has ``LABEL`` names a piece of
    that marker joined under its first label (:func:`core.model.fragments.join`).

    Parameters
    ----------
    corr : Correlation
    labels : sequence of str
        The capture's labels.
    markerset : MarkerSet

    Returns
    -------
    (dict, list of str)
        {capture marker index: Marker} and warnings.

    Raises
    ------
    CoreError
        When two capture labels name one marker-set label.
    """
    known = markerset.by_name()
    index = {label: i for i, label in enumerate(labels)}
    out, warnings, used = {}, [], {}
    for left, right, _ in corr.pairs:
        if right is None:
            continue
        piece = fragments.piece_of(left)
        if left not in index and piece and piece in index:
            left = piece
        elif left not in index:
            warnings.append(f"correlation names {left!r}, which the capture lacks")
            continue
        if right not in known:
            warnings.append(f"correlation maps {left!r} to {right!r}, which marker set "
                            f"{markerset.name!r} does not know; left out")
            continue
        marker = known[right]
        if used.get(marker.label) == left:
            continue
        if index[left] in out:
            raise CoreError(f"{corr.path or 'correlation'}: {left!r} maps to {out[index[left]].label!r} and to "
                            f"{marker.label!r}; a capture marker takes one marker-set label")
        if marker.label in used:
            raise CoreError(f"{corr.path or 'correlation'}: {left!r} and {used[marker.label]!r} both map to "
                            f"{marker.label!r}; each marker-set label takes one capture marker")
        used[marker.label] = left
        out[index[left]] = marker
    if corr.count != len(labels):
        warnings.append(f"correlation is for {corr.count} markers; the capture has {len(labels)}")
    return out, warnings


def markerset_folder(directory=""):
    """The folder marker sets are looked up in.

    Parameters
    ----------
    directory : str or Path
        '' for the bundled sets.

    Returns
    -------
    Path
    """
    return Path(directory) if directory else ASSETS


def markerset_path(corr, directory="", allow_outside=False):
    """The marker-set file a correlation names.

    Parameters
    ----------
    corr : Correlation
    directory : str or Path
        Looked up in :func:`markerset_folder` of it.
    allow_outside : bool
        The name may lead outside that folder.

    Returns
    -------
    Path

    Raises
    ------
    CoreError
        When the name points outside that folder.
    """
    folder = markerset_folder(directory).resolve()
    target = (folder / corr.markerset).resolve()
    if not allow_outside and folder not in target.parents:
        raise CoreError(f"{corr.path or 'correlation'}: MARKERSET {corr.markerset!r} points outside "
                        f"the marker-set directory {folder}")
    return target
