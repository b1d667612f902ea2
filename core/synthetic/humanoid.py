"""The bundled default: a 16-segment human figure (metres, +Z up, facing -Y, left = +X) built
from tapered tetrahedral boxes, and the CMU 41-marker set placed on it.

``python -m core build-assets`` regenerates ``assets/`` from this module.
"""

from pathlib import Path

import numpy as np

from ..formats import atm, markerset, medit
from .vendor_sets import VENDOR_SETS

# name, parent, joint name, joint centre, DOFs, mass kg, box (start, end, half-widths start, end)
# DOFs: (kind, axis, lower, upper); rotations in degrees, translations in metres.
X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
NX = (-1.0, 0.0, 0.0)
ROOT_DOFS = [("rotation", X, -180, 180), ("rotation", Y, -180, 180), ("rotation", Z, -180, 180),
             ("translation", X, -10, 10), ("translation", Y, -10, 10), ("translation", Z, -10, 10)]


def _ball(lx, ly, lz):
    """Three rotational freedoms about X, Y, Z with their (lower, upper) limits in degrees."""
    return [("rotation", X, *lx), ("rotation", Y, *ly), ("rotation", Z, *lz)]


def _side(sign, prefix):
    s = sign
    arm = [
        (f"{prefix}UpperArm", "Chest", f"{prefix}Shoulder", (0.19 * s, 0.0, 1.42),
         _ball((-60, 170), (-90, 90), (-90, 90)), 2.1,
         ((0.19 * s, 0, 1.42), (0.19 * s, 0, 1.12), (0.045, 0.045), (0.035, 0.035))),
        (f"{prefix}Forearm", f"{prefix}UpperArm", f"{prefix}Elbow", (0.19 * s, 0.0, 1.12),
         [("rotation", NX, 0, 145)], 1.2,
         ((0.19 * s, 0, 1.12), (0.19 * s, 0, 0.86), (0.035, 0.035), (0.025, 0.03))),
        (f"{prefix}Hand", f"{prefix}Forearm", f"{prefix}Wrist", (0.19 * s, 0.0, 0.86),
         [("rotation", X, -70, 80), ("rotation", Y, -20, 30)], 0.45,
         ((0.19 * s, 0, 0.86), (0.19 * s, 0, 0.68), (0.015, 0.04), (0.012, 0.035))),
    ]
    leg = [
        (f"{prefix}Thigh", "Hips", f"{prefix}Hip", (0.09 * s, 0.0, 0.92),
         _ball((-120, 30), (-30, 45), (-40, 40)), 7.5,
         ((0.09 * s, 0, 0.92), (0.09 * s, 0, 0.50), (0.075, 0.075), (0.05, 0.05))),
        (f"{prefix}Shin", f"{prefix}Thigh", f"{prefix}Knee", (0.09 * s, 0.0, 0.50),
         [("rotation", X, 0, 140)], 3.5,
         ((0.09 * s, 0, 0.50), (0.09 * s, 0, 0.08), (0.05, 0.05), (0.035, 0.035))),
        (f"{prefix}Foot", f"{prefix}Shin", f"{prefix}Ankle", (0.09 * s, 0.0, 0.08),
         [("rotation", X, -30, 50), ("rotation", Y, -25, 25)], 1.1,
         ((0.09 * s, 0.05, 0.03), (0.09 * s, -0.17, 0.03), (0.045, 0.03), (0.04, 0.02))),
    ]
    return arm, leg


def _segments():
    left_arm, left_leg = _side(1.0, "Left")
    right_arm, right_leg = _side(-1.0, "Right")
    trunk = [
        ("Hips", None, "Root", (0.0, 0.0, 0.95), ROOT_DOFS, 15.6,
         ((0, 0, 0.86), (0, 0, 1.05), (0.16, 0.1), (0.15, 0.09))),
        ("Chest", "Hips", "Waist", (0.0, 0.0, 1.05), _ball((-30, 60), (-30, 30), (-40, 40)), 21.6,
         ((0, 0, 1.05), (0, 0, 1.46), (0.14, 0.09), (0.18, 0.1))),
        ("Neck", "Chest", "LowerNeck", (0.0, 0.0, 1.46), [], 1.0,
         ((0, 0, 1.46), (0, 0, 1.55), (0.05, 0.05), (0.045, 0.045))),
        ("Head", "Neck", "UpperNeck", (0.0, 0.0, 1.55), _ball((-50, 60), (-40, 40), (-70, 70)), 5.1,
         ((0, 0, 1.55), (0, 0, 1.76), (0.07, 0.09), (0.075, 0.095))),
    ]
    return trunk + left_arm + right_arm + left_leg + right_leg


