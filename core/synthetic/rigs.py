"""Armatures like users bring (Rigify metarig, Mixamo, the Unreal mannequin, VRM, a rig of
unnamed bones), built on a figure's rest: other names, extra bones (spine sections,
clavicles, toes, twist bones, head ends), T-, A- or the figure's own rest pose, another height and
another object transform. For the rig bake's tests and benchmark."""

import numpy as np

from ..maths import onto_rig
from ..model.rig import Rig

_SIDES = {"mixamo": ("Left{}", "Right{}"), "rigify": ("{}.L", "{}.R"), "unreal": ("{}_l", "{}_r"),
          "vrm": ("J_Bip_L_{}", "J_Bip_R_{}"), "figure": ("Left{}", "Right{}")}
_NAMES = {
    "mixamo": {"Hips": "Hips", "Chest": "Spine", "Neck": "Neck", "Head": "Head", "UpperArm": "Arm",
               "Forearm": "ForeArm", "Hand": "Hand", "Thigh": "UpLeg", "Shin": "Leg", "Foot": "Foot",
               "spine": ("Spine1", "Spine2"), "clavicle": "Shoulder", "toe": "ToeBase", "end": "HeadTop_End"},
    "rigify": {"Hips": "spine", "Chest": "spine.001", "Neck": "spine.004", "Head": "spine.006",
               "UpperArm": "upper_arm", "Forearm": "forearm", "Hand": "hand", "Thigh": "thigh", "Shin": "shin",
               "Foot": "foot", "spine": ("spine.002", "spine.003"), "neck": "spine.005", "clavicle": "shoulder",
               "toe": "toe"},
    "unreal": {"root": "root", "Hips": "pelvis", "Chest": "spine_01", "Neck": "neck_01", "Head": "head",
               "UpperArm": "upperarm", "Forearm": "lowerarm", "Hand": "hand", "Thigh": "thigh", "Shin": "calf",
               "Foot": "foot", "spine": ("spine_02", "spine_03"), "clavicle": "clavicle", "toe": "ball",
               "twist": "upperarm_twist_01"},
    "vrm": {"Hips": "J_Bip_C_Hips", "Chest": "J_Bip_C_Spine", "Neck": "J_Bip_C_Neck", "Head": "J_Bip_C_Head",
            "UpperArm": "UpperArm", "Forearm": "LowerArm", "Hand": "Hand", "Thigh": "UpperLeg", "Shin": "LowerLeg",
            "Foot": "Foot", "spine": ("J_Bip_C_Chest", "J_Bip_C_UpperChest"), "clavicle": "Shoulder",
            "toe": "ToeBase"},
}
CONVENTIONS = tuple(_NAMES) + ("unnamed",)


def mixamo_world():
    """The world matrix of an armature as Blender's FBX importer brings Mixamo's: turned 90
    degrees about X, scaled 0.01 (bones in centimetres), here also moved off the origin.

    Parameters
    ----------
    None

    Returns
    -------
    (4, 4) ndarray
    """
    a = np.radians(90)
    W = np.eye(4)
    W[:3, :3] = 0.01 * np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    W[:3, 3] = [0.5, 0.2, 0.0]
    return W


def _side_name(convention, side, word):
    return _SIDES.get(convention, _SIDES["mixamo"])[0 if side == "Left" else 1].format(word)


def _roll(y):
    """A bone's X: the world axis most across it, made square to it."""
    ref = np.array([1.0, 0, 0]) if abs(y[0]) < 0.9 else np.array([0, 0, 1.0])
    x = ref - (ref @ y) * y
    return x / np.linalg.norm(x)


def _turn_arm(points, shoulder, side, degrees):
    """Arm points hanging down turned out about the forward axis by ``degrees`` (90: a T-pose)."""
    a = np.radians(degrees) * (-1 if side == "Left" else 1)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (points - shoulder) @ R.T + shoulder


