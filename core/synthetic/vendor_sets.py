"""Marker sets users have, bundled from their published label lists, on the human16 figure: world
rest positions (metres) of each label on its segment, by analogy with Plug-in Gait's and CMU's
places for the same landmarks (docs/METHOD.md section 17). Each table lists the trunk's markers and
the left side's (x > 0), which :func:`_both_sides` mirrors. Written into assets/ by
:func:`core.synthetic.humanoid.write_assets`; the Plug-in Gait variant with a knee alignment device
is derived there from Plug-in Gait's own table."""

from ..model.markerset import Prior


def _davis():
    return (Prior("LeftHip", "DAVIS"), Prior("RightHip", "DAVIS"))


def _right(label):
    """The right side's label of a left one: L_FLE -> R_FLE, l_knee_1 -> r_knee_1, LKneeOut -> RKneeOut."""
    parts = [("R_" + p[2:]) if p[:2] == "L_" else ("r_" + p[2:]) if p[:2] == "l_" else "R" + p[1:]
             for p in label.split("|")]
    return "|".join(parts)


def _both_sides(rows):
    """Each left row (its description starting 'Left') followed by its mirror on the right (on the
    right limb, or on the same trunk segment) unless the table lists it; central rows as they are."""
    out, listed = [], {row[0] for row in rows}
    for label, segment, (x, y, z), description in rows:
        out.append((label, segment, (x, y, z), description))
        if description.startswith("Left ") and _right(label) not in listed:
            side = "Right" + segment[4:] if segment.startswith("Left") else segment
            out.append((_right(label), side, (-x, y, z), "Right" + description[4:]))
    return out