def box_mesh(start, end, half0, half1, cells=(2, 2, 4)):
    """A tetrahedral tapered box (Kuhn split: six positively oriented tetrahedra per cell,
    conforming across cells).

    Parameters
    ----------
    start, end : (3,) array_like
        Metres.
    half0, half1 : (2,) array_like
        Half-widths at each end, metres.
    cells : (int, int, int)

    Returns
    -------
    Mesh
    """
    start, end = np.asarray(start, float), np.asarray(end, float)
    axis = end - start
    length = np.linalg.norm(axis)
    w = axis / length
    ref = np.array([1.0, 0, 0]) if abs(w[0]) < 0.9 else np.array([0, 0, 1.0])
    ex = ref - (ref @ w) * w
    ex /= np.linalg.norm(ex)
    ey = np.cross(w, ex)
    nx, ny, nz = cells
    u, v, t = np.meshgrid(np.linspace(-1, 1, nx + 1), np.linspace(-1, 1, ny + 1),
                          np.linspace(0, 1, nz + 1), indexing="ij")
    hx = half0[0] + (half1[0] - half0[0]) * t
    hy = half0[1] + (half1[1] - half0[1]) * t
    pts = start + t[..., None] * axis + (u * hx)[..., None] * ex + (v * hy)[..., None] * ey
    vid = np.arange(pts[..., 0].size).reshape(nx + 1, ny + 1, nz + 1)
    tets = []
    perms = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                for p in perms:
                    corner = np.array([i, j, k])
                    path = [corner.copy()]
                    for a in p:
                        corner = corner.copy()
                        corner[a] += 1
                        path.append(corner)
                    tets.append([vid[tuple(c)] for c in path])
    vertices = pts.reshape(-1, 3)
    tets = np.array(tets, dtype=np.int64)
    from ..maths.geometry import tet_volumes
    neg = tet_volumes(vertices, tets) < 0
    tets[neg] = tets[neg][:, [0, 2, 1, 3]]
    return medit.Mesh(vertices=vertices, vertex_refs=np.zeros(len(vertices), np.int64),
                      tetrahedra=tets, tetrahedra_refs=np.ones(len(tets), np.int64), version=2)


# label, segment, world position at rest (metres).
CMU41 = [
    ("LFWT", "Hips", (0.12, -0.08, 1.00), "Left front waist"),
    ("RFWT", "Hips", (-0.12, -0.08, 1.00), "Right front waist"),
    ("LBWT", "Hips", (0.08, 0.10, 1.00), "Left back waist"),
    ("RBWT", "Hips", (-0.08, 0.10, 1.00), "Right back waist"),
    ("C7", "Chest", (0.0, 0.08, 1.48), "7th cervical vertebra"),
    ("T10", "Chest", (0.0, 0.11, 1.22), "10th thoracic vertebra"),
    ("CLAV", "Chest", (0.0, -0.07, 1.43), "Clavicle notch"),
    ("STRN", "Chest", (0.0, -0.10, 1.28), "Sternum"),
    ("RBAC", "Chest", (-0.07, 0.11, 1.32), "Right back (scapula)"),
    ("LSHO", "Chest", (0.17, 0.01, 1.47), "Left shoulder"),
    ("RSHO", "Chest", (-0.17, 0.01, 1.47), "Right shoulder"),
    ("LFHD", "Head", (0.06, -0.09, 1.68), "Left front head"),
    ("RFHD", "Head", (-0.06, -0.09, 1.68), "Right front head"),
    ("LBHD", "Head", (0.06, 0.08, 1.70), "Left back head"),
    ("RBHD", "Head", (-0.06, 0.08, 1.70), "Right back head"),
]
_LIMB = [
    ("UPA", "UpperArm", (0.05, 0.08, 1.28), "upper arm, posterior"),
    ("ELB", "UpperArm", (0.04, 0.0, 1.12), "elbow, lateral"),
    ("FRM", "Forearm", (0.045, 0.02, 0.98), "forearm"),
    ("WRA", "Forearm", (0.005, -0.035, 0.87), "wrist, thumb side"),
    ("WRB", "Forearm", (0.01, 0.035, 0.87), "wrist, little-finger side"),
    ("FIN", "Hand", (0.01, 0.0, 0.72), "hand, middle finger"),
    ("THI", "Thigh", (0.06, -0.10, 0.72), "thigh, anterior"),
    ("KNE", "Thigh", (0.05, 0.0, 0.50), "knee, lateral"),
    ("SHN", "Shin", (0.03, -0.09, 0.30), "shin, anterior"),
    ("ANK", "Shin", (0.04, 0.0, 0.08), "ankle, lateral"),
    ("HEE", "Foot", (0.0, 0.06, 0.03), "heel"),
    ("TOE", "Foot", (0.0, -0.15, 0.02), "toe"),
    ("MT5", "Foot", (0.045, -0.10, 0.02), "fifth metatarsal head"),
]
for _p, _side_name, _s in (("L", "Left", 1.0), ("R", "Right", -1.0)):
    for _lbl, _seg, (_x, _y, _z), _d in _LIMB:
        _base = 0.19 if _seg in ("UpperArm", "Forearm", "Hand") else 0.09
        CMU41.append((_p + _lbl, _side_name + _seg, (_s * (_base + _x), _y, _z), f"{_side_name} {_d}"))


