"""Which bone of a user's armature carries each figure segment: by the naming conventions of
Rigify, Mixamo, the Unreal mannequin, VRM/Unity humanoids, 3ds Max Biped and Blender's BVH/FBX
importers, then by the armature's structure for what the names leave open (docs/METHOD.md
section 18)."""

import re

import numpy as np

from ..errors import CoreError
from ..model.rig import BoneMap

_PREFIXES = re.compile(r"^(?:DEF|ORG|J_Bip|Bip0*1|CC_Base)[-_ ]+", re.IGNORECASE)
_IGNORED = re.compile(r"^(?:MCH|VIS|WGT|TWEAK|IK|POLE)[-_ ]|(?:_ik|_pole|_target|_parent|_tweak|twist|roll|"
                      r"end|_master)(?:[._ ]|$)", re.IGNORECASE)
_SIDE_AFTER = re.compile(r"^(.*?)(?:[._ ](L|R|l|r)|[._ ]?(Left|Right|left|right))(?:\.(\d+))?$")
_SIDE_BEFORE = re.compile(r"^(?:(Left|Right)(?=[A-Z_. ])|(left|right)[_. ]|([LRClrc])[_. ])(.*)$")
_FK = re.compile(r"[._]?fk$", re.IGNORECASE)

STEMS = {
    "Hips": ("hips", "pelvis", "hip"),
    "Chest": ("lowerback", "spine", "spine01", "spine1", "abdomen", "waist", "chest"),
    "Neck": ("neck", "neck01", "neck1", "neck0"),
    "Head": ("head",),
    "UpperArm": ("upperarm", "arm", "humerus", "uparm"),
    "Forearm": ("forearm", "lowerarm", "elbow", "lowarm"),
    "Hand": ("hand", "wrist"),
    "Thigh": ("thigh", "upleg", "upperleg", "femur"),
    "Shin": ("shin", "calf", "leg", "lowerleg", "tibia", "knee"),
    "Foot": ("foot", "ankle"),
}
LIMBS = (("Thigh", "Shin", "Foot"), ("UpperArm", "Forearm", "Hand"))
TRUNK = ("Hips", "Chest", "Neck", "Head")


class Unmappable(CoreError):
    """An armature whose bones cannot be laid on the figure (no legs, two bones for one segment)."""


def parse(name):
    """A bone name's side and stem, after the conventions' prefixes.

    Parameters
    ----------
    name : str

    Returns
    -------
    (str or None, str, int, bool)
        Side ('L', 'R' or None), stem (lower case, no separators), part (0, or N of a '.00N'
        secondary bone such as Rigify's twist bones) and whether it is an FK control.

    Examples
    --------
    >>> parse("mixamorig:LeftUpLeg"), parse("DEF-upper_arm.L.001"), parse("thigh_l")
    (('L', 'upleg', 0, False), ('L', 'upperarm', 1, False), ('L', 'thigh', 0, False))
    """
    n = re.split(r"[:|]", name)[-1]
    n = _PREFIXES.sub("", n)
    side, part = None, 0
    before = _SIDE_BEFORE.match(n)
    after = _SIDE_AFTER.match(n)
    if before and (before.group(1) or before.group(2) or before.group(3)):
        token = (before.group(1) or before.group(2) or before.group(3))[0].upper()
        side, n = (None if token == "C" else token), before.group(4)
    elif after and after.group(1):
        side, n, part = (after.group(2) or after.group(3))[0].upper(), after.group(1), int(after.group(4) or 0)
    fk = bool(_FK.search(n))
    n = _FK.sub("", n)
    stem = re.sub(r"[^a-z0-9]", "", n.lower())
    return side, stem, part, fk


def _role(segment):
    for side, word in (("L", "Left"), ("R", "Right")):
        if segment.startswith(word):
            return side, segment[len(word):]
    return None, segment