QUALISYS_IOR = _both_sides([
    ('LASI|L_IAS', 'Hips', (0.12, -0.09, 1), 'Left anterior superior iliac spine'),
    ('RASI|R_IAS', 'Hips', (-0.12, -0.09, 1), 'Right anterior superior iliac spine'),
    ('LPSI|L_IPS', 'Hips', (0.045, 0.1, 1.03), 'Left posterior superior iliac spine'),
    ('RPSI|R_IPS', 'Hips', (-0.045, 0.1, 1.03), 'Right posterior superior iliac spine'),
    ('CV7', 'Chest', (0, 0.08, 1.48), 'Seventh cervical vertebra'),
    ('TV10', 'Chest', (0, 0.11, 1.22), 'Tenth thoracic vertebra'),
    ('SJN', 'Chest', (0, -0.07, 1.43), 'Sternal jugular notch'),
    ('SXS', 'Chest', (0, -0.1, 1.25), 'Xiphoid process'),
    ('L_SAE', 'Chest', (0.18, 0.01, 1.48), 'Left acromion'),
    ('R_SAE', 'Chest', (-0.18, 0.01, 1.48), 'Right acromion'),
    ('L_HLE', 'LeftUpperArm', (0.225, 0, 1.12), 'Left humeral lateral epicondyle'),
    ('L_HME', 'LeftUpperArm', (0.155, 0, 1.12), 'Left humeral medial epicondyle'),
    ('L_RSP', 'LeftForearm', (0.195, -0.03, 0.87), 'Left radial styloid'),
    ('L_USP', 'LeftForearm', (0.2, 0.03, 0.87), 'Left ulnar styloid'),
    ('L_HM2', 'LeftHand', (0.2, -0.03, 0.77), 'Left second metacarpal head'),
    ('L_HM5', 'LeftHand', (0.2, 0.03, 0.78), 'Left fifth metacarpal head'),
    ('L_FTC', 'LeftThigh', (0.17, 0, 0.9), 'Left greater trochanter'),
    ('L_FLE', 'LeftThigh', (0.147, 0, 0.5), 'Left femoral lateral epicondyle'),
    ('L_FME', 'LeftThigh', (0.033, 0, 0.5), 'Left femoral medial epicondyle'),
    ('L_TTC', 'LeftShin', (0.09, -0.05, 0.44), 'Left tibial tuberosity'),
    ('L_FAX', 'LeftShin', (0.14, 0, 0.47), 'Left fibula head'),
    ('L_FAL', 'LeftShin', (0.132, 0, 0.08), 'Left lateral malleolus'),
    ('L_TAM', 'LeftShin', (0.048, 0, 0.08), 'Left medial malleolus'),
    ('L_FCC', 'LeftFoot', (0.09, 0.06, 0.03), 'Left calcaneus'),
    ('L_FM1', 'LeftFoot', (0.05, -0.1, 0.02), 'Left first metatarsal head'),
    ('L_FM2', 'LeftFoot', (0.09, -0.15, 0.02), 'Left second metatarsal head'),
    ('L_FM5', 'LeftFoot', (0.135, -0.1, 0.02), 'Left fifth metatarsal head'),
])
_BASELINE = [
    ('WaistLFront', 'Hips', (0.12, -0.08, 1), 'Left front waist'),
    ('WaistLBack', 'Hips', (0.08, 0.1, 1), 'Left back waist'),
    ('BackTop', 'Chest', (0, 0.1, 1.43), 'Upper back'),
    ('BackLeft', 'Chest', (0.08, 0.11, 1.3), 'Back, left'),
    ('BackRight', 'Chest', (-0.08, 0.11, 1.27), 'Back, right'),
    ('Chest', 'Chest', (0, -0.1, 1.3), 'Sternum'),
    ('LShoulderBack', 'Chest', (0.15, 0.07, 1.43), 'Left shoulder, back'),
    ('LShoulderTop', 'Chest', (0.17, 0.01, 1.48), 'Left shoulder, top'),
    ('HeadTop', 'Head', (0, 0, 1.75), 'Top of the head'),
    ('HeadFront', 'Head', (0, -0.1, 1.67), 'Forehead'),
    ('HeadSide', 'Head', (0.08, 0, 1.67), 'Head, left side'),
    ('LUArmHigh', 'LeftUpperArm', (0.24, 0.02, 1.32), 'Left upper arm, high'),
    ('LElbowOut', 'LeftUpperArm', (0.23, 0, 1.12), 'Left elbow, lateral'),
    ('LWristOut', 'LeftForearm', (0.2, 0.03, 0.87), 'Left wrist, little-finger side'),
    ('LWristIn', 'LeftForearm', (0.195, -0.03, 0.87), 'Left wrist, thumb side'),
    ('LHandOut', 'LeftHand', (0.21, 0.03, 0.78), 'Left hand, outer'),
    ('LThigh', 'LeftThigh', (0.16, -0.02, 0.72), 'Left thigh, lateral'),
    ('LKneeOut', 'LeftThigh', (0.147, 0, 0.5), 'Left knee, lateral'),
    ('LShin', 'LeftShin', (0.12, -0.07, 0.3), 'Left shin'),
    ('LAnkleOut', 'LeftShin', (0.132, 0, 0.08), 'Left ankle, lateral malleolus'),
    ('LToeOut', 'LeftFoot', (0.135, -0.1, 0.02), 'Left toe, outer (fifth metatarsal)'),
    ('LToeIn', 'LeftFoot', (0.06, -0.12, 0.02), 'Left toe, inner (first metatarsal)'),
    ('LHeel', 'LeftFoot', (0.09, 0.06, 0.03), 'Left heel'),
]
OPTITRACK_BASELINE = _both_sides(_BASELINE)
# Conventional: Baseline's markers but its lateral thigh, sternum, head side and back shoulder, and more
OPTITRACK_CONVENTIONAL = _both_sides([row for row in _BASELINE if row[0] not in ("LThigh", "Chest", "HeadSide",
                                                                                "LShoulderBack")] + [
    ('WaistCBack', 'Hips', (0, 0.11, 1.01), 'Back waist, centre'),
    ('ChestTop', 'Chest', (0, -0.07, 1.43), 'Chest, top (jugular notch)'),
    ('ChestLow', 'Chest', (0, -0.1, 1.25), 'Chest, low (xiphoid)'),
    ('HeadLeft', 'Head', (0.08, 0, 1.67), 'Head, left side'),
    ('HeadRight', 'Head', (-0.08, 0, 1.67), 'Head, right side'),
    ('LFArm', 'LeftForearm', (0.235, 0.02, 1), 'Left forearm'),
    ('LHandIn', 'LeftHand', (0.19, -0.03, 0.78), 'Left hand, inner'),
    ('LThighFront', 'LeftThigh', (0.12, -0.08, 0.72), 'Left thigh, front'),
    ('LThighSide', 'LeftThigh', (0.17, 0, 0.64), 'Left thigh, side'),
    ('LToeTip', 'LeftFoot', (0.09, -0.18, 0.03), 'Left toe tip'),
])
SHOGUN_FRONTWAIST = _both_sides([
    ('ARIEL', 'Head', (0, 0, 1.75), 'Top of the head'),
    ('LFHD', 'Head', (0.06, -0.09, 1.68), 'Left front head'),
    ('LBHD', 'Head', (0.06, 0.08, 1.7), 'Left back head'),
    ('C7', 'Chest', (0, 0.08, 1.48), 'Seventh cervical vertebra'),
    ('T10', 'Chest', (0, 0.11, 1.22), 'Tenth thoracic vertebra'),
    ('CLAV', 'Chest', (0, -0.07, 1.43), 'Clavicle notch'),
    ('STRN', 'Chest', (0, -0.1, 1.28), 'Sternum'),
    ('LFSH', 'Chest', (0.17, -0.04, 1.46), 'Left shoulder, front'),
    ('LBSH', 'Chest', (0.16, 0.06, 1.46), 'Left shoulder, back'),
    ('LUPA', 'LeftUpperArm', (0.24, 0.08, 1.28), 'Left upper arm'),
    ('LELB', 'LeftUpperArm', (0.23, 0, 1.12), 'Left elbow, lateral'),
    ('LIEL', 'LeftUpperArm', (0.155, 0, 1.12), 'Left elbow, medial'),
    ('LFRM', 'LeftForearm', (0.235, 0.02, 0.98), 'Left forearm'),
    ('LOWR', 'LeftForearm', (0.2, 0.035, 0.87), 'Left wrist, outer'),
    ('LIWR', 'LeftForearm', (0.195, -0.035, 0.87), 'Left wrist, inner'),
    ('LOHAND', 'LeftHand', (0.21, 0.03, 0.78), 'Left hand, outer'),
    ('LIHAND', 'LeftHand', (0.19, -0.03, 0.78), 'Left hand, inner'),
    ('LFWT', 'Hips', (0.12, -0.08, 1), 'Left front waist'),
    ('LBWT', 'Hips', (0.08, 0.1, 1), 'Left back waist'),
    ('LTHI', 'LeftThigh', (0.15, -0.1, 0.72), 'Left thigh'),
    ('LKNE', 'LeftThigh', (0.14, 0, 0.5), 'Left knee, lateral'),
    ('LKNI', 'LeftThigh', (0.04, 0, 0.5), 'Left knee, medial'),
    ('LSHN', 'LeftShin', (0.12, -0.09, 0.3), 'Left shin'),
    ('LANK', 'LeftShin', (0.13, 0, 0.08), 'Left ankle, lateral'),
    ('LHEL', 'LeftFoot', (0.09, 0.06, 0.03), 'Left heel'),
    ('LMT5', 'LeftFoot', (0.135, -0.1, 0.02), 'Left fifth metatarsal head'),
    ('LMT1', 'LeftFoot', (0.06, -0.11, 0.02), 'Left first metatarsal head'),
    ('LTOE', 'LeftFoot', (0.09, -0.16, 0.02), 'Left toe'),
])
BTS_DAVIS = _both_sides([
    ('c7', 'Chest', (0, 0.08, 1.48), 'Seventh cervical vertebra'),
    ('l_should', 'Chest', (0.17, 0.01, 1.47), 'Left shoulder (acromion)'),
    ('r_should', 'Chest', (-0.17, 0.01, 1.47), 'Right shoulder (acromion)'),
    ('RASI|r_asis', 'Hips', (-0.12, -0.09, 1), 'Right anterior superior iliac spine'),
    ('LASI|l_asis', 'Hips', (0.12, -0.09, 1), 'Left anterior superior iliac spine'),
    ('SACR|sacrum', 'Hips', (0, 0.11, 1.02), 'Sacrum'),
    ('l_bar_1', 'LeftThigh', (0.21, -0.02, 0.7), 'Left thigh wand tip'),
    ('l_knee_1', 'LeftThigh', (0.147, 0, 0.5), 'Left knee, lateral femoral condyle'),
    ('l_bar_2', 'LeftShin', (0.2, -0.02, 0.28), 'Left shank wand tip'),
    ('l_mall', 'LeftShin', (0.132, 0, 0.08), 'Left lateral malleolus'),
    ('l_heel', 'LeftFoot', (0.09, 0.06, 0.03), 'Left heel'),
    ('l_met', 'LeftFoot', (0.135, -0.1, 0.02), 'Left fifth metatarsal head'),
])

