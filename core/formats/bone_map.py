"""Bone map files: which bone of an armature carries each figure segment (docs/FORMATS.md).

    ROTATION_POINTS BONE MAP
    ARMATURE "Mixamo Rig"
    Hips = mixamorig:Hips
    LeftHand = -                    # left at its rest pose
    "Bip01 L Thigh" names with spaces, '=', '#', '/' or quotes are quoted
"""

from pathlib import Path

from ..errors import FormatError
from ..files import read_text
from ..model.rig import BoneMap
from .atomic import write_text
from .correlation import quote, strip_comment, words

HEADER = "ROTATION_POINTS BONE MAP"
NONE = "-"


def write(path, bone_map):
    """Write a bone map, one segment per line, atomically.

    Parameters
    ----------
    path : str or Path
    bone_map : BoneMap

    Raises
    ------
    WriteError
        When the file cannot be written (an old file is kept).
    """
    lines = [HEADER, f"ARMATURE {quote(bone_map.armature)}"]
    for segment, bone in bone_map.bones.items():
        how = bone_map.found.get(segment)
        note = f"    # by {how}" if how in ("name", "structure") else ""
        lines.append(f"{quote(segment)} = {quote(bone) if bone is not None else NONE}{note}")
    write_text(path, "\n".join(lines) + "\n")


def read(path):
    """Read a bone map file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    BoneMap
        Every segment found 'file'.

    Raises
    ------
    FormatError
        Naming the file and line: a missing header or ARMATURE line, a line that is not
        ``segment = bone`` (or ``segment = -``), a segment given twice.
    """
    path = Path(path)
    body = [(n, strip_comment(line).strip()) for n, line in enumerate(read_text(path).splitlines(), start=1)]
    body = [(n, line) for n, line in body if line]
    if not body or body[0][1] != HEADER:
        raise FormatError(path, f"line {body[0][0] if body else 1}", f"{HEADER!r} on the first line")
    if len(body) < 2 or not body[1][1].startswith("ARMATURE"):
        raise FormatError(path, f"line {body[1][0] if len(body) > 1 else body[0][0] + 1}",
                          "'ARMATURE name' on the second line")
    n2, second = body[1]
    try:
        name = words(second[len("ARMATURE"):].strip())
    except ValueError as exc:
        raise FormatError(path, f"line {n2}", f"'ARMATURE name', got {second!r} ({exc})") from None
    if len(name) != 1:
        raise FormatError(path, f"line {n2}", f"'ARMATURE name' (quoted if it has spaces), got {second!r}")
    bones, seen = {}, {}
    expected = "'segment = bone' or 'segment = -'"
    for n, line in body[2:]:
        try:
            tokens = words(line)
        except ValueError as exc:
            raise FormatError(path, f"line {n}", f"{expected}, got {line!r} ({exc})") from None
        if len(tokens) != 3 or tokens[1][0] != "=" or "=" in (tokens[0][0], tokens[2][0]):
            raise FormatError(path, f"line {n}", f"{expected}, got {line!r}")
        segment, bone = tokens[0][0], tokens[2][0]
        if segment in seen:
            raise FormatError(path, f"line {n}", f"each segment once; {segment!r} is on line {seen[segment]}")
        seen[segment] = n
        bones[segment] = None if bone == NONE else bone
    return BoneMap(name[0][0], bones, {s: "file" for s in bones}, str(path))
