"""What a batch solves: the C3D files under its inputs, grouped into jobs (one take, or the takes
of one subject), and where each job's result goes."""

import os
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import CoreError

SUFFIX = ".c3d"


class BatchError(CoreError):
    """A batch's inputs or options cannot be used (nothing was solved or written)."""


@dataclass(frozen=True)
class Job:
    """One solve of a batch.

    Attributes
    ----------
    name : str
        The result's path under the output folder, without suffix, '/'-separated.
    files : tuple of str
        Each take as the summary names it (the input joined with its path inside).
    paths : tuple of str
        The same takes, absolute.
    subject : str
        What the report groups bone lengths by: the takes' folder inside their input ('.' at the
        top of a folder input, the file's folder for a file input).
    """

    name: str
    files: tuple
    paths: tuple
    subject: str


@dataclass(frozen=True)
class _Take:
    file: str
    path: str
    inside: str          # '/'-separated path inside its input, suffix kept
    root: str            # the input that found it


def collect(inputs):
    """The C3D files of the inputs, in the inputs' order and sorted within a folder.

    Parameters
    ----------
    inputs : list of str
        Files (taken whatever their suffix) or folders (searched recursively for ``.c3d`` in any
        case, hidden folders skipped).

    Returns
    -------
    list of _Take

    Raises
    ------
    BatchError
        An input that does not exist, or no C3D file in any input.
    """
    takes, seen = [], set()
    for given in inputs:
        root = Path(given)
        if root.is_dir():
            found = [(Path(d) / f).relative_to(root) for d, dirs, files in os.walk(root)
                     for f in files if f.lower().endswith(SUFFIX) and not _hidden(d, root)]
        elif root.is_file():
            found = [Path(root.name)]
            root = root.parent
        else:
            raise BatchError(f"batch: {given}: no such file or folder")
        for inside in sorted(found, key=lambda p: p.as_posix()):
            path = os.path.abspath(root / inside)
            if path not in seen:
                seen.add(path)
                takes.append(_Take(str(root / inside), path, inside.as_posix(), str(root)))
    if not takes:
        raise BatchError(f"batch: no {SUFFIX} file in {', '.join(inputs)}")
    return takes


def _hidden(folder, root):
    return any(part.startswith(".") for part in Path(folder).relative_to(root).parts)


def jobs(takes, group=None):
    """The solves of a batch: a take each, or a subject's takes pooled.

    Parameters
    ----------
    takes : list of _Take
        From :func:`collect`.
    group : str or None
        None: each take alone, its result at its path inside its input. 'folder': the takes of
        one folder pool, the result named for the folder. Otherwise a regular expression searched
        in each file's name: its first group (or whole match) names the subject, whose takes pool
        across folders, the result at the top of the output folder; a take it does not match
        is solved alone.

    Returns
    -------
    list of Job

    Raises
    ------
    BatchError
        An invalid regular expression, a subject named with a '/', or two jobs writing one result.
    """
    pattern = _pattern(group) if group not in (None, "folder") else None
    keyed = {}
    for take in takes:
        key = _key(take, group, pattern)
        scope = take.root if pattern is None or key == _stem(take) else ""    # a pattern's subjects span inputs
        keyed.setdefault((scope, key), []).append(take)
    out, names = [], {}
    for (_, key), members in keyed.items():
        name = key.lower()
        if name in names:
            raise BatchError(f"batch: {names[name]} and {members[0].file} would both write {key}.json; give the "
                             f"folder above them as the input, or solve them in two batches")
        names[name] = members[0].file
        folder = os.path.dirname(members[0].inside)
        out.append(Job(key, tuple(t.file for t in members), tuple(t.path for t in members), folder or "."))
    return out


def _pattern(text):
    try:
        return re.compile(text)
    except re.error as exc:
        raise BatchError(f"batch: --group {text!r} is neither 'folder' nor a regular expression: {exc}") from None


def _stem(take):
    return take.inside[: -len(Path(take.inside).suffix) or None]


def _key(take, group, pattern):
    stem = _stem(take)
    if group is None:
        return stem
    if group == "folder":
        folder = os.path.dirname(take.inside)
        return f"{folder}/{Path(folder).name}" if folder else Path(take.root).resolve().name
    match = pattern.search(Path(take.inside).name)
    if match is None:
        return stem
    subject = match.group(1) if pattern.groups else match.group(0)
    if not subject or "/" in subject or subject in (".", ".."):
        raise BatchError(f"batch: --group {pattern.pattern!r} names the subject of {take.file} {subject!r}, "
                         "which cannot name a result file")
    return subject