def by_name(rig, segments):
    """Segments whose bone the names tell: the best-ranked stem of the right side, an FK control
    or an unconstrained bone before a constrained one.

    Parameters
    ----------
    rig : Rig
    segments : sequence of str
        The figure's segment names.

    Returns
    -------
    dict of str to int
        Segment name: bone index.

    Raises
    ------
    Unmappable
        When two bones claim one segment equally.
    """
    parsed = [parse(b) for b in rig.bones]
    out = {}
    chain = _rigify_spine(rig, parsed)
    for seg in segments:
        if seg in chain:
            out[seg] = chain[seg]
            continue
        side, role = _role(seg)
        stems = STEMS.get(role)
        if stems is None:
            continue
        ranked = []
        for b, (s, stem, part, fk) in enumerate(parsed):
            if s != side or part or stem not in stems or _IGNORED.search(rig.bones[b]):
                continue
            constrained = rig.constrained[b] if rig.constrained else False
            ranked.append(((stems.index(stem), constrained, not fk, _prefix_rank(rig.bones[b])), b))
        if not ranked:
            continue
        ranked.sort()
        best = [b for key, b in ranked if key == ranked[0][0]]
        if len(best) > 1:
            raise Unmappable(f"armature {rig.name!r}: bones {', '.join(repr(rig.bones[b]) for b in best)} all "
                             f"claim the segment {seg}; map it in a bone map file")
        out[seg] = best[0]
    return out


def _prefix_rank(name):
    low = name.lower()
    return 2 if low.startswith("def") else 1 if low.startswith("org") else 0


def _rigify_spine(rig, parsed):
    """Rigify's metarig spine: spine (the hips), spine.001 (the lowest of the back), spine.004 (the
    neck) and the last spine.00N (the head)."""
    spine = {}
    for b, (side, stem, _, _) in enumerate(parsed):
        m = re.fullmatch(r"spine(\d{3})?", stem)
        free = not (rig.constrained and rig.constrained[b])
        if side is None and m and free:
            spine.setdefault(int(m.group(1) or 0), b)
    if 0 not in spine or 1 not in spine or max(spine) < 4:
        return {}
    return {"Hips": spine[0], "Chest": spine[1], "Neck": spine[4], "Head": spine[max(spine)]}


def _ancestors(rig, b):
    out = []
    while b is not None:
        out.append(b)
        b = rig.parents[b]
    return out


def _common(rig, a, b):
    up = set(_ancestors(rig, a))
    return next((k for k in _ancestors(rig, b) if k in up), None)


def _path(rig, top, bottom):
    """Bones from just below ``top`` down to ``bottom``."""
    chain = _ancestors(rig, bottom)
    return list(reversed(chain[: chain.index(top)])) if top in chain else []


UP, LEFT = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
"""World up, and a rig's left: Blender's characters face -Y, their left at +X."""


def _limb_by_structure(rig, lengths, leaf, branch):
    """(upper, lower, end) bones of the limb from ``branch`` to ``leaf``: the two longest
    consecutive bones and the one after them."""
    path = _path(rig, branch, leaf)
    if len(path) < 3:
        return None
    best = max(range(len(path) - 2), key=lambda k: lengths[path[k]] + lengths[path[k + 1]])
    return path[best], path[best + 1], path[best + 2]


