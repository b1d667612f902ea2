"""A user's armature at rest, and which of its bones carries each figure segment."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Rig:
    """An armature at rest, in armature space.

    Attributes
    ----------
    name : str
    bones : tuple of str
        Bone names, every parent before its children.
    parents : tuple of int or None
        Each bone's parent index.
    heads, tails : (B, 3) ndarray
        Rest heads and tails, armature units.
    matrices : (B, 3, 3) ndarray
        Rest bone axes (columns x, y along the bone, z), armature space.
    world : (4, 4) ndarray
        The armature object's world matrix (rotation, uniform scale, translation).
    constrained : tuple of bool
        Bones whose own constraints set their rotation (a bake onto them would be overridden).
    """

    name: str
    bones: tuple
    parents: tuple
    heads: np.ndarray
    tails: np.ndarray
    matrices: np.ndarray
    world: np.ndarray
    constrained: tuple = ()

    def index(self, bone):
        return self.bones.index(bone)

    def children(self, b):
        return [k for k, p in enumerate(self.parents) if p == b]

    def world_heads(self):
        """(B, 3) rest heads in world metres."""
        return self.heads @ self.world[:3, :3].T + self.world[:3, 3]

    def world_tails(self):
        """(B, 3) rest tails in world metres."""
        return self.tails @ self.world[:3, :3].T + self.world[:3, 3]


@dataclass(frozen=True, eq=False)
class BoneMap:
    """Which rig bone carries each figure segment.

    Attributes
    ----------
    armature : str
        The armature it was made for.
    bones : dict of str to str or None
        Segment name: bone name, or None for a segment left unmapped.
    found : dict of str to str
        Segment name: how its bone was found ('name', 'structure' or 'file').
    path : str
        The file it was read from ('' when found).
    """

    armature: str
    bones: dict
    found: dict
    path: str = ""

    def mapped(self):
        return {s: b for s, b in self.bones.items() if b is not None}