# Plug-in Gait (Vicon) on the same figure, world rest positions: the pelvis (PSI or SACR), the
# legs with their wand/cluster, medial and foot variants, and the upper body. Markers whose
# place varies between labs (the knee alignment device) carry no position. The lateral knee and
# ankle markers sit half a typical adult's knee (100 mm) and ankle (70 mm) width plus a 7 mm
# marker radius from the joint: Plug-in Gait's depth where the subject was not measured.
PIG_LOWER = [
    ("LASI", "Hips", (0.12, -0.09, 1.00), "Left anterior superior iliac spine"),
    ("RASI", "Hips", (-0.12, -0.09, 1.00), "Right anterior superior iliac spine"),
    ("LPSI", "Hips", (0.045, 0.10, 1.03), "Left posterior superior iliac spine"),
    ("RPSI", "Hips", (-0.045, 0.10, 1.03), "Right posterior superior iliac spine"),
    ("SACR", "Hips", (0.0, 0.11, 1.02), "Sacrum"),
]
_PIG_LEG = [
    ("THI", "Thigh", (0.07, -0.01, 0.70), "thigh, lateral"),
    ("THAP", "Thigh", (0.065, -0.05, 0.76), "thigh wand or cluster, proximal"),
    ("THAD", "Thigh", (0.06, -0.05, 0.62), "thigh wand or cluster, distal"),
    ("KNE", "Thigh", (0.057, 0.0, 0.50), "knee, lateral epicondyle"),
    ("MKN", "Thigh", (-0.057, 0.0, 0.50), "knee, medial epicondyle"),
    ("MFE", "Thigh", (-0.057, 0.0, 0.50), "knee, medial epicondyle"),
    ("KAX", "Thigh", None, "knee alignment device, axis"),
    ("KD1", "Thigh", None, "knee alignment device, arm 1"),
    ("KD2", "Thigh", None, "knee alignment device, arm 2"),
    ("TIB", "Shin", (0.05, 0.0, 0.28), "tibia, lateral"),
    ("TIAP", "Shin", (0.045, -0.04, 0.38), "tibia wand or cluster, proximal"),
    ("TIAD", "Shin", (0.04, -0.04, 0.20), "tibia wand or cluster, distal"),
    ("ANK", "Shin", (0.042, 0.0, 0.08), "ankle, lateral malleolus"),
    ("MED", "Shin", (-0.042, 0.0, 0.08), "ankle, medial malleolus"),
    ("MMA", "Shin", (-0.042, 0.0, 0.08), "ankle, medial malleolus"),
    ("HEE", "Foot", (0.0, 0.06, 0.03), "heel"),
    ("TOE", "Foot", (0.0, -0.15, 0.02), "toe, second metatarsal head"),
    ("MT5", "Foot", (0.045, -0.10, 0.02), "fifth metatarsal head"),
    ("FMH", "Foot", (-0.04, -0.10, 0.02), "first metatarsal head"),
    ("VMH", "Foot", (0.045, -0.10, 0.02), "fifth metatarsal head"),
]
PIG_UPPER = [(lbl if lbl != "RBAC" else "RBAK", seg, pos, desc) for lbl, seg, pos, desc in CMU41
             if seg in ("Chest", "Head")]