def by_structure(rig, found):
    """Segments the names left open, from the armature's tree and rest positions: the legs are
    the two chains that reach lowest, on either side; the arms the two that reach farthest out
    above them; the hips where the legs meet; the back, neck and head up from there.

    Parameters
    ----------
    rig : Rig
    found : dict of str to int
        What :func:`by_name` found; kept.

    Returns
    -------
    dict of str to int
    """
    out = dict(found)
    heads, tails = rig.world_heads(), rig.world_tails()
    lengths = np.linalg.norm(tails - heads, axis=1)
    up, left = UP, LEFT
    leaves = [b for b in range(len(rig.bones)) if not rig.children(b) and not _IGNORED.search(rig.bones[b])]
    taken = set(out.values())
    for limb, pick in ((LIMBS[0], lambda b: -(tails[b] @ up)), (LIMBS[1], lambda b: abs(tails[b] @ left))):
        if all(f"{side}{limb[0]}" in out for side in ("Left", "Right")):
            continue
        legs = {b for b in range(len(rig.bones)) if limb is LIMBS[1] and any(
            out.get(f"{s}Thigh") in _ancestors(rig, b) for s in ("Left", "Right"))}
        sides = {}
        for name, sign in (("Left", 1.0), ("Right", -1.0)):
            pool = [b for b in leaves if sign * (tails[b] @ left - heads[0] @ left) > 0 and b not in taken
                    and b not in legs]
            if pool:
                sides[name] = max(pool, key=pick)
        if len(sides) < 2:
            continue
        branch = _common(rig, sides["Left"], sides["Right"])
        for name, leaf in sides.items():
            bones = _limb_by_structure(rig, lengths, leaf, branch)
            if bones is None:
                continue
            for role, b in zip(limb, bones):
                out.setdefault(f"{name}{role}", b)
                taken.add(b)
    if "Hips" not in out and "LeftThigh" in out and "RightThigh" in out:
        hips = _common(rig, out["LeftThigh"], out["RightThigh"])
        if hips is not None:
            out["Hips"] = hips
    if "LeftUpperArm" in out and "RightUpperArm" in out and "Hips" in out:
        shoulders = _common(rig, out["LeftUpperArm"], out["RightUpperArm"])
        back = _path(rig, out["Hips"], shoulders) if shoulders is not None else []
        if "Chest" not in out and back:
            out["Chest"] = back[0]
        if shoulders is not None and ("Neck" not in out or "Head" not in out):
            above = [b for b in range(len(rig.bones)) if shoulders in _ancestors(rig, b)[1:]
                     and not any(out.get(f"{s}UpperArm") in _ancestors(rig, b) for s in ("Left", "Right"))
                     and not _IGNORED.search(rig.bones[b])]
            if above:
                top = max(above, key=lambda b: tails[b] @ up)
                neck = _path(rig, shoulders, top)
                neck = [b for b in neck if b not in set(out.values())]
                if neck:
                    out.setdefault("Neck", neck[0])
                    out.setdefault("Head", neck[1] if len(neck) > 1 else neck[0])
    return out


def find(rig, figure):
    """The bone map of a rig: by name, then by structure; checked.

    Parameters
    ----------
    rig : Rig
    figure : Figure

    Returns
    -------
    BoneMap
        Segments with no bone map to None (they are not baked; their bones keep their rest).

    Raises
    ------
    Unmappable
        No legs found, two bones claiming one segment, or a limb whose bones are not one chain.
    """
    segments = [s.name for s in figure.segments]
    named = by_name(rig, segments)
    out = by_structure(rig, named)
    found = {s: ("name" if s in named else "structure") for s in out}
    result = BoneMap(rig.name, {s: (rig.bones[out[s]] if s in out else None) for s in segments}, found)
    check(rig, figure, result)
    return result


def check(rig, figure, bone_map):
    """Refuse a bone map that cannot drive the rig.

    Parameters
    ----------
    rig : Rig
    figure : Figure
    bone_map : BoneMap

    Raises
    ------
    Unmappable
        A bone the rig lacks, one bone for two segments, no legs, or a segment's bone that is not
        below its parent segment's.
    """
    where = f" ({bone_map.path})" if bone_map.path else ""
    mapped = bone_map.mapped()
    unknown = [s for s in bone_map.bones if s not in {seg.name for seg in figure.segments}]
    if unknown:
        raise Unmappable(f"bone map{where}: the figure has no segment {', '.join(unknown)}")
    missing = [b for b in mapped.values() if b not in rig.bones]
    if missing:
        raise Unmappable(f"bone map{where}: armature {rig.name!r} has no bone {', '.join(map(repr, missing))}")
    seen = {}
    for seg, bone in mapped.items():
        if bone in seen:
            raise Unmappable(f"armature {rig.name!r}: bone {bone!r} claims both {seen[bone]} and {seg}{where}")
        seen[bone] = seg
    legs = [s for s in ("LeftThigh", "LeftShin", "RightThigh", "RightShin") if s not in mapped]
    if legs and any(seg.name in ("LeftThigh", "RightThigh") for seg in figure.segments):
        raise Unmappable(f"armature {rig.name!r}: no legs found (no bone for {', '.join(legs)}){where}; name "
                         "them as a known convention does or map them in a bone map file")
    for seg in figure.segments:
        parent = figure.segments[seg.parent] if seg.parent is not None else None
        if parent is None or seg.name not in mapped or parent.name not in mapped:
            continue
        below = rig.index(mapped[parent.name]) in _ancestors(rig, rig.index(mapped[seg.name]))[1:]
        if not below:
            raise Unmappable(f"armature {rig.name!r}: {seg.name}'s bone {mapped[seg.name]!r} is not below "
                             f"{parent.name}'s bone {mapped[parent.name]!r}{where}")