# name, description, markers, priors (the Davis hip where the set has both anterior spines and the
# sacrum or posterior spines)
VENDOR_SETS = (
    ('qualisys_ior',
     'Qualisys full body by ISB/IOR landmark names (Leardini 2007, Cappozzo 1995): pelvic '
     'spines, trochanters, epicondyles, malleoli, calcanei, metatarsal and metacarpal heads, '
     'styloids',
     QUALISYS_IOR, _davis()),
    ('optitrack_baseline',
     'OptiTrack Motive Baseline full body (37-41 markers): waist, back, shoulders, head, arms, '
     'legs',
     OPTITRACK_BASELINE, None),
    ('optitrack_conventional',
     "OptiTrack Motive Conventional full body: Baseline's waist and limbs with a centre back "
     'waist, chest top and low, thigh front and side, forearm, inner hand and toe tip',
     OPTITRACK_CONVENTIONAL, None),
    ('shogun_frontwaist',
     "Vicon Shogun FrontWaist full body: CMU's waist, head and trunk with front and back "
     'shoulders, medial elbows, knees and first metatarsals, wrist and hand pairs',
     SHOGUN_FRONTWAIST, None),
    ('bts_davis',
     'BTS Davis protocol (Davis 1991): trunk, pelvis, thigh and shank wands, lateral condyles '
     'and malleoli, heels, fifth metatarsals',
     BTS_DAVIS, _davis()),
)