_PIG_ARM = [("UPA", "UpperArm"), ("ELB", "UpperArm"), ("FRM", "Forearm"), ("FRA", "Forearm"),
            ("WRA", "Forearm"), ("WRB", "Forearm"), ("FIN", "Hand")]
for _p, _side_name, _s in (("L", "Left", 1.0), ("R", "Right", -1.0)):
    for _lbl, _seg, _pos, _d in _PIG_LEG:
        _where = None if _pos is None else (_s * (0.09 + _pos[0]), _pos[1], _pos[2])
        PIG_LOWER.append((_p + _lbl, _side_name + _seg, _where, f"{_side_name} {_d}"))
    _cmu = {lbl: (seg, pos, desc) for lbl, seg, pos, desc in CMU41}
    for _lbl, _seg in _PIG_ARM:
        _seg_name, _pos, _d = _cmu[_p + ("FRM" if _lbl == "FRA" else _lbl)]
        PIG_UPPER.append((_p + _lbl, _seg_name, _pos, _d))
# Plug-in Gait's own rules for the hips (Davis regression), knees and ankles (chord from the
# lateral wand and marker, with the PROCESSING widths and the static trial's thigh and shank
# rotation offsets).
PIG_PRIORS = tuple(p for side, s in (("Left", "L"), ("Right", "R")) for p in (
    markerset.Prior(f"{side}Hip", "DAVIS"),
    markerset.Prior(f"{side}Knee", "CHORD", (f"{s}THI", f"{s}KNE", f"{s}KNEEWIDTH", f"{s}THIGHROTATION")),
    markerset.Prior(f"{side}Ankle", "CHORD", (f"{s}TIB", f"{s}ANK", f"{s}ANKLEWIDTH", f"{s}SHANKROTATION"))))
# Helen Hayes (Motion Analysis) on the same figure: Plug-in Gait's places for the markers both
# sets have, the sacrum (V.Sacral), a head triad, one wrist marker, the shank wand where Plug-in
# Gait has its tibia marker, and the medial knee and ankle markers under their full names (the
# four-character files repeat RKNE and RANK for them; the descriptions tell them apart). Each
# marker also goes by Motion Analysis' full name (RASI|R.ASIS), as files with long labels hold.
_PIG = {lbl: (seg, pos) for lbl, seg, pos, _d in PIG_LOWER + PIG_UPPER}
HELEN_HAYES = [
    ("LASI|L.ASIS", *_PIG["LASI"], "Left anterior superior iliac spine"),
    ("RASI|R.ASIS", *_PIG["RASI"], "Right anterior superior iliac spine"),
    ("VSAC|V.Sacral", *_PIG["SACR"], "Sacrum"),
    ("LSHO|L.Shoulder", *_PIG["LSHO"], "Left shoulder"),
    ("RSHO|R.Shoulder", *_PIG["RSHO"], "Right shoulder"),
    ("ROFF|R.Offset", *_PIG["RBAK"], "Right scapula, offset marker"),
    ("THEA|Top.Head", "Head", (0.0, 0.0, 1.78), "Top of the head"),
    ("FHEA|Front.Head", "Head", (0.0, -0.09, 1.68), "Front of the head"),
    ("RHEA|Rear.Head", "Head", (0.0, 0.08, 1.70), "Rear of the head"),
]
for _p, _side_name in (("L", "Left"), ("R", "Right")):
    _wrist = np.mean([_PIG[_p + "WRA"][1], _PIG[_p + "WRB"][1]], axis=0)
    HELEN_HAYES += [
        (f"{_p}ELB|{_p}.Elbow", *_PIG[_p + "ELB"], f"{_side_name} elbow, lateral"),
        (f"{_p}WRI|{_p}.Wrist", _PIG[_p + "WRA"][0], tuple(_wrist), f"{_side_name} wrist"),
        (f"{_p}THI|{_p}.Thigh", *_PIG[_p + "THI"], f"{_side_name} thigh wand"),
        (f"{_p}KNE|{_p}.Knee", *_PIG[_p + "KNE"], f"{_side_name} knee, lateral epicondyle"),
        (f"{_p}.Knee.Medial", *_PIG[_p + "MKN"], f"{_side_name} knee, medial epicondyle"),
        (f"{_p}SHA|{_p}.Shank", *_PIG[_p + "TIB"], f"{_side_name} shank wand"),
        (f"{_p}ANK|{_p}.Ankle", *_PIG[_p + "ANK"], f"{_side_name} ankle, lateral malleolus"),
        (f"{_p}.Ankle.Medial", *_PIG[_p + "MED"], f"{_side_name} ankle, medial malleolus"),
        (f"{_p}HEE|{_p}.Heel", *_PIG[_p + "HEE"], f"{_side_name} heel"),
        (f"{_p}.TO|{_p}.Toe", *_PIG[_p + "TOE"], f"{_side_name} toe"),
    ]