def build(figure, convention, *, height=1.0, arms=0.0, world=None, rest=None):
    """A rig of a convention on the figure's rest.

    Parameters
    ----------
    figure : Figure
        The bundled figure (its segment names: Hips, Chest, ..., LeftFoot).
    convention : {'mixamo', 'rigify', 'unreal', 'vrm', 'unnamed'}
    height : float
        The rig's size over the figure's.
    arms : float
        Degrees the arms are turned out from hanging (45: an A-pose, 90: a T-pose).
    world : (4, 4) array_like or None
        The armature object's world matrix (default identity); bones are placed so the rig stands
        where it would with identity.
    rest : retarget.Rest or None
        The figure's rest (default :func:`core.maths.onto_rig.figure_rest`).

    Returns
    -------
    (Rig, dict of str to str)
        The rig and the bone that carries each figure segment.
    """
    rest = onto_rig.figure_rest(figure) if rest is None else rest
    names = _NAMES.get(convention, _NAMES["mixamo"])
    index = {s.name: s.index for s in figure.segments}
    heads = rest.heads * height
    tails = rest.tails * height
    bones, carries = [], {}

    def add(name, head, tail, parent, segment=None):
        bones.append((name, np.asarray(head, float), np.asarray(tail, float), parent))
        if segment is not None:
            carries[segment] = name
        return name

    def seg_bone(seg, word, parent, head=None, tail=None):
        s = index[seg]
        return add(word, heads[s] if head is None else head, tails[s] if tail is None else tail, parent, seg)

    top = None
    if "root" in names:
        top = add(names["root"], [0, 0, 0], [0, -0.2 * height, 0], None)
    hips = seg_bone("Hips", names["Hips"], top)
    chest = index["Chest"]
    span = heads[index["Neck"]] - heads[chest]
    cuts = [heads[chest] + span * k / 3 for k in range(4)]
    back = seg_bone("Chest", names["Chest"], hips, cuts[0], cuts[1])
    for k, word in enumerate(names["spine"]):
        back = add(word, cuts[k + 1], cuts[k + 2], back)
    neck = seg_bone("Neck", names["Neck"], back)
    if "neck" in names:
        s = index["Neck"]
        mid = (heads[s] + tails[s]) / 2
        bones[-1] = (bones[-1][0], heads[s], mid, back)
        neck = add(names["neck"], mid, tails[s], neck)
    head = seg_bone("Head", names["Head"], neck)
    if "end" in names:
        add(names["end"], tails[index["Head"]], tails[index["Head"]] + [0, 0, 0.05 * height], head)
    for side in ("Left", "Right"):
        def named(word, side=side):
            if word.startswith(("J_Bip", "spine")):
                return word
            return _side_name(convention, side, word)
        shoulder = heads[index[f"{side}UpperArm"]]
        arm = [index[f"{side}{p}"] for p in ("UpperArm", "Forearm", "Hand")]
        points = _turn_arm(np.concatenate([heads[arm], tails[arm]]), shoulder, side, arms)
        clav = add(named(names["clavicle"]), cuts[3] + [0.3 * shoulder[0], 0, -0.02 * height], shoulder, back)
        parent = clav
        for k, role in enumerate(("UpperArm", "Forearm", "Hand")):
            parent = seg_bone(f"{side}{role}", named(names[role]), parent, points[k], points[k + 3])
            if role == "UpperArm" and "twist" in names:
                add(named(names["twist"]), points[0], (points[0] + points[3]) / 2, parent)
        parent = hips
        for role in ("Thigh", "Shin", "Foot"):
            parent = seg_bone(f"{side}{role}", named(names[role]), parent)
        foot = tails[index[f"{side}Foot"]]
        add(named(names["toe"]), foot, foot + [0, -0.06 * height, 0], parent)
    if convention in ("unnamed", "mixamo"):
        rename = {b[0]: ("Bone" if k == 0 else f"Bone.{k:03d}") if convention == "unnamed" else f"mixamorig:{b[0]}"
                  for k, b in enumerate(bones)}
        bones = [(rename[n], h, t, rename.get(p)) for n, h, t, p in bones]
        carries = {s: rename[b] for s, b in carries.items()}
    W = np.eye(4) if world is None else np.asarray(world, float)
    inv = np.linalg.inv(W)
    order = [b[0] for b in bones]
    H = np.array([b[1] for b in bones]) @ inv[:3, :3].T + inv[:3, 3]
    T = np.array([b[2] for b in bones]) @ inv[:3, :3].T + inv[:3, 3]
    Rw = W[:3, :3] / np.linalg.norm(W[:3, :3], axis=0)
    mats = []
    for h, t in zip([b[1] for b in bones], [b[2] for b in bones]):
        y = (t - h) / np.linalg.norm(t - h)
        x = _roll(y)
        mats.append(Rw.T @ np.column_stack([x, y, np.cross(x, y)]))
    rig = Rig(f"{convention} rig", tuple(order), tuple(None if p is None else order.index(p) for *_, p in bones),
              H, T, np.array(mats), W, tuple(False for _ in bones))
    return rig, carries