# the Davis regression with the V.Sacral marker; the knees and ankles from their medial and
# lateral markers (Helen Hayes' wands point anywhere from lateral to anterior, so no chord)
VSAC_PRIORS = tuple(markerset.Prior(f"{side}Hip", "DAVIS", (s, "VSAC")) for side, s in (("Left", "L"), ("Right", "R")))
# Lower body by anatomical landmarks (as IST Lisbon's samples label them): Helen Hayes' wands,
# sacrum and thorax offset, the pelvis's spines, and palpated landmarks: greater trochanter,
# femoral condyles, tibial tuberosity, malleoli, calcaneus, first and second metatarsals, the
# foot's tip. Labels follow Plug-in Gait where it has the landmark (RKNE|RLFC), so the rules and
# the lateral-marker checks name them alike.
LANDMARKS = [
    ("LASI", *_PIG["LASI"], "Left anterior superior iliac spine"),
    ("RASI", *_PIG["RASI"], "Right anterior superior iliac spine"),
    ("LPSI", *_PIG["LPSI"], "Left posterior superior iliac spine"),
    ("RPSI", *_PIG["RPSI"], "Right posterior superior iliac spine"),
    ("VSAC", *_PIG["SACR"], "Sacral-L5 interface"),
    ("ROFF", *_PIG["RBAK"], "Right thorax offset"),
]
for _p, _side_name, _s in (("L", "Left", 1.0), ("R", "Right", -1.0)):
    LANDMARKS += [
        (f"{_p}GRT", f"{_side_name}Thigh", (_s * 0.17, 0.0, 0.90), f"{_side_name} greater trochanter"),
        (f"{_p}THI", *_PIG[_p + "THI"], f"{_side_name} thigh wand"),
        (f"{_p}KNE|{_p}LFC", *_PIG[_p + "KNE"], f"{_side_name} lateral femoral condyle"),
        (f"{_p}MKN|{_p}MFC", *_PIG[_p + "MKN"], f"{_side_name} medial femoral condyle"),
        (f"{_p}TTB", f"{_side_name}Shin", (_s * 0.09, -0.05, 0.44), f"{_side_name} tibial tuberosity"),
        (f"{_p}SHA", *_PIG[_p + "TIB"], f"{_side_name} shank wand"),
        (f"{_p}ANK|{_p}LMA", *_PIG[_p + "ANK"], f"{_side_name} lateral malleolus"),
        (f"{_p}MED|{_p}MMA", *_PIG[_p + "MED"], f"{_side_name} medial malleolus"),
        (f"{_p}HEE|{_p}CAL", *_PIG[_p + "HEE"], f"{_side_name} calcaneus"),
        (f"{_p}PM1", f"{_side_name}Foot", (_s * 0.06, -0.04, 0.03), f"{_side_name} proximal first metatarsal"),
        (f"{_p}TOE", *_PIG[_p + "TOE"], f"{_side_name} distal second metatarsal"),
        (f"{_p}DFT", f"{_side_name}Foot", (_s * 0.09, -0.20, 0.02), f"{_side_name} distal foot tip"),
    ]
# Plug-in Gait with a knee alignment device placed (its axis marker on the lateral epicondyle,
# its arms 70 mm in front of and behind it, 40 mm out) and medial malleoli also named MAL.
_KAD = {"KAX": ((0.067, 0.0, 0.50), "knee alignment device, axis (on the lateral epicondyle)"),
        "KD1": ((0.10, -0.07, 0.52), "knee alignment device, front arm"),
        "KD2": ((0.10, 0.07, 0.52), "knee alignment device, back arm")}
PIG_KAD = []
for _lbl, _seg, _pos, _d in PIG_LOWER:
    _side_name, _s = ("Left", 1.0) if _lbl[0] == "L" else ("Right", -1.0)
    if _lbl[1:] in _KAD and _seg.endswith("Thigh"):
        (_x, _y, _z), _what = _KAD[_lbl[1:]]
        _pos, _d = (_s * (0.09 + _x), _y, _z), f"{_side_name} {_what}"
    elif _lbl[1:] == "MED" and _seg.endswith("Shin"):
        _lbl = f"{_lbl}|{_lbl[0]}MAL"
    PIG_KAD.append((_lbl, _seg, _pos, _d))
# name, description, markers, priors
MARKER_SETS = (
    ("cmu41", "CMU 41-marker Vicon set (also HDM05's labels)", CMU41, ()),
    ("pig_lowerbody", "Plug-in Gait lower body: PSI or SACR pelvis, wands, clusters, KAD, medial markers",
     PIG_LOWER, PIG_PRIORS),
    ("pig_fullbody", "Plug-in Gait full body", PIG_LOWER + PIG_UPPER, PIG_PRIORS),
    ("helen_hayes", "Helen Hayes (Motion Analysis): thigh and shank wands, V.Sacral, head triad, medial knee and "
     "ankle markers", HELEN_HAYES, VSAC_PRIORS),
    ("landmarks_lowerbody", "Lower body by anatomical landmarks: trochanters, femoral condyles, tibial "
     "tuberosities, malleoli, calcanei, metatarsals, with thigh and shank wands", LANDMARKS, VSAC_PRIORS),
    ("pig_kad", "Plug-in Gait lower body with a knee alignment device (KAX, KD1, KD2) and medial malleoli "
     "named MED, MMA or MAL", PIG_KAD, PIG_PRIORS),
) + tuple((name, desc, table, priors or ()) for name, desc, table, priors in VENDOR_SETS)


def figure_and_meshes(folder="."):
    """The bundled human16 figure and its meshes.

    Parameters
    ----------
    folder : str or Path
        The figure's path is ``folder/human16.atm``.

    Returns
    -------
    (Figure, dict)
        The figure and {mesh file name: Mesh}.
    """
    specs = _segments()
    index = {spec[0]: i for i, spec in enumerate(specs)}
    segments, meshes = [], {}
    for i, (name, parent, joint, centre, dofs, mass, box) in enumerate(specs):
        children = tuple(j for j, s in enumerate(specs) if s[1] == name)
        file = f"{name.lower()}.mesh"
        meshes[file] = box_mesh(*box)
        joint_dofs = tuple(atm.Dof(kind, 0.0, np.array(axis), float(lo), float(hi))
                           for kind, axis, lo, hi in dofs)
        segments.append(atm.Segment(index=i, name=name, mesh_file=file, mass=mass, transforms=(),
                                    parent=None if parent is None else index[parent],
                                    children=children,
                                    joint=atm.Joint(joint, np.array(centre, float), joint_dofs)))
    fig = atm.Figure(name="human16", segments=tuple(segments), path=str(Path(folder) / "human16.atm"))
    return fig, meshes


def marker_set(figure, name="cmu41"):
    """A bundled marker set with positions relative to each segment's joint centre.

    Parameters
    ----------
    figure : Figure
    name : str
        One of :data:`MARKER_SETS`.

    Returns
    -------
    MarkerSet
    """
    centres = {s.name: s.joint.center for s in figure.segments}
    entries = {n: (desc, m, p) for n, desc, m, p in MARKER_SETS}
    if name not in entries:
        raise KeyError(f"no bundled marker set {name!r}; there are {', '.join(entries)}")
    desc, table, priors = entries[name]
    markers = []
    for lbl, seg, pos, d in table:
        label, *aliases = lbl.split("|")
        where = None if pos is None else np.round(np.array(pos) - centres[seg], 6)
        markers.append(markerset.Marker(label, seg, where, d, tuple(aliases)))
    return markerset.MarkerSet(name=name, markers=tuple(markers), figure=figure.name, description=desc, priors=priors)


def write_assets(folder):
    """Write human16.atm, its meshes and the bundled marker sets.

    Parameters
    ----------
    folder : str or Path

    Raises
    ------
    WriteError
        When a file cannot be written.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fig, meshes = figure_and_meshes(folder)
    for file, mesh in meshes.items():
        medit.write(folder / file, mesh)
    atm.write(folder / "human16.atm", fig)
    for name, _, _, _ in MARKER_SETS:
        markerset.write(folder / f"{name}.txt", marker_set(fig, name))
    return fig
